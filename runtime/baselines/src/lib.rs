//! # enact-baselines: the baselines of Section VI
//!
//! The maximum-likelihood model after Kollar et al. 2010 ([`ml`]) and apprenticeship learning
//! by inverse RL after Abbeel & Ng 2004 ([`irl`]), with the constants of
//! `../shared/spec/vfsm.md`. Both are *policy learners*: they learn from labelled traces of
//! relational states and choose actions by simulating a world through a [`Simulator`], which
//! the host provides (natively, or to a component through the `simulator` import of
//! `wit/policy-learner.wit`). Relations are proposition ids in the host's numbering.

pub mod irl;
pub mod ml;

use std::collections::HashMap;

/// A moment of a simulation (a world state and the relations that hold in it), held by the
/// simulator.
pub type Moment = u32;

/// The teacher's label of a trace: the one label type of the system.
pub use enact_vfsm::Label;

/// Simulated scenarios ("tasks", numbered by the host).
pub trait Simulator {
    /// What can go wrong (a plugin failing, an unknown task).
    type Error;
    /// Actions of a task's world are `0..action_count`.
    fn action_count(&mut self, task: u32) -> Result<u32, Self::Error>;
    /// The action that waits.
    fn idle_action(&mut self, task: u32) -> Result<u32, Self::Error>;
    /// The start of a task for a seed.
    fn reset(&mut self, task: u32, seed: u64) -> Result<Moment, Self::Error>;
    /// One action; deterministic given the seed.
    fn step(&mut self, origin: Moment, action: u32, seed: u64) -> Result<Moment, Self::Error>;
    /// The propositions that hold at a moment.
    fn relations(&mut self, at: Moment) -> Result<Vec<u32>, Self::Error>;
    /// A fingerprint of the world state at a moment (equal states, equal fingerprints).
    fn fingerprint(&mut self, at: Moment) -> Result<u64, Self::Error>;
    /// Moments the learner no longer needs.
    fn release(&mut self, moments: &[Moment]);
}

/// What a policy decided at one step.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Decision {
    /// The action to take; `None` stops the execution.
    pub action: Option<u32>,
    /// The intended actions from here.
    pub intended: Vec<u32>,
    /// Search effort (sequences scored).
    pub expanded: u64,
}

/// A growing vocabulary of relations (proposition ids) as feature indices.
#[derive(Clone, Debug, Default)]
pub struct Features {
    index: HashMap<u32, usize>,
    ids: Vec<u32>,
}

impl Features {
    /// The feature index of a proposition, adding it if new.
    pub fn intern(&mut self, id: u32) -> usize {
        if let Some(&i) = self.index.get(&id) {
            return i;
        }
        self.ids.push(id);
        self.index.insert(id, self.ids.len() - 1);
        self.ids.len() - 1
    }

    /// The feature index of a proposition, if known.
    pub fn get(&self, id: u32) -> Option<usize> {
        self.index.get(&id).copied()
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}
