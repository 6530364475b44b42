//! A fluent-extractor plugin, called through typed methods.

use crate::bindings::enact::plugin::types::{FluentDecl, WorldVocabulary};
use crate::bindings::exports::enact::plugin::fluent_extractor::Guest;
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;

/// A fluent-extractor plugin instance.
pub struct FluentExtractor {
    instance: Instance<Guest>,
}

impl FluentExtractor {
    /// Instantiates a fluent-extractor plugin with its settings.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
    ) -> Result<Self, HostError> {
        Ok(FluentExtractor {
            instance: Instance::new(loaded, sandbox, config)?,
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    /// The ground fluents it can report for a world.
    pub fn declare(&mut self, vocabulary: &WorldVocabulary) -> Result<Vec<FluentDecl>, HostError> {
        self.instance
            .call_fallible("declare", |g, s| g.call_declare(s, vocabulary))
    }

    /// The true fluents of `current` (as a bitset over the declared list).
    pub fn extract(
        &mut self,
        previous: Option<&[f64]>,
        current: &[f64],
    ) -> Result<Vec<u64>, HostError> {
        self.instance.call_fallible("extract", |g, s| {
            g.call_extract(s, previous.map(<[f64]>::to_vec).as_ref(), &current.to_vec())
        })
    }
}
