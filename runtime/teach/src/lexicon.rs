//! The lexicon: the verbs a robot knows, one JSON file per verb in a folder.
//!
//! A verb's file holds its signature, its world, every labelled trace it was ever given, its
//! learned model (or, for a composed verb, its definition, composed afresh from the current
//! models of its parts whenever it is loaded, so it improves whenever they are taught), the
//! numbers of every teaching episode, and where teaching stands. Every teaching step rewrites
//! the file once, atomically: written to a temporary file in the same folder, synced, renamed
//! over the old file, and the folder synced. A process killed at any moment leaves the old file
//! or the new one, never a mix, so the lexicon always loads with every completed step in it.

use crate::protocol::{Demonstrations, Episode, LabelledTrace};
use crate::TeachError;
use enact_vfsm::model::SavedVerbModel;
use enact_vfsm::{compose, Definition, Signature, VerbModel};
use enact_worlds::WorldKind;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `format` of a lexicon file.
pub const FORMAT: &str = "enact.lexicon-verb";
/// The version this release writes.
pub const VERSION: u32 = 1;
const SUFFIX: &str = ".verb.json";

/// Where teaching of a verb stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    /// The teaching run's seed (scenario order and execution seeds derive from it).
    pub seed: u64,
    /// Episodes completed.
    pub completed: u32,
    /// When the teacher demonstrates (a resumed run keeps its own).
    #[serde(default, skip_serializing_if = "Demonstrations::is_default")]
    pub demonstrations: Demonstrations,
}

/// One verb of the lexicon, as its file holds it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LexiconEntry {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// `go(Robot,Target)`.
    pub signature: String,
    /// `2d` or `3d`.
    pub world: String,
    /// A composed verb's definition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<String>,
    /// The learned model (none for a composed verb).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<SavedVerbModel>,
    /// Every labelled trace ever given, in order.
    #[serde(default)]
    pub traces: Vec<LabelledTrace>,
    /// The numbers of every teaching episode, in order.
    #[serde(default)]
    pub episodes: Vec<Episode>,
    /// Where automatic teaching stands.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub progress: Option<Progress>,
}

impl LexiconEntry {
    /// A new taught verb with an empty model.
    pub fn new(signature: &Signature, world: WorldKind) -> LexiconEntry {
        LexiconEntry {
            format: FORMAT.into(),
            version: VERSION,
            signature: signature.to_string(),
            world: enact_worlds::world_name(world).into(),
            definition: None,
            model: Some(VerbModel::new(signature.clone()).to_saved()),
            traces: Vec::new(),
            episodes: Vec::new(),
            progress: None,
        }
    }

    /// The verb's name.
    pub fn name(&self) -> Result<String, TeachError> {
        Ok(Signature::parse(&self.signature)?.name)
    }

    /// The world.
    pub fn world(&self) -> Result<WorldKind, TeachError> {
        parse_world(&self.world)
    }

    /// Episodes taught so far.
    pub fn completed(&self) -> u32 {
        self.progress.as_ref().map_or(0, |p| p.completed)
    }

    /// Records a taught episode: the model after it, the traces it taught, its numbers, and
    /// where the teaching run stands (the run's `seed`, episode `episode.episode` done).
    pub fn record_episode(
        &mut self,
        model: Option<&VerbModel>,
        traces: &[LabelledTrace],
        episode: Episode,
        seed: u64,
        demonstrations: Demonstrations,
    ) {
        self.model = model.map(VerbModel::to_saved);
        self.traces.extend(traces.iter().cloned());
        self.progress = Some(Progress {
            seed,
            completed: episode.episode,
            demonstrations,
        });
        self.episodes.push(episode);
    }
}

/// Parses `2d` or `3d`.
pub fn parse_world(text: &str) -> Result<WorldKind, TeachError> {
    match text {
        "2d" => Ok(WorldKind::TwoD),
        "3d" => Ok(WorldKind::ThreeD),
        other => Err(TeachError::UnknownWorld(other.to_string())),
    }
}

/// A lexicon folder.
pub struct Lexicon {
    dir: PathBuf,
}

