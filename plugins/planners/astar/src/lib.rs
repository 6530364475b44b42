//! A* (deterministic worlds) over the host's combined model. Settings: `max-expansions`
//! (default 10000), `max-depth` (default 30).

use enact_planner_adapter::{to_wit, HostModel};
use enact_planning::{astar_continuing, AstarConfig, GardenPath};
use enact_plugin_sdk::config;
use enact_plugin_sdk::planner::enact::plugin::types::PluginError;
use enact_plugin_sdk::planner::exports::enact::plugin::planner::{Guest, Plan};
use std::cell::{Cell, RefCell};

thread_local! {
    static CONFIG: Cell<AstarConfig> = Cell::new(AstarConfig::default());
    // The last plan, continued while the execution follows it (as the host's native A* does).
    static PATH: RefCell<GardenPath> = RefCell::new(GardenPath::default());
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
        PATH.with_borrow_mut(GardenPath::clear);
        Ok(())
    }

    fn recommend(_seed: u64, max_depth: u32) -> Result<Plan, PluginError> {
        let c = CONFIG.get();
        let Ok(plan) = PATH.with_borrow_mut(|path| {
            astar_continuing(
                &mut HostModel,
                AstarConfig {
                    max_depth: c.max_depth.min(max_depth),
                    ..c
                },
                path,
            )
        });
        Ok(to_wit(plan))
    }
}

enact_plugin_sdk::planner::export_planner!(Astar);
