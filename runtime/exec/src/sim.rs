//! Worlds and relation extractors as the executor uses them: the traits, and `enact-worlds`
//! linked natively. Their components implement the same traits in `enact-components`; both give
//! the same bits (`enact-worlds` is deterministic across platforms).

use crate::ExecError;
use enact_vfsm::BitSet;
use enact_worlds::fluents::{Extractor, GroundFluent};
use enact_worlds::{Scenario, Vocabulary};

/// A world to act in or to simulate.
pub trait WorldSim {
    /// The scenario's vocabulary.
    fn vocabulary(&mut self) -> Result<Vocabulary, ExecError>;
    /// The start state.
    fn reset(&mut self, seed: u64) -> Result<Vec<f64>, ExecError>;
    /// One action; pure given the scenario.
    fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, ExecError>;
}

/// A relation extractor.
pub trait Relations {
    /// The ground fluents it reports, for a world.
    fn declare(&mut self, vocabulary: &Vocabulary) -> Result<Vec<GroundFluent>, ExecError>;
    /// The true fluents (indices into the declared list).
    fn extract(&mut self, previous: Option<&[f64]>, current: &[f64]) -> Result<BitSet, ExecError>;
}

/// `enact-worlds` linked natively.
pub struct NativeWorld {
    /// The scenario.
    pub scenario: Scenario,
}

impl WorldSim for NativeWorld {
    fn vocabulary(&mut self) -> Result<Vocabulary, ExecError> {
        Ok(enact_worlds::vocabulary(&self.scenario))
    }
    fn reset(&mut self, seed: u64) -> Result<Vec<f64>, ExecError> {
        Ok(enact_worlds::reset(&self.scenario, seed))
    }
    fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, ExecError> {
        Ok(enact_worlds::step(&self.scenario, state, action, seed)?)
    }
}

/// The spatial relations linked natively.
#[derive(Default)]
pub struct NativeRelations {
    extractor: Option<Extractor>,
}

impl Relations for NativeRelations {
    fn declare(&mut self, vocabulary: &Vocabulary) -> Result<Vec<GroundFluent>, ExecError> {
        let x = Extractor::new(vocabulary).map_err(ExecError::Relations)?;
        let fluents = x.fluents().to_vec();
        self.extractor = Some(x);
        Ok(fluents)
    }
    fn extract(&mut self, previous: Option<&[f64]>, current: &[f64]) -> Result<BitSet, ExecError> {
        let x = self
            .extractor
            .as_ref()
            .ok_or(ExecError::RelationsNotDeclared)?;
        let indices = x.extract(previous, current).map_err(ExecError::Relations)?;
        Ok(indices.into_iter().collect())
    }
}

/// A predicate name as the `'static` string [`GroundFluent`] holds (leaked once per name).
pub fn intern(name: &str) -> &'static str {
    use std::collections::HashSet;
    use std::sync::Mutex;
    static NAMES: Mutex<Option<HashSet<&'static str>>> = Mutex::new(None);
    let mut guard = NAMES.lock().unwrap_or_else(|p| p.into_inner());
    let set = guard.get_or_insert_with(HashSet::new);
    if let Some(&n) = set.get(name) {
        return n;
    }
    let leaked: &'static str = Box::leak(name.to_string().into_boxed_str());
    set.insert(leaked);
    leaked
}
