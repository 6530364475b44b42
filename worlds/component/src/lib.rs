//! The 2D and 3D worlds (`enact-worlds`) behind the `world-model` world. The scenario text of
//! the last `vocabulary` or `reset` call fixes the objects that `step` simulates.

use enact_plugin_sdk::config;
use enact_plugin_sdk::world_model::enact::plugin::types::{
    ObjectDecl, PluginError, WorldVocabulary,
};
use enact_plugin_sdk::world_model::exports::enact::plugin::world_model::Guest;
use enact_worlds::Scenario;
use std::cell::RefCell;

thread_local! {
    /// The scenario in use, with the text it was parsed from (parsing once per scenario).
    static SCENARIO: RefCell<Option<(String, Scenario)>> = const { RefCell::new(None) };
}

fn with_scenario<T>(text: &str, f: impl FnOnce(&Scenario) -> T) -> Result<T, PluginError> {
    SCENARIO.with_borrow_mut(|slot| {
        if slot.as_ref().is_none_or(|(t, _)| t != text) {
            let s = Scenario::parse(text).map_err(|e| PluginError::InvalidInput(e.to_string()))?;
            *slot = Some((text.to_string(), s));
        }
        match slot {
            Some((_, s)) => Ok(f(s)),
            None => Err(PluginError::Failed("no scenario".into())),
        }
    })
}

struct Worlds;

impl Guest for Worlds {
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &[]).map_err(PluginError::InvalidConfig)
    }

    fn vocabulary(scenario: String) -> Result<WorldVocabulary, PluginError> {
        with_scenario(&scenario, |s| {
            let v = enact_worlds::vocabulary(s);
            WorldVocabulary {
                objects: v
                    .objects
                    .into_iter()
                    .map(|(name, class)| ObjectDecl { name, class })
                    .collect(),
                attributes: v.attributes,
                actions: v.actions,
            }
        })
    }

    fn reset(scenario: String, seed: u64) -> Result<Vec<f64>, PluginError> {
        with_scenario(&scenario, |s| enact_worlds::reset(s, seed))
    }

    fn step(state: Vec<f64>, action: u32, seed: u64) -> Result<Vec<f64>, PluginError> {
        SCENARIO.with_borrow(|slot| match slot {
            None => Err(PluginError::Failed(
                "`step` before `vocabulary` or `reset`: no scenario".into(),
            )),
            Some((_, s)) => enact_worlds::step(s, &state, action, seed)
                .map_err(|e| PluginError::InvalidInput(e.to_string())),
        })
    }
}

enact_plugin_sdk::world_model::export_world_model!(Worlds);
