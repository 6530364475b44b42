//! A world-model plugin, called through typed methods.

use crate::bindings::enact::plugin::types::WorldVocabulary;
use crate::bindings::exports::enact::plugin::world_model::Guest;
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;

/// A world-model plugin instance.
pub struct WorldModel {
    instance: Instance<Guest>,
}

impl WorldModel {
    /// Instantiates a world-model plugin with its settings.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
    ) -> Result<Self, HostError> {
        Ok(WorldModel {
            instance: Instance::new(loaded, sandbox, config)?,
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    /// The vocabulary of a scenario (its text).
    pub fn vocabulary(&mut self, scenario: &str) -> Result<WorldVocabulary, HostError> {
        self.instance
            .call_fallible("vocabulary", |g, s| g.call_vocabulary(s, scenario))
    }

    /// The start state of a scenario.
    pub fn reset(&mut self, scenario: &str, seed: u64) -> Result<Vec<f64>, HostError> {
        self.instance
            .call_fallible("reset", |g, s| g.call_reset(s, scenario, seed))
    }

    /// The state after an action (pure given the scenario last passed to `vocabulary` or
    /// `reset`).
    pub fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, HostError> {
        self.instance
            .call_fallible("step", |g, s| g.call_step(s, &state.to_vec(), action, seed))
    }
}
