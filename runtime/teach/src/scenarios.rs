//! Scenario sets: the built-in ones (embedded at build time) or a folder of TOML files.

use crate::TeachError;
use enact_vfsm::{Binding, Signature};
use enact_worlds::{Scenario, WorldKind};
use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/scenarios.rs"));

/// One scenario of a set, ready to execute.
#[derive(Clone, Debug)]
pub struct Task {
    /// `verb/NN`, or the file's path for a user's set.
    pub name: String,
    /// The TOML text (components are given the text).
    pub text: String,
    /// The parsed scenario.
    pub scenario: Scenario,
}

impl Task {
    /// Parses a scenario; `name` appears in errors.
    pub fn parse(name: &str, text: &str) -> Result<Task, TeachError> {
        let scenario = Scenario::parse(text)
            .map_err(|e| TeachError::Scenarios(format!("scenario {name}: {e}")))?;
        Ok(Task {
            name: name.to_string(),
            text: text.to_string(),
            scenario,
        })
    }

    /// The command's binding under a verb's signature.
    pub fn binding(&self, signature: &Signature) -> Result<Binding, TeachError> {
        let text = self.scenario.command.binding_pairs();
        Binding::parse(&text.join(","), signature).map_err(|e| {
            TeachError::Scenarios(format!(
                "scenario {}: the command's binding does not fit {signature}: {e}",
                self.name
            ))
        })
    }
}

/// The built-in scenario set of a verb in a world, in file order.
pub fn builtin(world: WorldKind, verb: &str) -> Result<Vec<Task>, TeachError> {
    let key = enact_worlds::world_name(world);
    let tasks = BUILTIN
        .iter()
        .filter(|(w, v, _, _)| *w == key && *v == verb)
        .map(|(_, v, n, text)| Task::parse(&format!("{v}/{n}"), text))
        .collect::<Result<Vec<_>, _>>()?;
    if tasks.is_empty() {
        return Err(TeachError::Scenarios(format!(
            "there is no built-in scenario set for `{verb}` in the {key} world"
        )));
    }
    Ok(tasks)
}

/// The largest scenario file read (a scenario of 256 objects is under 64 KiB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Reads a scenario file: a regular file of at most [`MAX_SCENARIO_BYTES`] (a device or a pipe
/// named `*.toml` is refused, not read without bound).
fn read_scenario(path: &Path) -> Result<String, TeachError> {
    enact_host::files::read_text_bounded(path, MAX_SCENARIO_BYTES)
        .map_err(|e| TeachError::Scenarios(format!("{}: {e}", path.display())))
}

/// Every `*.toml` file of a folder, sorted by name; each must be a scenario of `world`.
pub fn from_dir(dir: &Path, world: WorldKind) -> Result<Vec<Task>, TeachError> {
    let bad = |reason: String| TeachError::Scenarios(format!("{}: {reason}", dir.display()));
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| bad(e.to_string()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    let mut tasks = Vec::new();
    for path in paths {
        let text = read_scenario(&path)?;
        let task = Task::parse(&path.display().to_string(), &text)?;
        if task.scenario.world != world {
            return Err(TeachError::Scenarios(format!(
                "{} is a scenario of the {} world, not the {} world",
                path.display(),
                enact_worlds::world_name(task.scenario.world),
                enact_worlds::world_name(world)
            )));
        }
        tasks.push(task);
    }
    if tasks.is_empty() {
        return Err(bad("no scenario files (*.toml)".into()));
    }
    Ok(tasks)
}
