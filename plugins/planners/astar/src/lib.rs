//! A* (deterministic worlds) over the host's combined model. Settings: `max-expansions`
//! (default 10000), `max-depth` (default 30).

use enact_planner_adapter::{to_wit, HostModel};
use enact_planning::{astar, AstarConfig};
use enact_plugin_sdk::config;
use enact_plugin_sdk::planner::enact::plugin::types::PluginError;
use enact_plugin_sdk::planner::exports::enact::plugin::planner::{Guest, Plan};
use std::cell::Cell;

thread_local! {
    static CONFIG: Cell<AstarConfig> = Cell::new(AstarConfig::default());
}

struct Astar;

impl Guest for Astar {
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &["max-expansions", "max-depth"])
            .map_err(PluginError::InvalidConfig)?;
        let d = AstarConfig::default();
        let c = AstarConfig {
            max_expansions: config::get(&settings, "max-expansions", d.max_expansions)
                .map_err(PluginError::InvalidConfig)?,
            max_depth: config::get(&settings, "max-depth", d.max_depth)
                .map_err(PluginError::InvalidConfig)?,
        };
        CONFIG.set(c);
        Ok(())
    }

    fn recommend(_seed: u64, max_depth: u32) -> Result<Plan, PluginError> {
        let c = CONFIG.get();
        let Ok(plan) = astar(
            &mut HostModel,
            AstarConfig {
                max_depth: c.max_depth.min(max_depth),
                ..c
            },
        );
        Ok(to_wit(plan))
    }
}

enact_plugin_sdk::planner::export_planner!(Astar);
