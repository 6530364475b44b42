//! Algorithm 2: plan, act in the environment, observe, extract, track, until the verb machine
//! is terminal or the horizon passes.
//!
//! The environment and the planner's model are separate world instances (the planner only
//! simulates). The environment's step `t` draws its noise from `step_seed(seed, t)` and the
//! planner's search `t` from its own stream of the same seed, so an execution replays exactly.

use crate::combined::{Combined, Lifting, Node, SharedCombined};
use crate::sim::{Relations, WorldSim};
use crate::verb::VerbMachine;
use crate::ExecError;
use enact_planning::{astar_continuing, uct, AstarConfig, Plan, UctConfig};
use enact_vfsm::{Binding, BitSet, Outcome, TraceRecord};
use enact_worlds::fluents::GroundFluent;
use enact_worlds::{Vocabulary, WorldKind};
use serde::Serialize;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Which planner chooses the actions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlannerChoice {
    /// A* (deterministic worlds).
    Astar(AstarConfig),
    /// UCT (stochastic worlds).
    Uct(UctConfig),
}

/// A planner that searches the combined model from outside this crate: a planner component
/// (`enact_components::ComponentPlanner`), reaching the model through the host.
pub trait PlannerComponent {
    /// Gives it the combined model of the execution about to start.
    fn attach(&mut self, model: SharedCombined);
    /// One decision: the plan from the model's root, searched with `seed`, at most `remaining`
    /// steps long.
    fn recommend(&mut self, seed: u64, remaining: u32) -> Result<Plan, ExecError>;
}

/// The most steps of one execution (the paper's cut-off).
pub const HORIZON: u32 = 30;

/// What a user asked of the planner; `None` keeps the choice for the world and verb.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlannerRequest<'a> {
    /// `astar` or `uct`.
    pub algorithm: Option<&'a str>,
    /// A*'s most expansions per search.
    pub max_expansions: Option<u64>,
    /// UCT's discount.
    pub gamma: Option<f64>,
    /// UCT's simulations per decision.
    pub iterations: Option<u32>,
}

impl std::fmt::Display for PlannerChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlannerChoice::Astar(c) => {
                write!(f, "A*, at most {} expansions a step", c.max_expansions)
            }
            PlannerChoice::Uct(c) => write!(f, "UCT, {} simulations a step", c.iterations),
        }
    }
}

impl PlannerChoice {
    /// The planner for a verb in a world, the one place this is decided: A* in the
    /// deterministic 3D world, UCT in the stochastic 2D world, with the verb's discount from
    /// `worlds/verbs/verbs.toml` (`uct_gamma`, default 0.8).
    pub fn for_verb(world: WorldKind, verb: &str) -> PlannerChoice {
        Self::requested(world, verb, &PlannerRequest::default())
            .unwrap_or_else(|_| PlannerChoice::Astar(AstarConfig::default()))
    }

    /// [`PlannerChoice::for_verb`] with what the user asked for.
    pub fn requested(
        world: WorldKind,
        verb: &str,
        request: &PlannerRequest<'_>,
    ) -> Result<PlannerChoice, ExecError> {
        let algorithm = request.algorithm.unwrap_or(match world {
            WorldKind::ThreeD => "astar",
            WorldKind::TwoD => "uct",
        });
        match algorithm {
            "astar" => {
                let mut config = AstarConfig::default();
                if let Some(n) = request.max_expansions {
                    config.max_expansions = n;
                }
                Ok(PlannerChoice::Astar(config))
            }
            "uct" => {
                let mut config = UctConfig::default();
                // A verb without a ground truth here (a user's) keeps the default.
                if let Some(gamma) = crate::ground_truth::uct_gamma(world, verb)? {
                    config.gamma = gamma;
                }
                if let Some(gamma) = request.gamma {
                    config.gamma = gamma;
                }
                if let Some(n) = request.iterations {
                    config.iterations = n;
                }
                Ok(PlannerChoice::Uct(config))
            }
            other => Err(ExecError::UnknownPlanner(other.to_string())),
        }
    }
}

/// Where the planner runs: linked natively, or as a planner component searching the combined
/// model through the host.
pub enum Planning<'a> {
    /// A* or UCT linked natively.
    Native(PlannerChoice),
    /// A planner component.
    Component(&'a mut dyn PlannerComponent),
    /// A controller that picks each action from the world's true state, without a search (the
    /// teacher's scripted demonstrations).
    Controller(&'a mut dyn Controller),
}

/// A policy that picks each action itself from the world's true state: no model, no search.
/// The teacher demonstrates with one where a script of the verb exists.
pub trait Controller {
    /// The action at step `t` (0-based) in `state`.
    fn act(&mut self, state: &[f64], t: u32) -> Result<u32, ExecError>;
}

/// An execution's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecConfig {
    /// Most steps (the paper: 30).
    pub horizon: u32,
    /// The run's seed: start-state sampling, world noise, planner draws.
    pub seed: u64,
}

