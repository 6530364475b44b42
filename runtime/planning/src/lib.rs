//! # enact-planning: A* and UCT over the combined model
//!
//! Both planners search an [`Mdp`]: nodes held by the model, a step that may be stochastic
//! (driven by a seed), a reward (0 at success, -1 otherwise, as in Section V-B) and the verb
//! machine's heuristic Φ. They know nothing of worlds or verbs, so they serve every world, every
//! relation set and every verb model, and compile to WebAssembly unchanged.

pub mod astar;
pub mod seeds;
pub mod uct;

pub use astar::{astar, astar_continuing, AstarConfig, GardenPath};
pub use seeds::mix;
pub use uct::{uct, UctConfig};

/// What one simulated step gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition<N> {
    /// The node reached.
    pub next: N,
    /// Its reward: 0 at the verb's success, -1 otherwise.
    pub reward: f64,
    /// The verb machine accepted or was violated.
    pub terminal: bool,
    /// Φ at `next`; `None` is infinite (violated).
    pub heuristic: Option<u32>,
}

impl<N> Transition<N> {
    /// Whether the step reached the verb's success.
    pub fn succeeded(&self) -> bool {
        self.terminal && self.reward == 0.0
    }
}

/// A search problem: the combined model of Algorithm 2 as planners see it.
pub trait Mdp {
    /// A node (a combined state) held by the model.
    type Node: Copy;
    /// What can go wrong in the model (a plugin failing, say).
    type Error;
    /// The node to plan from.
    fn root(&mut self) -> Self::Node;
    /// Actions are `0..action_count()`.
    fn action_count(&mut self) -> u32;
    /// One step from `origin`; deterministic given `seed`.
    fn step(
        &mut self,
        origin: Self::Node,
        action: u32,
        seed: u64,
    ) -> Result<Transition<Self::Node>, Self::Error>;
    /// Φ at a node.
    fn heuristic(&mut self, node: Self::Node) -> Result<Option<u32>, Self::Error>;
    /// A fingerprint of the node's state, equal for equal states (for duplicate detection).
    fn fingerprint(&mut self, node: Self::Node) -> Result<u64, Self::Error>;
}

/// The result of one search.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The intended actions from the root; the first is the recommendation (empty if the root
    /// is terminal).
    pub actions: Vec<u32>,
    /// Nodes expanded (A*) or simulations run (UCT).
    pub expanded: u64,
    /// Whether the plan reaches the verb's success in the model.
    pub reaches_goal: bool,
}
