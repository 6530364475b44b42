//! What every planner component shares: the host's `combined-model` import as an
//! [`enact_planning::Mdp`], and conversion of plans.
//!
//! The host traps the planner when the combined model fails (an unknown node, a plugin
//! failing), so these calls do not return errors.

use enact_planning::{Mdp, Transition};
use enact_plugin_sdk::planner::enact::plugin::combined_model as host;
use enact_plugin_sdk::planner::exports::enact::plugin::planner::Plan;

/// The host's combined model.
pub struct HostModel;

impl Mdp for HostModel {
    type Node = u32;
    type Error = std::convert::Infallible;

    fn root(&mut self) -> u32 {
        host::root()
    }
    fn action_count(&mut self) -> u32 {
        host::action_count()
    }
    fn step(
        &mut self,
        origin: u32,
        action: u32,
        seed: u64,
    ) -> Result<Transition<u32>, Self::Error> {
        let t = host::step(origin, action, seed);
        Ok(Transition {
            next: t.next,
            reward: t.reward,
            terminal: t.terminal,
            heuristic: t.heuristic,
        })
    }
    fn heuristic(&mut self, node: u32) -> Result<Option<u32>, Self::Error> {
        Ok(host::heuristic(node))
    }
    fn fingerprint(&mut self, node: u32) -> Result<u64, Self::Error> {
        Ok(host::fingerprint(node))
    }
}

/// A plan as the WIT world returns it.
pub fn to_wit(plan: enact_planning::Plan) -> Plan {
    Plan {
        actions: plan.actions,
        expanded: plan.expanded,
        reaches_goal: plan.reaches_goal,
    }
}
