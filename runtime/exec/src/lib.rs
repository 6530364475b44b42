//! # enact-exec: carrying verbs out
//!
//! Section V of the paper: the [`combined`] model of a world and a verb machine (world step,
//! fluent extraction, lifting under the command's binding, verb tracking, reward, Φ), searched
//! by A* or UCT ([`enact_planning`]), inside the [`execute`] loop of Algorithm 2. The world, the
//! relations, the verb and the planner are traits ([`WorldSim`], [`Relations`],
//! [`VerbMachine`], [`PlannerComponent`]) with native implementations here; their components
//! implement them in `enact-components`, so this crate knows nothing of wasm. The
//! [`ground_truth`] verbs are data under `worlds/verbs/`.

pub mod combined;
pub mod engine;
pub mod execute;
pub mod ground_truth;
pub mod sim;
pub mod verb;

pub use combined::Combined;
pub use combined::SharedCombined;
pub use engine::Engine;
pub use execute::{
    execute, execute_observed, plan_step, ExecConfig, Execution, PlannerChoice, PlannerComponent,
    PlannerModel, PlannerRequest, Planning, StepRecord, HORIZON,
};
pub use sim::{intern, NativeRelations, NativeWorld, Relations, WorldSim};
pub use verb::VerbMachine;

use thiserror::Error;

/// What can go wrong while executing a verb.
#[derive(Debug, Error)]
pub enum ExecError {
    /// A plugin failed (it names itself): a component's error, as its adapter reports it.
    #[error(transparent)]
    Plugin(Box<dyn std::error::Error + Send + Sync>),
    /// The world refused a state or an action.
    #[error(transparent)]
    World(#[from] enact_worlds::WorldError),
    /// The verb model or its binding does not fit the scenario.
    #[error("{0}")]
    Binding(String),
    /// A ground-truth definition is broken.
    #[error("ground truth: {0}")]
    GroundTruth(String),
}