/// The planner's own copy of the world and the relations (it only simulates).
pub struct PlannerModel {
    /// The world simulator.
    pub world: Box<dyn WorldSim + Send>,
    /// The relation extractor.
    pub relations: Box<dyn Relations + Send>,
}

/// One step of an execution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepRecord {
    /// 1-based step number.
    pub step: u32,
    /// The action taken.
    pub action: String,
    /// Wall-clock time of the planner's search (ms).
    pub planning_ms: f64,
    /// Nodes expanded or simulations run.
    pub expanded: u64,
    /// The planner's intended actions from this step on.
    pub intended: Vec<String>,
    /// Whether the planner's plan reached the verb's success in its model.
    pub plan_reaches_goal: bool,
    /// The world state after the action.
    pub state: Vec<f64>,
    /// The true ground fluents after the action.
    pub fluents: Vec<String>,
    /// The verb's relational state (role-level propositions).
    pub relational: Vec<String>,
    /// Active machine states.
    pub active: Vec<u32>,
    /// The verb's outcome so far.
    pub outcome: Outcome,
    /// Φ after the step (`None` is infinite).
    pub heuristic: Option<u32>,
}

/// A whole execution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Execution {
    /// The verb's signature.
    pub verb: String,
    /// The binding, `Role=object,...`.
    pub binding: String,
    /// The run's seed.
    pub seed: u64,
    /// The outcome at the end.
    pub outcome: Outcome,
    /// The start state.
    pub start_state: Vec<f64>,
    /// The true fluents at the start.
    pub start_fluents: Vec<String>,
    /// The relational state at the start.
    pub start_relational: Vec<String>,
    /// The steps taken.
    pub steps: Vec<StepRecord>,
}

impl Execution {
    /// The execution as a trace of role-level propositions, in the verb model's trace format.
    pub fn trace(&self) -> TraceRecord {
        let mut states = vec![self.start_relational.clone()];
        states.extend(self.steps.iter().map(|s| s.relational.clone()));
        TraceRecord {
            label: None,
            states,
            comment: Some(format!("{} {} seed {}", self.verb, self.binding, self.seed)),
        }
    }

    /// Total planning time (ms).
    pub fn planning_ms(&self) -> f64 {
        self.steps.iter().map(|s| s.planning_ms).sum::<f64>() + 0.0
    }
}

fn names(set: &BitSet, fluents: &[GroundFluent], vocabulary: &Vocabulary) -> Vec<String> {
    set.iter()
        .filter_map(|i| fluents.get(i as usize))
        .map(|f| enact_worlds::fluents::render(f, vocabulary))
        .collect()
}

/// One decision of Algorithm 2: the combined model rerooted at `node` and searched for the
/// step `t` of the run `seed` with `remaining` steps left. The search's seed is derived from the
/// run's, so a decision replays exactly wherever it is made (in this loop or in a planner node
/// of a co-simulation).
pub fn plan_step(
    combined: &Arc<Mutex<Combined>>,
    node: &Node,
    planning: &mut Planning<'_>,
    seed: u64,
    t: u32,
    remaining: u32,
) -> Result<Plan, ExecError> {
    let search_seed = enact_planning::seeds::SEARCH.seed(seed, u64::from(t));
    combined
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .reroot(node.clone());
    Ok(match planning {
        Planning::Native(choice) => {
            let mut model = combined.lock().unwrap_or_else(|p| p.into_inner());
            match *choice {
                PlannerChoice::Astar(c) => {
                    let mut path = std::mem::take(&mut model.garden_path);
                    let plan = astar_continuing(
                        &mut *model,
                        AstarConfig {
                            max_depth: c.max_depth.min(remaining),
                            ..c
                        },
                        &mut path,
                    );
                    model.garden_path = path;
                    plan?
                }
                PlannerChoice::Uct(c) => uct(
                    &mut *model,
                    UctConfig {
                        max_depth: c.max_depth.min(remaining),
                        seed: search_seed,
                        ..c
                    },
                )?,
            }
        }
        Planning::Component(p) => p.recommend(search_seed, remaining)?,
        Planning::Controller(c) => Plan {
            actions: vec![c.act(&node.state, t)?],
            expanded: 0,
            reaches_goal: false,
        },
    })
}

