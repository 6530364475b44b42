//! A planner plugin, called through typed methods. The planner searches the combined model the
//! run installs with [`Planner::set_combined_model`].

use crate::bindings::exports::enact::plugin::planner::Guest;
pub use crate::bindings::exports::enact::plugin::planner::Plan;
use crate::combined::CombinedModel;
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;

/// A planner plugin instance.
pub struct Planner {
    instance: Instance<Guest>,
}

impl Planner {
    /// Instantiates a planner plugin with its settings.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
    ) -> Result<Self, HostError> {
        Ok(Planner {
            instance: Instance::new(loaded, sandbox, config)?,
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    /// The model the planner's `combined-model` imports reach.
    pub fn set_combined_model(&mut self, model: Box<dyn CombinedModel>) {
        self.instance.set_combined_model(model);
    }

    /// One search from the combined model's root, at most `max_depth` steps deep.
    pub fn recommend(&mut self, seed: u64, max_depth: u32) -> Result<Plan, HostError> {
        self.instance
            .call_fallible("recommend", |g, s| g.call_recommend(s, seed, max_depth))
    }
}
