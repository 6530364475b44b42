//! A fluent-extractor plugin, called through typed methods.

use crate::bindings::enact::plugin::types::{FluentDecl, WorldVocabulary};
use crate::bindings::exports::enact::plugin::fluent_extractor::Guest;
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;

/// A fluent-extractor plugin instance.
pub struct FluentExtractor {
    instance: Instance<Guest>,
    /// How many fluents the last `declare` listed: `extract`'s results are checked against it
    /// before anything is built from them.
    declared: Option<usize>,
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
            declared: None,
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    /// The ground fluents it can report for a world.
    pub fn declare(&mut self, vocabulary: &WorldVocabulary) -> Result<Vec<FluentDecl>, HostError> {
        let fluents = self
            .instance
            .call_fallible("declare", |g, s| g.call_declare(s, vocabulary))?;
        self.declared = Some(fluents.len());
        Ok(fluents)
    }

    /// The true fluents of `current` (as a bitset over the declared list).
    pub fn extract(
        &mut self,
        previous: Option<&[f64]>,
        current: &[f64],
    ) -> Result<Vec<u64>, HostError> {
        let bits = self.instance.call_fallible("extract", |g, s| {
            g.call_extract(s, previous.map(<[f64]>::to_vec).as_ref(), &current.to_vec())
        })?;
        if let Some(declared) = self.declared {
            let (full, rest) = (declared / 64, declared % 64);
            let beyond = bits.iter().enumerate().find_map(|(w, &word)| {
                let allowed = match w.cmp(&full) {
                    std::cmp::Ordering::Less => u64::MAX,
                    std::cmp::Ordering::Equal if rest > 0 => (1u64 << rest) - 1,
                    _ => 0,
                };
                let extra = word & !allowed;
                (extra != 0).then(|| w * 64 + extra.trailing_zeros() as usize)
            });
            if let Some(first) = beyond {
                return Err(HostError::Plugin {
                    plugin: self.name().to_string(),
                    call: "extract".into(),
                    message: format!(
                        "it returned {} words, with fluent {first} true, but declared {declared} fluents",
                        bits.len()
                    ),
                });
            }
        }
        Ok(bits)
    }
}