impl Lexicon {
    /// Opens (creating if needed) a lexicon folder. Temporary files a killed process left
    /// behind are removed; they never hold a completed step.
    pub fn open(dir: &Path) -> Result<Lexicon, TeachError> {
        let bad = |e: std::io::Error| TeachError::Lexicon {
            path: dir.display().to_string(),
            reason: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(bad)?;
        for entry in std::fs::read_dir(dir).map_err(bad)?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with(".tmp") {
                let _ = std::fs::remove_file(entry.path());
            }
        }
        Ok(Lexicon {
            dir: dir.to_path_buf(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, verb: &str) -> PathBuf {
        self.dir.join(format!("{verb}{SUFFIX}"))
    }

    /// The verbs held, by name.
    pub fn names(&self) -> Result<Vec<String>, TeachError> {
        let mut out: Vec<String> = std::fs::read_dir(&self.dir)
            .map_err(|e| TeachError::Lexicon {
                path: self.dir.display().to_string(),
                reason: e.to_string(),
            })?
            .flatten()
            .filter_map(|e| {
                e.file_name()
                    .to_string_lossy()
                    .strip_suffix(SUFFIX)
                    .map(str::to_string)
            })
            .collect();
        out.sort();
        Ok(out)
    }

    /// A verb's entry, if the lexicon has it.
    pub fn get(&self, verb: &str) -> Result<Option<LexiconEntry>, TeachError> {
        let path = self.path(verb);
        let text =
            match enact_host::files::read_text_bounded(&path, enact_host::files::MAX_TEXT_BYTES) {
                Ok(t) => t,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
                Err(e) => {
                    return Err(TeachError::Lexicon {
                        path: path.display().to_string(),
                        reason: e.to_string(),
                    })
                }
            };
        let entry: LexiconEntry = serde_json::from_str(&text).map_err(|e| TeachError::Lexicon {
            path: path.display().to_string(),
            reason: format!("line {}: {e}", e.line()),
        })?;
        if entry.format != FORMAT || entry.version > VERSION {
            return Err(TeachError::Lexicon {
                path: path.display().to_string(),
                reason: format!(
                    "not a lexicon verb file of version {VERSION} or older (format `{}`, version {})",
                    entry.format, entry.version
                ),
            });
        }
        Ok(Some(entry))
    }

    /// Writes a verb's entry atomically (see the module docs).
    pub fn put(&self, entry: &LexiconEntry) -> Result<(), TeachError> {
        let path = self.path(&entry.name()?);
        let bad = |e: std::io::Error| TeachError::Lexicon {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let text = serde_json::to_string_pretty(entry).map_err(|e| TeachError::Lexicon {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let mut tmp = tempfile::Builder::new()
            .prefix(".tmp")
            .tempfile_in(&self.dir)
            .map_err(bad)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            tmp.as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644))
                .map_err(bad)?;
        }
        tmp.write_all(text.as_bytes()).map_err(bad)?;
        tmp.write_all(b"\n").map_err(bad)?;
        tmp.as_file().sync_all().map_err(bad)?;
        tmp.persist(&path).map_err(|e| bad(e.error))?;
        // The rename itself must reach the disk before the next step counts as saved.
        if let Ok(dir) = std::fs::File::open(&self.dir) {
            let _ = dir.sync_all();
        }
        Ok(())
    }

    /// A verb's current model: the learned one, or a composed verb composed from the current
    /// models of its parts.
    pub fn model(&self, verb: &str) -> Result<VerbModel, TeachError> {
        self.model_at(verb, 0)
    }

    fn model_at(&self, verb: &str, depth: usize) -> Result<VerbModel, TeachError> {
        let missing = || {
            TeachError::Invalid(format!(
                "the lexicon in {} has no verb `{verb}`",
                self.dir.display()
            ))
        };
        if depth > 16 {
            return Err(TeachError::Invalid(format!(
                "definitions nest too deeply at `{verb}` (a cycle?)"
            )));
        }
        let entry = self.get(verb)?.ok_or_else(missing)?;
        let path = self.path(verb).display().to_string();
        match (&entry.definition, entry.model) {
            (Some(text), _) => {
                let def = Definition::parse(text)?;
                let mut parts = HashMap::new();
                for name in def.body.verbs() {
                    parts.insert(name.to_string(), self.model_at(name, depth + 1)?);
                }
                Ok(compose(&def, &parts)?)
            }
            (None, Some(saved)) => VerbModel::from_saved(saved).map_err(|e| TeachError::Lexicon {
                path,
                reason: e.to_string(),
            }),
            (None, None) => Err(TeachError::Lexicon {
                path,
                reason: "neither a model nor a definition".into(),
            }),
        }
    }

    /// Adds a composed verb. Its parts must be in the lexicon, in one world.
    pub fn define(&self, definition: &str) -> Result<LexiconEntry, TeachError> {
        let def = Definition::parse(definition)?;
        let mut world = None;
        let mut parts = HashMap::new();
        for part in def.body.verbs() {
            let entry = self.get(part)?.ok_or_else(|| {
                TeachError::Invalid(format!(
                    "`{part}` is not in the lexicon in {}; teach it (or define it) first",
                    self.dir.display()
                ))
            })?;
            if world.as_ref().is_some_and(|w: &String| *w != entry.world) {
                return Err(TeachError::Invalid(format!(
                    "the parts of `{}` come from different worlds",
                    def.head
                )));
            }
            world = Some(entry.world.clone());
            parts.insert(part.to_string(), self.model(part)?);
        }
        if let Some(existing) = self.get(&def.head.name)? {
            if existing.definition.is_none() {
                return Err(TeachError::Invalid(format!(
                    "`{}` is already a taught verb in the lexicon; a definition would hide what it learned",
                    def.head.name
                )));
            }
        }
        // Composing before saving checks the definition against the parts' roles, so a bad
        // definition leaves the lexicon as it was.
        compose(&def, &parts)?;
        let entry = LexiconEntry {
            format: FORMAT.into(),
            version: VERSION,
            signature: def.head.to_string(),
            world: world.unwrap_or_else(|| "2d".into()),
            definition: Some(definition.to_string()),
            model: None,
            traces: Vec::new(),
            episodes: Vec::new(),
            progress: None,
        };
        self.put(&entry)?;
        Ok(entry)
    }
}
