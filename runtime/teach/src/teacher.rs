//! The automatic teacher: the verb's ground truth labels any trace, and planning against the
//! ground truth gives a demonstration in the same scenario.
//!
//! The learner never sees the ground truth, only the labelled traces the teacher hands over.

use crate::scenarios::Task;
use crate::script::Approach;
use crate::TeachError;
use enact_exec::{
    execute, ground_truth, ExecConfig, Execution, NativeRelations, NativeWorld, PlannerChoice,
    PlannerModel, Planning, VerbMachine,
};

use enact_planning::seeds;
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
    execute_with(task, verb, &mut Planning::Native(planner), seed)
}

/// Executes a verb machine natively in a task, choosing actions with `planning`.
pub fn execute_with(
    task: &Task,
    verb: Arc<dyn VerbMachine>,
    planning: &mut Planning<'_>,
    seed: u64,
) -> Result<Execution, TeachError> {
    let binding = task.binding(verb.signature())?;
    let world = || NativeWorld::new(task.scenario.clone());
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
        planning,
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

    /// A demonstration in the same scenario as the agent's attempt. Where the verb has a script
    /// (`demonstration` in `worlds/verbs/verbs.toml`), the teacher first acts it out
    /// ([`Approach`]), as the authors replayed their scripted action lists. Then, or without a
    /// script, the world's planner searches against the ground truth: with the episode's seed
    /// and the paper's budget, then with fresh seeds and twice the budget each time, up to
    /// [`DEMONSTRATION_ATTEMPTS`] planned attempts. Every attempt is checked against the ground
    /// truth; the first labelled `success` is returned, else the last failure (the protocol
    /// learns nothing from a failed demonstration, and the survey reports it).
    pub fn demonstrate(&self, task: &Task, seed: u64) -> Result<Demonstration, TeachError> {
        let name = &self.truth.signature().name;
        let mut attempts = 0;
        // The verb's script first, where it has one (the authors' way).
        if let Some(script) = ground_truth::demonstration(self.world, name)? {
            if let Some(mut controller) =
                Approach::new(task, self.truth.signature(), &script, seed)?
            {
                let planning = &mut Planning::Controller(&mut controller);
                let demo = self.attempt(task, planning, seed, &mut attempts)?;
                if demo.label == Label::Success {
                    return Ok(demo);
                }
            }
        }
        let base = planner_for(self.world, name);
        let mut retry = 0;
        loop {
            // The first plan takes the episode's seed; each retry a fresh one (numbered by the
            // attempts so far) and twice the budget.
            let (planner, attempt_seed) = match retry {
                0 => (base, seed),
                _ => (
                    with_budget_times(base, 1 << retry),
                    seeds::DEMONSTRATION_RETRY.seed(seed, u64::from(attempts)),
                ),
            };
            let planning = &mut Planning::Native(planner);
            let demo = self.attempt(task, planning, attempt_seed, &mut attempts)?;
            retry += 1;
            if demo.label == Label::Success || retry == DEMONSTRATION_ATTEMPTS {
                return Ok(demo);
            }
        }
    }

    /// One demonstration attempt, labelled by the ground truth; counts it in `attempts`.
    fn attempt(
        &self,
        task: &Task,
        planning: &mut Planning<'_>,
        seed: u64,
        attempts: &mut u32,
    ) -> Result<Demonstration, TeachError> {
        let execution = execute_with(task, self.truth.clone(), planning, seed)?;
        let label = self.label(&execution.trace().states)?;
        *attempts += 1;
        Ok(Demonstration {
            execution,
            label,
            attempts: *attempts,
        })
    }
}

/// How many times the teacher plans a demonstration (after its script, where the verb has one)
/// before it gives up on a scenario.
pub const DEMONSTRATION_ATTEMPTS: u32 = 4;

/// The teacher's demonstration of a verb in one scenario.
pub struct Demonstration {
    /// The execution shown.
    pub execution: Execution,
    /// Its label under the ground truth (`success` unless every attempt failed).
    pub label: Label,
    /// The attempts it took (1: the first).
    pub attempts: u32,
}

/// The planner with `factor` times its search budget (UCT's simulations, A*'s expansions).
fn with_budget_times(planner: PlannerChoice, factor: u32) -> PlannerChoice {
    match planner {
        PlannerChoice::Uct(c) => PlannerChoice::Uct(enact_planning::UctConfig {
            iterations: c.iterations.saturating_mul(factor),
            ..c
        }),
        PlannerChoice::Astar(c) => PlannerChoice::Astar(enact_planning::AstarConfig {
            max_expansions: c.max_expansions.saturating_mul(u64::from(factor)),
            ..c
        }),
    }
}

/// What the survey of the teacher's demonstrations found in one scenario.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SurveyRow {
    /// The verb's name.
    pub verb: String,
    /// The scenario.
    pub scenario: String,
    /// Demonstrations asked for (one per episode seed).
    pub asked: u32,
    /// Those whose first attempt succeeded.
    pub first_attempt: u32,
    /// Those that succeeded within [`DEMONSTRATION_ATTEMPTS`] attempts.
    pub succeeded: u32,
    /// Attempts made in all.
    pub attempts: u32,
}

/// Asks the teacher for a demonstration in every task with each of the first `episodes`
/// episode seeds of the teaching run seeded `seed`, on `threads` threads; `done` is called
/// after each demonstration (for a progress bar).
pub fn survey(
    teacher: &Teacher,
    tasks: &[Task],
    seed: u64,
    episodes: u32,
    threads: usize,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<SurveyRow>, TeachError> {
    let verb = teacher.truth.signature().name.clone();
    let jobs: Vec<(usize, u32)> = (0..tasks.len())
        .flat_map(|t| (0..episodes).map(move |k| (t, k)))
        .collect();
    let results = std::sync::Mutex::new(Vec::new());
    crate::parallel::work_queue(&jobs, threads, |&(t, k)| {
        let outcome = teacher.demonstrate(&tasks[t], crate::protocol::episode_seed(seed, k));
        let failed = outcome.is_err();
        done();
        results
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push((t, outcome));
        if failed {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    });
    let mut rows: Vec<SurveyRow> = tasks
        .iter()
        .map(|task| SurveyRow {
            verb: verb.clone(),
            scenario: task.name.clone(),
            asked: 0,
            first_attempt: 0,
            succeeded: 0,
            attempts: 0,
        })
        .collect();
    for (t, outcome) in results.into_inner().unwrap_or_else(|p| p.into_inner()) {
        let demo = outcome?;
        let row = &mut rows[t];
        row.asked += 1;
        row.attempts += demo.attempts;
        if demo.label == Label::Success {
            row.succeeded += 1;
            if demo.attempts == 1 {
                row.first_attempt += 1;
            }
        }
    }
    Ok(rows)
}

/// Every verb the teacher can be asked to demonstrate: a ground truth with a built-in scenario
/// set, per world.
pub fn demonstrable() -> Result<Vec<(WorldKind, String)>, TeachError> {
    let mut out = Vec::new();
    for world in [WorldKind::TwoD, WorldKind::ThreeD] {
        for name in ground_truth::names(world)? {
            if crate::scenarios::builtin(world, &name).is_ok() {
                out.push((world, name));
            }
        }
    }
    Ok(out)
}
