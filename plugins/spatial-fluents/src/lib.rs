//! The spatial fluent extractor of `enact-worlds` behind the `fluent-extractor` world. The
//! relations and their thresholds are documented in `enact_worlds::fluents`.

use enact_plugin_sdk::fluent_extractor::enact::plugin::types::{
    FluentDecl, PluginError, WorldVocabulary,
};
use enact_plugin_sdk::fluent_extractor::exports::enact::plugin::fluent_extractor::Guest;
use enact_plugin_sdk::{config, index_set};
use enact_worlds::fluents::Extractor;
use std::cell::RefCell;

thread_local! {
    static EXTRACTOR: RefCell<Option<Extractor>> = const { RefCell::new(None) };
}

struct SpatialFluents;

impl Guest for SpatialFluents {
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &[]).map_err(PluginError::InvalidConfig)
    }

    fn declare(vocabulary: WorldVocabulary) -> Result<Vec<FluentDecl>, PluginError> {
        let v = enact_worlds::Vocabulary {
            objects: vocabulary
                .objects
                .into_iter()
                .map(|o| (o.name, o.class))
                .collect(),
            attributes: vocabulary.attributes,
            actions: vocabulary.actions,
        };
        let x = Extractor::new(&v).map_err(PluginError::InvalidInput)?;
        let decls = x
            .fluents()
            .iter()
            .map(|f| FluentDecl {
                predicate: f.predicate.to_string(),
                args: f.args.clone(),
            })
            .collect();
        EXTRACTOR.set(Some(x));
        Ok(decls)
    }

    fn extract(previous: Option<Vec<f64>>, current: Vec<f64>) -> Result<Vec<u64>, PluginError> {
        EXTRACTOR.with_borrow(|x| match x {
            None => Err(PluginError::Failed("`extract` before `declare`".into())),
            Some(x) => x
                .extract(previous.as_deref(), &current)
                .map(index_set::from_indices)
                .map_err(PluginError::InvalidInput),
        })
    }
}

enact_plugin_sdk::fluent_extractor::export_fluent_extractor!(SpatialFluents);
