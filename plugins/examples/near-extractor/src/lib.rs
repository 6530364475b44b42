//! Example plugin: reports `Near(a, b)` for every ordered pair of distinct objects whose centres
//! are closer than the `threshold` setting (metres, default 1.0).

use enact_plugin_sdk::fluent_extractor::enact::plugin::log::{log, Level};
use enact_plugin_sdk::fluent_extractor::enact::plugin::types::{
    FluentDecl, PluginError, WorldVocabulary,
};
use enact_plugin_sdk::fluent_extractor::exports::enact::plugin::fluent_extractor::Guest;
use enact_plugin_sdk::{config, index_set};
use std::cell::Cell;

/// What `declare` learned about the world's layout, kept for `extract`.
#[derive(Clone, Copy)]
struct Layout {
    objects: usize,
    stride: usize,
    x: usize,
    y: usize,
}

thread_local! {
    static THRESHOLD: Cell<f64> = const { Cell::new(1.0) };
    static LAYOUT: Cell<Option<Layout>> = const { Cell::new(None) };
}

struct NearExtractor;

impl Guest for NearExtractor {
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &["threshold"]).map_err(PluginError::InvalidConfig)?;
        let threshold: f64 =
            config::get(&settings, "threshold", 1.0).map_err(PluginError::InvalidConfig)?;
        if threshold.is_nan() || threshold <= 0.0 {
            return Err(PluginError::InvalidConfig(
                "`threshold` must be positive".into(),
            ));
        }
        THRESHOLD.set(threshold);
        log(
            Level::Info,
            &format!("near-extractor: threshold {threshold} m"),
        );
        Ok(())
    }

    fn declare(vocabulary: WorldVocabulary) -> Result<Vec<FluentDecl>, PluginError> {
        let find = |name: &str| {
            vocabulary
                .attributes
                .iter()
                .position(|a| a == name)
                .ok_or_else(|| {
                    PluginError::InvalidInput(format!("the world has no `{name}` attribute"))
                })
        };
        let layout = Layout {
            objects: vocabulary.objects.len(),
            stride: vocabulary.attributes.len(),
            x: find("x")?,
            y: find("y")?,
        };
        LAYOUT.set(Some(layout));
        // One fluent per ordered pair (a, b), a != b, in row-major order.
        let n = layout.objects as u32;
        Ok((0..n)
            .flat_map(|a| (0..n).filter(move |&b| b != a).map(move |b| (a, b)))
            .map(|(a, b)| FluentDecl {
                predicate: "Near".into(),
                args: vec![a, b],
            })
            .collect())
    }

    fn extract(_previous: Option<Vec<f64>>, current: Vec<f64>) -> Result<Vec<u64>, PluginError> {
        let Some(l) = LAYOUT.get() else {
            return Err(PluginError::Failed(
                "`extract` called before `declare`".into(),
            ));
        };
        if current.len() != l.objects * l.stride {
            return Err(PluginError::InvalidInput(format!(
                "state has {} values, the world declares {}",
                current.len(),
                l.objects * l.stride
            )));
        }
        let threshold = THRESHOLD.get();
        let pos = |o: usize| (current[o * l.stride + l.x], current[o * l.stride + l.y]);
        let mut index = 0u32;
        let mut near = Vec::new();
        for a in 0..l.objects {
            for b in (0..l.objects).filter(|&b| b != a) {
                let ((ax, ay), (bx, by)) = (pos(a), pos(b));
                if (ax - bx).hypot(ay - by) < threshold {
                    near.push(index);
                }
                index += 1;
            }
        }
        Ok(index_set::from_indices(near))
    }
}

enact_plugin_sdk::fluent_extractor::export_fluent_extractor!(NearExtractor);
