//! # enact-components: plugin components behind the executor's traits
//!
//! `enact-exec` runs Algorithm 2 over four traits and knows nothing of wasm. This crate is where
//! the components loaded by `enact-host` meet them:
//!
//! | executor trait | component adapter | plugin kind (WIT world) |
//! |---|---|---|
//! | [`WorldSim`](enact_exec::WorldSim) | [`ComponentWorld`] | `world-model` |
//! | [`Relations`](enact_exec::Relations) | [`ComponentRelations`] | `fluent-extractor` |
//! | [`VerbMachine`](enact_exec::VerbMachine) | [`ComponentVerb`] | `verb-learner` |
//! | [`PlannerComponent`](enact_exec::PlannerComponent) | [`ComponentPlanner`] | `planner` |
//!
//! A plugin's error reaches the executor as [`ExecError::Plugin`](enact_exec::ExecError), the
//! [`HostError`](enact_host::HostError) inside it naming the plugin.

mod planner;
mod verb;
mod world;

pub use planner::{ComponentPlanner, HostCombined};
pub use verb::ComponentVerb;
pub use world::{ComponentRelations, ComponentWorld};

/// A host error as the executor carries it.
pub fn plugin(error: enact_host::HostError) -> enact_exec::ExecError {
    enact_exec::ExecError::Plugin(Box::new(error))
}
