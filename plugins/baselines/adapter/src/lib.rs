//! The host's `simulator` import as an [`enact_baselines::Simulator`], and the conversions the
//! policy-learner components share. Host failures trap the call (the imports are trappable on
//! the host side), so this simulator never fails on its own.

use enact_baselines::{Decision, Moment, Simulator};
use enact_plugin_sdk::policy_learner::enact::plugin::simulator;
use enact_plugin_sdk::policy_learner::exports::enact::plugin::policy_learner as wit;

/// The simulator the host provides.
pub struct HostSim;

impl Simulator for HostSim {
    type Error = std::convert::Infallible;
    fn action_count(&mut self, task: u32) -> Result<u32, Self::Error> {
        Ok(simulator::action_count(task))
    }
    fn idle_action(&mut self, task: u32) -> Result<u32, Self::Error> {
        Ok(simulator::idle_action(task))
    }
    fn reset(&mut self, task: u32, seed: u64) -> Result<Moment, Self::Error> {
        Ok(simulator::reset(task, seed))
    }
    fn step(&mut self, origin: Moment, action: u32, seed: u64) -> Result<Moment, Self::Error> {
        Ok(simulator::step(origin, action, seed))
    }
    fn relations(&mut self, at: Moment) -> Result<Vec<u32>, Self::Error> {
        Ok(simulator::relations(at))
    }
    fn fingerprint(&mut self, at: Moment) -> Result<u64, Self::Error> {
        Ok(simulator::fingerprint(at))
    }
    fn release(&mut self, moments: &[Moment]) {
        simulator::release(moments);
    }
}

/// A decision for the host.
pub fn decision(d: Decision) -> wit::Decision {
    wit::Decision {
        action: d.action,
        intended: d.intended,
        expanded: d.expanded,
    }
}

/// The verb's name in a signature such as `deliver(Robot,Object,Target)`.
pub fn verb_name(signature: &str) -> Result<&str, String> {
    match signature.split_once('(') {
        Some((name, rest)) if !name.trim().is_empty() && rest.ends_with(')') => Ok(name.trim()),
        _ => Err(format!(
            "`{signature}` is not a signature such as `go(Robot,Target)`"
        )),
    }
}
