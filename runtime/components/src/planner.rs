//! Planner components behind the executor's [`PlannerComponent`]: the component searches the
//! combined model through the host's `combined-model` import.

use crate::plugin;
use enact_exec::{ExecError, PlannerComponent, SharedCombined};
use enact_host::bindings::enact::plugin::combined_model::Transition as WitTransition;
use enact_planning::{Mdp, Plan};

/// A planner component, as the executor calls it.
pub struct ComponentPlanner(pub enact_host::Planner);

impl PlannerComponent for ComponentPlanner {
    fn attach(&mut self, model: SharedCombined) {
        self.0.set_combined_model(Box::new(HostCombined(model)));
    }

    fn recommend(&mut self, seed: u64, remaining: u32) -> Result<Plan, ExecError> {
        let plan = self.0.recommend(seed, remaining).map_err(plugin)?;
        Ok(Plan {
            actions: plan.actions,
            expanded: plan.expanded,
            reaches_goal: plan.reaches_goal,
        })
    }
}

/// The combined model as the host's `combined-model` import serves it to a planner component.
pub struct HostCombined(pub SharedCombined);

impl enact_host::CombinedModel for HostCombined {
    fn root(&mut self) -> u32 {
        0
    }
    fn action_count(&mut self) -> u32 {
        Mdp::action_count(&mut *self.0.lock())
    }
    fn step(&mut self, origin: u32, action: u32, seed: u64) -> Result<WitTransition, String> {
        let t = Mdp::step(&mut *self.0.lock(), origin, action, seed).map_err(|e| e.to_string())?;
        Ok(WitTransition {
            next: t.next,
            reward: t.reward,
            terminal: t.terminal,
            heuristic: t.heuristic,
        })
    }
    fn heuristic(&mut self, target: u32) -> Result<Option<u32>, String> {
        Mdp::heuristic(&mut *self.0.lock(), target).map_err(|e| e.to_string())
    }
    fn fingerprint(&mut self, target: u32) -> Result<u64, String> {
        Mdp::fingerprint(&mut *self.0.lock(), target).map_err(|e| e.to_string())
    }
    fn release(&mut self, nodes: Vec<u32>) {
        self.0.lock().release(&nodes);
    }
}
