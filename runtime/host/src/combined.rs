//! The combined model that the host offers planners (the `combined-model` import).
//!
//! A run that hosts a planner installs an implementation with
//! [`set_combined_model`](crate::Instance::set_combined_model); a planner called without one
//! traps with a message saying so.

use crate::bindings::enact::plugin::combined_model::{Node, Transition};

/// The search problem a planner sees: Algorithm 2's product of a world and a verb machine.
pub trait CombinedModel: Send {
    /// The node to plan from.
    fn root(&mut self) -> Node;
    /// The number of actions.
    fn action_count(&mut self) -> u32;
    /// One simulated step; an error names what was wrong (an unknown node, say).
    fn step(&mut self, origin: Node, action: u32, seed: u64) -> Result<Transition, String>;
    /// Φ at a node.
    fn heuristic(&mut self, target: Node) -> Result<Option<u32>, String>;
    /// A fingerprint of a node's state, for duplicate detection.
    fn fingerprint(&mut self, target: Node) -> Result<u64, String>;
    /// Nodes the planner no longer needs.
    fn release(&mut self, nodes: Vec<Node>);
}
