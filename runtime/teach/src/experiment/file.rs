//! Experiment files: the curves of an experiment, written as TOML.
//!
//! ```toml
//! name = "my-layouts"       # names the outputs (default: the file's stem)
//! trajectories = 15         # per curve, unless a curve says otherwise
//! seed = 0
//! # episodes = 10           # default: the size of each curve's scenario set
//! # demonstrate = "always"  # after every episode (the authors' experiments); default:
//!                           # "after-failure" (Algorithm 2); a curve may say otherwise
//!
//! [[curve]]
//! verb = "go"
//! world = "2d"
//! method = "vfsm-signature" # vfsm | vfsm-signature | ml | irl | irl-unpadded
//! scenarios = "layouts/go"  # a folder of scenario files, relative to this file
//!                           # (default: the verb's built-in set)
//!
//! [[curve]]                 # bootstrapped: teach `taught`, score `verb` composed from it
//! verb = "go-via"
//! world = "2d"
//! method = "vfsm"
//! taught = "go"
//! definition = "go-via(Robot,Waypoint,Target) = go(Robot,Waypoint) then go(Robot,Target)"
//! scored-scenarios = "layouts/go-via"
//! ```
//!
//! Scenario folders are read when the file is loaded, so a curve carries its scenarios' text
//! to wherever it runs (a worker on another host needs no copy of the folder), and the results'
//! JSON records exactly what was run.

use super::{Curve, ScenarioFile, ScenarioSet};
use crate::method::MethodKind;
use crate::protocol::Demonstrations;
use crate::TeachError;
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The experiment file of Figure 2 (`experiments/figure2.toml`), embedded.
pub const FIGURE2: &str = include_str!("../../../../experiments/figure2.toml");

/// The experiment file of the curves beside Figure 2 (`experiments/irl-padding.toml`).
pub const IRL_PADDING: &str = include_str!("../../../../experiments/irl-padding.toml");

/// Largest number of trajectories or episodes a file may ask for per curve.
pub const MAX_RUNS: u32 = 10_000;

