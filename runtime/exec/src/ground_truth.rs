//! The ground-truth verbs of `worlds/verbs/`: the teacher's definitions, as data, built into
//! the binary.

use crate::ExecError;
use enact_vfsm::{compose, parse_jsonl, Definition, Label, Signature, VerbModel};
use enact_worlds::WorldKind;
use serde::Deserialize;
use std::collections::HashMap;

const INDEX: &str = include_str!("../../../worlds/verbs/verbs.toml");
const FILES: &[(&str, &str)] = &[
    (
        "2d/go.jsonl",
        include_str!("../../../worlds/verbs/2d/go.jsonl"),
    ),
    (
        "2d/intercept.jsonl",
        include_str!("../../../worlds/verbs/2d/intercept.jsonl"),
    ),
    (
        "2d/avoid.jsonl",
        include_str!("../../../worlds/verbs/2d/avoid.jsonl"),
    ),
    (
        "2d/follow.jsonl",
        include_str!("../../../worlds/verbs/2d/follow.jsonl"),
    ),
    (
        "2d/meet.jsonl",
        include_str!("../../../worlds/verbs/2d/meet.jsonl"),
    ),
    (
        "3d/go.jsonl",
        include_str!("../../../worlds/verbs/3d/go.jsonl"),
    ),
    (
        "3d/deliver.jsonl",
        include_str!("../../../worlds/verbs/3d/deliver.jsonl"),
    ),
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Index {
    verb: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    world: String,
    signature: String,
    #[serde(default)]
    traces: Option<String>,
    #[serde(default)]
    definition: Option<String>,
    /// UCT's discount for this verb (2D world).
    #[serde(default)]
    uct_gamma: Option<f64>,
    /// The teacher's script: the roles the agent approaches in turn, facing each until it
    /// touches it.
    #[serde(default)]
    demonstration: Option<Vec<String>>,
}

/// The ground-truth table, parsed once per process: the planner choice and every teacher read
/// it, some once per episode.
fn index() -> Result<&'static Index, ExecError> {
    static INDEX_PARSED: std::sync::OnceLock<Result<Index, String>> = std::sync::OnceLock::new();
    INDEX_PARSED
        .get_or_init(|| toml::from_str(INDEX).map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|e| ExecError::GroundTruth(format!("worlds/verbs/verbs.toml: {e}")))
}

fn world_key(world: WorldKind) -> &'static str {
    enact_worlds::world_name(world)
}

/// The verbs with a ground truth in a world.
pub fn names(world: WorldKind) -> Result<Vec<String>, ExecError> {
    Ok(index()?
        .verb
        .iter()
        .filter(|e| e.world == world_key(world))
        .filter_map(|e| Signature::parse(&e.signature).ok().map(|s| s.name))
        .collect())
}

/// The entry of `verb` in `world`, if the table has one.
fn entry(world: WorldKind, verb: &str) -> Result<Option<&'static Entry>, ExecError> {
    Ok(index()?.verb.iter().find(|e| {
        e.world == world_key(world) && Signature::parse(&e.signature).is_ok_and(|s| s.name == verb)
    }))
}

/// UCT's discount for `verb` in `world` when `worlds/verbs/verbs.toml` sets one.
pub fn uct_gamma(world: WorldKind, verb: &str) -> Result<Option<f64>, ExecError> {
    Ok(entry(world, verb)?.and_then(|e| e.uct_gamma))
}

/// The teacher's script for `verb` in `world` when `worlds/verbs/verbs.toml` gives one: the
/// roles the agent approaches in turn, facing each until it touches it.
pub fn demonstration(world: WorldKind, verb: &str) -> Result<Option<Vec<String>>, ExecError> {
    Ok(entry(world, verb)?.and_then(|e| e.demonstration.clone()))
}

/// The ground truth of `verb` in `world`.
pub fn load(world: WorldKind, verb: &str) -> Result<VerbModel, ExecError> {
    load_from(index()?, world, verb, 0)
}

fn load_from(
    index: &Index,
    world: WorldKind,
    verb: &str,
    depth: usize,
) -> Result<VerbModel, ExecError> {
    let bad = |m: String| ExecError::GroundTruth(m);
    if depth > 8 {
        return Err(bad(format!("definitions nest too deeply at `{verb}`")));
    }
    let entry = index
        .verb
        .iter()
        .find(|e| {
            e.world == world_key(world)
                && Signature::parse(&e.signature).is_ok_and(|s| s.name == verb)
        })
        .ok_or_else(|| {
            bad(format!(
                "no ground truth for `{verb}` in the {} world",
                world_key(world)
            ))
        })?;
    let signature = Signature::parse(&entry.signature).map_err(|e| bad(e.to_string()))?;
    match (&entry.traces, &entry.definition) {
        (Some(file), None) => {
            let text = FILES
                .iter()
                .find(|(name, _)| name == file)
                .map(|(_, t)| *t)
                .ok_or_else(|| bad(format!("{file} is not built in")))?;
            let mut model = VerbModel::new(signature);
            let records =
                parse_jsonl(text).map_err(|(line, e)| bad(format!("{file}:{line}: {e}")))?;
            for (line, r) in records {
                let label = r.label.unwrap_or(Label::Success);
                model
                    .learn(&r.states, label)
                    .map_err(|e| bad(format!("{file}:{line}: {e}")))?;
            }
            Ok(model)
        }
        (None, Some(text)) => {
            let def = Definition::parse(text).map_err(|e| bad(e.to_string()))?;
            let mut parts = HashMap::new();
            for name in def.body.verbs() {
                parts.insert(name.to_string(), load_from(index, world, name, depth + 1)?);
            }
            compose(&def, &parts).map_err(|e| bad(e.to_string()))
        }
        _ => Err(bad(format!(
            "`{verb}` needs exactly one of `traces` and `definition`"
        ))),
    }
}
