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
    execute, execute_observed, plan_step, Controller, ExecConfig, Execution, PlannerChoice,
    PlannerComponent, PlannerModel, PlannerRequest, Planning, StepRecord, HORIZON,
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
    /// The verb model refused a trace, a signature or a proposition.
    #[error(transparent)]
    Vfsm(#[from] enact_vfsm::VfsmError),
    /// The binding names an object the scenario does not have.
    #[error("the binding names `{0}`, which is not an object of the scenario")]
    UnknownObject(String),
    /// The planner's model of the world is not the environment's.
    #[error("the planner's {0} differs from the environment's")]
    ModelMismatch(&'static str),
    /// A planner chose an action the world does not have.
    #[error("the planner chose action {action}, which does not exist (the world has {actions})")]
    NoSuchAction {
        /// The action chosen.
        action: u32,
        /// How many the world has.
        actions: u32,
    },
    /// A planner's search outgrew what one decision may hold.
    #[error(
        "the search holds {live} nodes and created {created}; one decision may hold at most \
         {max_live} and create at most {max_created} (release the nodes you no longer need)"
    )]
    NodeBudget {
        /// Nodes held.
        live: usize,
        /// Nodes created.
        created: usize,
        /// The most it may hold.
        max_live: usize,
        /// The most it may create.
        max_created: usize,
    },
    /// A planner named a search node the combined model does not hold.
    #[error("node {0} is not held by the combined model")]
    NodeNotHeld(u32),
    /// A planner that is not one of ours.
    #[error("unknown planner `{0}` (astar or uct)")]
    UnknownPlanner(String),
    /// The native relations could not be computed.
    #[error("relations: {0}")]
    Relations(String),
    /// Relations were extracted before they were declared.
    #[error("relations used before `declare`")]
    RelationsNotDeclared,
    /// A ground-truth definition is broken.
    #[error("ground truth: {0}")]
    GroundTruth(String),
}