/// An experiment: named curves, each with its trajectories, episodes and seed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Experiment {
    /// Names the outputs (`NAME.csv`, `NAME-curves.csv`, `NAME.json`, `NAME.png`, `NAME.svg`).
    pub name: String,
    /// What it measures, for a reader.
    pub description: Option<String>,
    /// Trajectories per curve (a curve's own value wins).
    pub trajectories: u32,
    /// The run's seed (a curve's own value wins).
    pub seed: u64,
    /// Episodes per trajectory; `None`: the size of each curve's scenario set.
    pub episodes: Option<u32>,
    /// The curves, in the file's order.
    pub curves: Vec<Curve>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileText {
    name: Option<String>,
    description: Option<String>,
    trajectories: Option<u32>,
    seed: Option<u64>,
    episodes: Option<u32>,
    demonstrate: Option<String>,
    #[serde(default, rename = "curve")]
    curves: Vec<CurveText>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct CurveText {
    id: Option<String>,
    verb: String,
    world: String,
    method: String,
    taught: Option<String>,
    definition: Option<String>,
    scenarios: Option<PathBuf>,
    scored_scenarios: Option<PathBuf>,
    trajectories: Option<u32>,
    episodes: Option<u32>,
    seed: Option<u64>,
    demonstrate: Option<String>,
}

impl Experiment {
    /// Parses an experiment's text. `origin` names it in errors, `stem` is its default name,
    /// and `base` is where its scenario folders are (`None`: it may name none).
    pub fn parse(
        text: &str,
        origin: &str,
        stem: &str,
        base: Option<&Path>,
    ) -> Result<Experiment, TeachError> {
        let bad = |reason: String| TeachError::Experiment {
            path: origin.to_string(),
            reason,
        };
        let file: FileText = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        if file.curves.is_empty() {
            return Err(bad("it names no curve (add a [[curve]] table)".into()));
        }
        let runs = |what: &str, n: Option<u32>| -> Result<Option<u32>, TeachError> {
            match n {
                Some(n) if n == 0 || n > MAX_RUNS => Err(bad(format!(
                    "{what} = {n}: it must be between 1 and {MAX_RUNS}"
                ))),
                n => Ok(n),
            }
        };
        let name = file.name.unwrap_or_else(|| stem.to_string());
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(bad(format!(
                "name = {name:?}: it names the output files, so use letters, digits, `-` and `_`"
            )));
        }
        let trajectories = runs("trajectories", file.trajectories)?.unwrap_or(15);
        let episodes = runs("episodes", file.episodes)?;
        let demonstrate = match &file.demonstrate {
            Some(d) => Demonstrations::parse(d).map_err(|e| bad(format!("demonstrate = {e}")))?,
            None => Demonstrations::default(),
        };
        let mut ids = HashSet::new();
        let mut curves = Vec::new();
        for (i, c) in file.curves.into_iter().enumerate() {
            let at = |reason: String| bad(format!("curve {} ({}): {reason}", i + 1, c.verb));
            let method = MethodKind::parse(&c.method).map_err(|e| at(e.to_string()))?;
            let world = crate::lexicon::parse_world(&c.world).map_err(|e| at(e.to_string()))?;
            let world_name = enact_worlds::world_name(world).to_string();
            let vfsm = matches!(method, MethodKind::Vfsm | MethodKind::VfsmSignature);
            match (&c.taught, &c.definition) {
                (Some(_), None) => {
                    return Err(at(
                        "a bootstrapped curve (`taught`) needs the `definition` that composes \
                         the scored verb from the taught one"
                            .into(),
                    ))
                }
                (None, Some(_)) => {
                    return Err(at(
                        "`definition` is only for a bootstrapped curve (`taught`)".into(),
                    ))
                }
                (Some(_), Some(_)) if !vfsm => {
                    return Err(at(format!(
                        "only a VFSM can be composed; `{}` cannot be bootstrapped",
                        method.name()
                    )))
                }
                _ => {}
            }
            if c.scored_scenarios.is_some() && c.taught.is_none() {
                return Err(at(
                    "`scored-scenarios` is only for a bootstrapped curve (`taught`); use \
                     `scenarios`"
                        .into(),
                ));
            }
            let taught = c.taught.clone().unwrap_or_else(|| c.verb.clone());
            // The teacher's ground truth must exist for every verb the curve teaches or scores.
            for verb in [&taught, &c.verb] {
                enact_exec::ground_truth::load(world, verb).map_err(|e| at(e.to_string()))?;
            }
            let folder = |dir: &Option<PathBuf>| -> Result<Option<ScenarioSet>, TeachError> {
                let Some(dir) = dir else { return Ok(None) };
                let Some(base) = base else {
                    return Err(at(format!(
                        "scenario folder {} given where no folder is known",
                        dir.display()
                    )));
                };
                let dir = base.join(dir);
                let tasks =
                    crate::scenarios::from_dir(&dir, world).map_err(|e| at(e.to_string()))?;
                Ok(Some(ScenarioSet {
                    folder: dir.display().to_string(),
                    files: tasks
                        .into_iter()
                        .map(|t| ScenarioFile {
                            name: t.name,
                            text: t.text,
                        })
                        .collect(),
                }))
            };
            let curve = Curve {
                id: c.id.clone().unwrap_or_else(|| {
                    let mut id = format!("{}-{world_name}-{}", c.verb, method.name());
                    if c.taught.is_some() {
                        id.push_str("-bootstrapped");
                    }
                    id
                }),
                verb: c.verb.clone(),
                world: world_name,
                method,
                taught: c.taught.clone(),
                definition: c.definition.clone(),
                scenarios: folder(&c.scenarios)?,
                scored_scenarios: folder(&c.scored_scenarios)?,
                trajectories: runs("trajectories", c.trajectories)
                    .map_err(|e| at(e.to_string()))?,
                episodes: runs("episodes", c.episodes).map_err(|e| at(e.to_string()))?,
                seed: c.seed,
                demonstrate: match &c.demonstrate {
                    Some(d) => {
                        Demonstrations::parse(d).map_err(|e| at(format!("demonstrate = {e}")))?
                    }
                    None => demonstrate,
                },
            };
            if let Some(d) = &curve.definition {
                // A definition that does not parse, or composes something else, fails here,
                // not minutes into the run.
                let def = enact_vfsm::Definition::parse(d).map_err(|e| at(e.to_string()))?;
                if def.head.name != curve.verb {
                    return Err(at(format!(
                        "the definition defines `{}`, not `{}`",
                        def.head.name, curve.verb
                    )));
                }
            }
            if !ids.insert(curve.id.clone()) {
                return Err(at(format!(
                    "its id `{}` is another curve's too (give one an `id`)",
                    curve.id
                )));
            }
            curves.push(curve);
        }
        Ok(Experiment {
            name,
            description: file.description,
            trajectories,
            seed: file.seed.unwrap_or(0),
            episodes,
            curves,
        })
    }

    /// Figure 2, from its embedded file.
    pub fn figure2() -> Result<Experiment, TeachError> {
        Experiment::parse(FIGURE2, "experiments/figure2.toml", "figure2", None)
    }

    /// The curves beside Figure 2 (IRL without padding), from their embedded file.
    pub fn irl_padding() -> Result<Experiment, TeachError> {
        Experiment::parse(
            IRL_PADDING,
            "experiments/irl-padding.toml",
            "irl-padding",
            None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_files_parse_into_figure_2_and_its_extras() {
        let figure = Experiment::figure2().unwrap();
        assert_eq!(
            (figure.name.as_str(), figure.trajectories, figure.seed),
            ("figure2", 15, 0)
        );
        let ids: Vec<&str> = figure.curves.iter().map(|c| c.id.as_str()).collect();
        let mut expected = Vec::new();
        for vw in ["go-2d", "go-3d", "deliver-3d", "intercept-2d"] {
            for m in ["vfsm", "vfsm-signature", "ml", "irl"] {
                expected.push(format!("{vw}-{m}"));
            }
        }
        expected.extend(
            [
                "go-via-2d-vfsm",
                "go-via-2d-vfsm-signature",
                "go-via-2d-vfsm-signature-bootstrapped",
                "go-via-2d-vfsm-bootstrapped",
            ]
            .map(String::from),
        );
        assert_eq!(ids, expected);
        assert!(figure
            .curves
            .iter()
            .all(|c| c.demonstrate == Demonstrations::Always));
        let boot = &figure.curves[19];
        assert_eq!(boot.taught.as_deref(), Some("go"));
        assert!(boot.definition.is_some() && boot.scenarios.is_none());
        let extra = Experiment::irl_padding().unwrap();
        assert_eq!(extra.curves.len(), 2);
        assert!(extra
            .curves
            .iter()
            .all(|c| c.method == MethodKind::IrlUnpadded));
    }

    #[test]
    fn a_curve_without_folders_needs_none_and_names_its_mistakes() {
        let parse = |t: &str| Experiment::parse(t, "x.toml", "x", None);
        let e = parse("").unwrap_err().to_string();
        assert!(e.contains("x.toml") && e.contains("no curve"), "{e}");
        let e = parse("[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("curve 2") && e.contains("another curve's"),
            "{e}"
        );
        let e = parse("[[curve]]\nverb = \"fly\"\nworld = \"2d\"\nmethod = \"vfsm\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("curve 1 (fly)"), "{e}");
        let e = parse("[[curve]]\nverb = \"go-via\"\nworld = \"2d\"\nmethod = \"ml\"\ntaught = \"go\"\ndefinition = \"go-via(R,W,T) = go(R,W) then go(R,T)\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot be bootstrapped"), "{e}");
        let e = parse("[[curve]]\nverb = \"go-via\"\nworld = \"2d\"\nmethod = \"vfsm\"\ntaught = \"go\"\ndefinition = \"meet(R,W,T) = go(R,W) then go(R,T)\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("defines `meet`, not `go-via`"), "{e}");
        let e = parse("demonstrate = \"sometimes\"\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("demonstrate = `sometimes`"), "{e}");
        let always = parse("demonstrate = \"always\"\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"ml\"\ndemonstrate = \"after-failure\"\n").unwrap();
        assert_eq!(
            always
                .curves
                .iter()
                .map(|c| c.demonstrate)
                .collect::<Vec<_>>(),
            [Demonstrations::Always, Demonstrations::AfterFailure]
        );
        let e =
            parse("name = \"../x\"\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n")
                .unwrap_err()
                .to_string();
        assert!(e.contains("names the output files"), "{e}");
    }
}
