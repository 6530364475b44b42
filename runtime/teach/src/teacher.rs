//! The automatic teacher: the verb's ground truth labels any trace, and planning against the
//! ground truth gives a demonstration in the same scenario.
//!
//! The learner never sees the ground truth, only the labelled traces the teacher hands over.

use crate::scenarios::Task;
use crate::TeachError;
use enact_exec::{
    execute, ground_truth, ExecConfig, Execution, NativeRelations, NativeWorld, PlannerChoice,
    PlannerModel, Planning, VerbMachine,
};

use enact_vfsm::{Label, VerbModel};
use enact_worlds::WorldKind;
use std::sync::Arc;

/// The paper's planner for a verb in a world ([`PlannerChoice::for_verb`]): A* with 10,000
/// expansions in the deterministic 3D world, UCT with 500 simulations in the stochastic 2D world.
pub fn planner_for(world: WorldKind, verb: &str) -> PlannerChoice {
    PlannerChoice::for_verb(world, verb)
}

/// The most steps of one execution (the paper's cut-off).
pub use enact_exec::HORIZON;

/// Executes a verb machine natively in a task: Algorithm 2 with the world's planner.
pub fn execute_native(
    task: &Task,
    verb: Arc<dyn VerbMachine>,
    planner: PlannerChoice,
    seed: u64,
) -> Result<Execution, TeachError> {
    let binding = task.binding(verb.signature())?;
    let world = || NativeWorld {
        scenario: task.scenario.clone(),
    };
    let model = PlannerModel {
        world: Box::new(world()),
        relations: Box::new(NativeRelations::default()),
    };
    Ok(execute(
        &mut world(),
        &mut NativeRelations::default(),
        model,
        verb,
        &binding,
        &ExecConfig {
            horizon: HORIZON,
            seed,
        },
        &mut Planning::Native(planner),
    )?)
}

/// The teacher of one verb in one world.
pub struct Teacher {
    world: WorldKind,
    truth: Arc<VerbModel>,
}

impl Teacher {
    /// The teacher of a verb with a ground truth in `worlds/verbs/`.
    pub fn builtin(world: WorldKind, verb: &str) -> Result<Teacher, TeachError> {
        Ok(Teacher::new(world, ground_truth::load(world, verb)?))
    }

    /// A teacher whose ground truth is the given model.
    pub fn new(world: WorldKind, truth: VerbModel) -> Teacher {
        Teacher {
            world,
            truth: Arc::new(truth),
        }
    }

    /// The ground truth.
    pub fn truth(&self) -> &VerbModel {
        &self.truth
    }

    /// The label of a trace of role-level relational states (repeats are compressed away).
    pub fn label<S: AsRef<str>>(&self, states: &[Vec<S>]) -> Result<Label, TeachError> {
        let trace = self.truth.observe_trace(states)?;
        // The outcome of the whole trace is the teacher's label.
        Ok(self.truth.outcome(&trace))
    }

    /// A demonstration in the same scenario and with the same seed as the agent's attempt:
    /// the world's planner searching against the ground truth. Its label is the teacher's own
    /// (a demonstration can fail where the planner does; the protocol then learns nothing
    /// from it).
    pub fn demonstrate(&self, task: &Task, seed: u64) -> Result<(Execution, Label), TeachError> {
        let truth: Arc<dyn VerbMachine> = self.truth.clone();
        let planner = planner_for(self.world, &self.truth.signature().name);
        let demo = execute_native(task, truth, planner, seed)?;
        let label = self.label(&demo.trace().states)?;
        Ok((demo, label))
    }
}
