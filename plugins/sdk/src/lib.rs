//! # enact-plugin-sdk: write Enact plugins in Rust
//!
//! Enable the feature of the kind your plugin implements (`world-model`, `fluent-extractor`,
//! `verb-learner`, `planner` or `policy-learner`), implement the generated `Guest` trait, and export it with the
//! kind's macro:
//!
//! ```ignore
//! use enact_plugin_sdk::fluent_extractor::exports::enact::plugin::fluent_extractor::Guest;
//! struct MyExtractor;
//! impl Guest for MyExtractor { /* init, declare, extract */ }
//! enact_plugin_sdk::fluent_extractor::export_fluent_extractor!(MyExtractor);
//! ```
//!
//! Build with `cargo build --release --target wasm32-wasip2`; check with
//! `enact plugins check target/wasm32-wasip2/release/my_plugin.wasm`. See `docs/plugins.md`.

pub use wit_bindgen;

/// Bindings of the `world-model-plugin` world.
#[cfg(feature = "world-model")]
pub mod world_model {
    wit_bindgen::generate!({
        path: "../../wit",
        world: "enact:plugin/world-model-plugin@0.2.0",
        pub_export_macro: true,
        export_macro_name: "export_world_model",
        default_bindings_module: "enact_plugin_sdk::world_model",
    });
}

/// Bindings of the `fluent-extractor-plugin` world.
#[cfg(feature = "fluent-extractor")]
pub mod fluent_extractor {
    wit_bindgen::generate!({
        path: "../../wit",
        world: "enact:plugin/fluent-extractor-plugin@0.2.0",
        pub_export_macro: true,
        export_macro_name: "export_fluent_extractor",
        default_bindings_module: "enact_plugin_sdk::fluent_extractor",
    });
}

/// Bindings of the `verb-learner-plugin` world.
#[cfg(feature = "verb-learner")]
pub mod verb_learner {
    wit_bindgen::generate!({
        path: "../../wit",
        world: "enact:plugin/verb-learner-plugin@0.2.0",
        pub_export_macro: true,
        export_macro_name: "export_verb_learner",
        default_bindings_module: "enact_plugin_sdk::verb_learner",
    });
}

/// Bindings of the `planner-plugin` world.
#[cfg(feature = "planner")]
pub mod planner {
    wit_bindgen::generate!({
        path: "../../wit",
        world: "enact:plugin/planner-plugin@0.2.0",
        pub_export_macro: true,
        export_macro_name: "export_planner",
        default_bindings_module: "enact_plugin_sdk::planner",
    });
}

/// Bindings of the `policy-learner-plugin` world.
#[cfg(feature = "policy-learner")]
pub mod policy_learner {
    wit_bindgen::generate!({
        path: "../../wit",
        world: "enact:plugin/policy-learner-plugin@0.2.0",
        pub_export_macro: true,
        export_macro_name: "export_policy_learner",
        default_bindings_module: "enact_plugin_sdk::policy_learner",
    });
}

/// One `From` each way between `enact_vfsm::Label` and a contract's enum of the same three cases.
#[cfg(feature = "labels")]
macro_rules! same_three_cases {
    ($wit:ty) => {
        impl From<enact_vfsm::Label> for $wit {
            fn from(label: enact_vfsm::Label) -> Self {
                match label {
                    enact_vfsm::Label::Success => <$wit>::Success,
                    enact_vfsm::Label::Incomplete => <$wit>::Incomplete,
                    enact_vfsm::Label::Violation => <$wit>::Violation,
                }
            }
        }

        impl From<$wit> for enact_vfsm::Label {
            fn from(label: $wit) -> Self {
                match label {
                    <$wit>::Success => enact_vfsm::Label::Success,
                    <$wit>::Incomplete => enact_vfsm::Label::Incomplete,
                    <$wit>::Violation => enact_vfsm::Label::Violation,
                }
            }
        }
    };
}

#[cfg(all(feature = "labels", feature = "verb-learner"))]
same_three_cases!(verb_learner::exports::enact::plugin::verb_learner::Label);
#[cfg(all(feature = "labels", feature = "verb-learner"))]
same_three_cases!(verb_learner::exports::enact::plugin::verb_learner::Outcome);
#[cfg(all(feature = "labels", feature = "policy-learner"))]
same_three_cases!(policy_learner::exports::enact::plugin::policy_learner::Verdict);

/// Index sets (`list<u64>` bitsets) as they cross the boundary.
pub mod index_set {
    /// The set bits of a bitset, in increasing order.
    pub fn iter(words: &[u64]) -> impl Iterator<Item = u32> + '_ {
        words.iter().enumerate().flat_map(|(i, &word)| {
            let mut rest = word;
            std::iter::from_fn(move || {
                if rest == 0 {
                    return None;
                }
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                Some(i as u32 * 64 + bit)
            })
        })
    }

    /// A bitset holding the given indices.
    pub fn from_indices(indices: impl IntoIterator<Item = u32>) -> Vec<u64> {
        let mut words: Vec<u64> = Vec::new();
        for i in indices {
            let w = i as usize / 64;
            if words.len() <= w {
                words.resize(w + 1, 0);
            }
            words[w] |= 1 << (i % 64);
        }
        words
    }
}

/// Reading settings from a plugin's `config` list.
pub mod config {
    use std::str::FromStr;

    /// The value of `key`, parsed, or `default` when absent. The error names the key.
    pub fn get<T: FromStr>(config: &[(String, String)], key: &str, default: T) -> Result<T, String>
    where
        T::Err: std::fmt::Display,
    {
        match config.iter().rev().find(|(k, _)| k == key) {
            None => Ok(default),
            Some((_, v)) => v
                .parse()
                .map_err(|e| format!("setting `{key}` = `{v}`: {e}")),
        }
    }

    /// Refuses keys outside `known`, so a typo in a run's settings is not silently ignored.
    pub fn only(config: &[(String, String)], known: &[&str]) -> Result<(), String> {
        match config.iter().find(|(k, _)| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some((k, _)) => Err(format!(
                "unknown setting `{k}` (known: {})",
                known.join(", ")
            )),
        }
    }
}