/// Runs Algorithm 2 once. `env` is acted in and observed with `relations`; the planner
/// searches its own [`PlannerModel`] of the same scenario.
pub fn execute(
    env: &mut dyn WorldSim,
    relations: &mut dyn Relations,
    model: PlannerModel,
    verb: Arc<dyn VerbMachine>,
    binding: &Binding,
    config: &ExecConfig,
    planning: &mut Planning<'_>,
) -> Result<Execution, ExecError> {
    execute_observed(
        env,
        relations,
        model,
        verb,
        binding,
        config,
        planning,
        &mut |_| {},
    )
}

/// [`execute`], calling `observe` with the execution so far once it has started and after
/// every step (a viewer streams it live).
#[allow(clippy::too_many_arguments)]
pub fn execute_observed(
    env: &mut dyn WorldSim,
    relations: &mut dyn Relations,
    mut model: PlannerModel,
    verb: Arc<dyn VerbMachine>,
    binding: &Binding,
    config: &ExecConfig,
    planning: &mut Planning<'_>,
    observe: &mut dyn FnMut(&Execution),
) -> Result<Execution, ExecError> {
    let vocabulary = env.vocabulary()?;
    if model.world.vocabulary()? != vocabulary {
        return Err(ExecError::ModelMismatch("world model"));
    }
    for o in &binding.objects {
        if !vocabulary.objects.iter().any(|(n, _)| n == o) {
            return Err(ExecError::UnknownObject(o.clone()));
        }
    }
    let fluents = relations.declare(&vocabulary)?;
    if model.relations.declare(&vocabulary)? != fluents {
        return Err(ExecError::ModelMismatch("set of relations"));
    }
    let lifting = Arc::new(Lifting::new(&fluents, &vocabulary, verb.as_ref(), binding));
    let actions = vocabulary.actions.len() as u32;
    let idle = vocabulary.idle_action();
    // The trace shows every lifted proposition, whatever the verb knows, so it can be learned from.
    let render_rel = |n: &Node| lifting.render_full(&n.observed, verb.signature());

    let start = env.reset(config.seed)?;
    // The planner's world instance must know the scenario too (a component learns it here).
    model.world.reset(config.seed)?;
    let start_fluents = relations.extract(None, &start)?;
    let mut node = Node::start(
        verb.as_ref(),
        &lifting,
        start.clone(),
        start_fluents.clone(),
    )?;
    let combined = Arc::new(Mutex::new(Combined::new(
        model.world,
        model.relations,
        verb.clone(),
        lifting.clone(),
        actions,
        node.clone(),
    )));
    if let Planning::Component(p) = planning {
        p.attach(SharedCombined(combined.clone()));
    }
    let mut execution = Execution {
        verb: verb.signature().to_string(),
        binding: binding.display(verb.signature()),
        seed: config.seed,
        outcome: node.outcome,
        start_state: start,
        start_fluents: names(&start_fluents, &fluents, &vocabulary),
        start_relational: render_rel(&node),
        steps: Vec::new(),
    };
    observe(&execution);
    for t in 0..config.horizon {
        // Done, or the verb has no path to success yet (nothing learned): searching for a goal
        // that does not exist would only burn the planning budget.
        if node.outcome != Outcome::Incomplete || node.heuristic.is_none() {
            break;
        }
        let remaining = config.horizon - t;
        let clock = Instant::now();
        let plan = plan_step(&combined, &node, planning, config.seed, t, remaining)?;
        let planning_ms = clock.elapsed().as_secs_f64() * 1e3;
        let action = plan.actions.first().copied().unwrap_or(idle);
        let state = env.step(
            &node.state,
            action,
            enact_worlds::step_seed(config.seed, u64::from(t)),
        )?;
        let observed = relations.extract(Some(&node.state), &state)?;
        if action >= actions {
            return Err(ExecError::NoSuchAction { action, actions });
        }
        node = node.then(verb.as_ref(), &lifting, state, observed)?;
        tracing::debug!(step = t + 1, action = %vocabulary.actions[action as usize], outcome = %node.outcome, ?node.heuristic, "step");
        execution.steps.push(StepRecord {
            step: t + 1,
            action: vocabulary.actions[action as usize].clone(),
            planning_ms,
            expanded: plan.expanded,
            intended: plan
                .actions
                .iter()
                .map(|&a| vocabulary.actions[a as usize].clone())
                .collect(),
            plan_reaches_goal: plan.reaches_goal,
            state: node.state.clone(),
            fluents: names(&node.fluents, &fluents, &vocabulary),
            relational: render_rel(&node),
            active: node.active.to_vec(),
            outcome: node.outcome,
            heuristic: node.heuristic,
        });
        observe(&execution);
    }
    execution.outcome = node.outcome;
    Ok(execution)
}
