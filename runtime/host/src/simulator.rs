//! The simulator that the host offers policy learners (the `simulator` import).
//!
//! A run that hosts a policy learner installs an implementation with
//! [`set_simulator`](crate::Instance::set_simulator); a learner called without one traps with
//! a message saying so.

use crate::bindings::enact::plugin::simulator::Moment;

/// Simulated tasks as a policy learner sees them.
pub trait Simulate: Send {
    /// The number of actions of a task's world.
    fn action_count(&mut self, task: u32) -> Result<u32, String>;
    /// The idle action of a task's world.
    fn idle_action(&mut self, task: u32) -> Result<u32, String>;
    /// The start of a task.
    fn reset(&mut self, task: u32, seed: u64) -> Result<Moment, String>;
    /// One action from a moment.
    fn step(&mut self, origin: Moment, action: u32, seed: u64) -> Result<Moment, String>;
    /// The propositions that hold at a moment.
    fn relations(&mut self, at: Moment) -> Result<Vec<u32>, String>;
    /// A fingerprint of a moment's world state.
    fn fingerprint(&mut self, at: Moment) -> Result<u64, String>;
    /// Moments no longer needed.
    fn release(&mut self, moments: Vec<Moment>);
}
