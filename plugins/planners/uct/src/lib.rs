//! UCT (stochastic worlds) over the host's combined model, with potential-based shaping by Φ.
//! Settings: `iterations` (500), `gamma` (0.8), `exploration` (1.0), `max-depth` (30),
//! `rollout-depth` (15), `rollout-switches` (3), `violation-cost` (10).

use enact_planner_adapter::{to_wit, HostModel};
use enact_planning::{uct, UctConfig};
use enact_plugin_sdk::config;
use enact_plugin_sdk::planner::enact::plugin::types::PluginError;
use enact_plugin_sdk::planner::exports::enact::plugin::planner::{Guest, Plan};
use std::cell::Cell;

thread_local! {
    static CONFIG: Cell<UctConfig> = Cell::new(UctConfig::default());
}

struct Uct;

impl Guest for Uct {
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        let keys = [
            "iterations",
            "gamma",
            "exploration",
            "max-depth",
            "rollout-depth",
            "rollout-switches",
            "violation-cost",
        ];
        config::only(&settings, &keys).map_err(PluginError::InvalidConfig)?;
        let d = UctConfig::default();
        let e = PluginError::InvalidConfig;
        let c = UctConfig {
            iterations: config::get(&settings, "iterations", d.iterations).map_err(e)?,
            gamma: config::get(&settings, "gamma", d.gamma).map_err(e)?,
            exploration: config::get(&settings, "exploration", d.exploration).map_err(e)?,
            max_depth: config::get(&settings, "max-depth", d.max_depth).map_err(e)?,
            rollout_depth: config::get(&settings, "rollout-depth", d.rollout_depth).map_err(e)?,
            rollout_switches: config::get(&settings, "rollout-switches", d.rollout_switches)
                .map_err(e)?,
            violation_cost: config::get(&settings, "violation-cost", d.violation_cost)
                .map_err(e)?,
            seed: 0,
        };
        if !(0.0..=1.0).contains(&c.gamma) {
            return Err(PluginError::InvalidConfig(format!(
                "`gamma` = {} is not in [0, 1]",
                c.gamma
            )));
        }
        CONFIG.set(c);
        Ok(())
    }

    fn recommend(seed: u64, max_depth: u32) -> Result<Plan, PluginError> {
        let c = CONFIG.get();
        let Ok(plan) = uct(
            &mut HostModel,
            UctConfig {
                seed,
                max_depth: c.max_depth.min(max_depth),
                ..c
            },
        );
        Ok(to_wit(plan))
    }
}

enact_plugin_sdk::planner::export_planner!(Uct);
