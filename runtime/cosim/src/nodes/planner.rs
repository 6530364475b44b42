//! The planner node: one search per step on the combined model, native or a component.

use super::*;

pub(super) enum PlannerEngine {
    Native(PlannerChoice),
    Component(Box<ComponentPlanner>),
}

pub(super) struct PlannerNode {
    pub(super) verb: Arc<dyn VerbMachine>,
    pub(super) binding: Binding,
    pub(super) seed: u64,
    pub(super) horizon: u32,
    pub(super) engine: PlannerEngine,
    pub(super) model: Option<(Box<dyn WorldSim + Send>, Box<dyn Relations + Send>)>,
    pub(super) lifting: Option<Arc<Lifting>>,
    pub(super) combined: Option<Arc<Mutex<Combined>>>,
    pub(super) actions: u32,
    pub(super) idle: u32,
}

impl Behaviour for PlannerNode {
    fn act(&mut self, step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let (Some(Body::State { state, vocabulary }), Some(Body::Fluents { words, declared })) = (
            inputs.get(&Port::State).map(|e| &e.body),
            inputs.get(&Port::Fluents).map(|e| &e.body),
        ) else {
            return Err(missing(Port::State));
        };
        let Some(Body::Stage {
            observed,
            active,
            outcome,
            heuristic,
            ..
        }) = inputs.get(&Port::Stage).map(|e| &e.body)
        else {
            return Err(missing(Port::Stage));
        };
        let fluents = BitSet::from_words(words);
        if let (Some(vocabulary), Some(decl)) = (vocabulary, declared) {
            let (mut world, mut relations) = self
                .model
                .take()
                .ok_or_else(|| CosimError::Protocol("a second declaration".into()))?;
            let vocabulary = vocabulary_of(vocabulary);
            if world.vocabulary()? != vocabulary {
                return Err(CosimError::Plugin(
                    "the planner's world model does not match the environment".into(),
                ));
            }
            if relations.declare(&vocabulary)? != fluents_of(decl) {
                return Err(CosimError::Plugin(
                    "the planner's relations differ from the extractor's".into(),
                ));
            }
            // A world component learns the scenario when reset.
            world.reset(self.seed)?;
            let lifting = Arc::new(lifting_from(decl, self.verb.as_ref(), &self.binding));
            self.actions = vocabulary.actions.len() as u32;
            self.idle = vocabulary.idle_action();
            let root = self.node(
                state, &fluents, &lifting, observed, active, *outcome, *heuristic,
            );
            let combined = Arc::new(Mutex::new(Combined::new(
                world,
                relations,
                self.verb.clone(),
                lifting.clone(),
                self.actions,
                root,
            )));
            if let PlannerEngine::Component(p) = &mut self.engine {
                p.attach(SharedCombined(combined.clone()));
            }
            self.lifting = Some(lifting);
            self.combined = Some(combined);
        }
        let (Some(lifting), Some(combined)) = (self.lifting.clone(), self.combined.clone()) else {
            return Err(CosimError::Protocol("state before its declaration".into()));
        };
        // Algorithm 2's stopping rule: done, no path to success, or out of steps.
        if *outcome != Outcome::Incomplete || heuristic.is_none() || step >= self.horizon {
            return Ok(vec![(Port::Action, Body::Action { action: None })]);
        }
        let node = self.node(
            state, &fluents, &lifting, observed, active, *outcome, *heuristic,
        );
        let clock = Instant::now();
        let remaining = self.horizon - step;
        let plan = match &mut self.engine {
            PlannerEngine::Native(choice) => plan_step(
                &combined,
                &node,
                &mut Planning::Native(*choice),
                self.seed,
                step,
                remaining,
            )?,
            PlannerEngine::Component(p) => plan_step(
                &combined,
                &node,
                &mut Planning::Component(&mut **p),
                self.seed,
                step,
                remaining,
            )?,
        };
        let planning_ms = clock.elapsed().as_secs_f64() * 1e3;
        let action = plan.actions.first().copied().unwrap_or(self.idle);
        if action >= self.actions {
            return Err(CosimError::Plugin(format!(
                "the planner chose action {action}, which does not exist"
            )));
        }
        Ok(vec![
            (
                Port::Plan,
                Body::Plan {
                    intended: plan.actions,
                    expanded: plan.expanded,
                    reaches_goal: plan.reaches_goal,
                    planning_ms,
                },
            ),
            (
                Port::Action,
                Body::Action {
                    action: Some(action),
                },
            ),
        ])
    }
}

impl PlannerNode {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn node(
        &self,
        state: &[f64],
        fluents: &BitSet,
        lifting: &Lifting,
        observed: &[u64],
        active: &[u32],
        outcome: Outcome,
        heuristic: Option<u32>,
    ) -> CombinedNode {
        CombinedNode {
            state: state.to_vec(),
            fluents: fluents.clone(),
            relational: lifting.lift(fluents),
            observed: BitSet::from_words(observed),
            active: ActiveSet::from_slice(active),
            outcome,
            heuristic,
        }
    }
}

pub(super) fn native_planner(
    name: &str,
    default: PlannerChoice,
    settings: &BTreeMap<String, String>,
) -> Result<PlannerChoice, CosimError> {
    let number = |key: &str| -> Result<Option<f64>, CosimError> {
        settings
            .get(key)
            .map(|v| {
                v.parse::<f64>().map_err(|_| {
                    CosimError::Plugin(format!(
                        "node `{name}`: setting `{key}` = `{v}` is not a number"
                    ))
                })
            })
            .transpose()
    };
    let algorithm = settings.get("algorithm").map(String::as_str);
    let astar_default = match default {
        PlannerChoice::Astar(c) => c,
        PlannerChoice::Uct(_) => AstarConfig::default(),
    };
    let uct_default = match default {
        PlannerChoice::Uct(c) => c,
        PlannerChoice::Astar(_) => UctConfig::default(),
    };
    let astar = || -> Result<PlannerChoice, CosimError> {
        Ok(PlannerChoice::Astar(AstarConfig {
            max_expansions: number("max-expansions")?
                .map_or(astar_default.max_expansions, |v| v as u64),
            ..astar_default
        }))
    };
    let uct = || -> Result<PlannerChoice, CosimError> {
        Ok(PlannerChoice::Uct(UctConfig {
            gamma: number("gamma")?.unwrap_or(uct_default.gamma),
            iterations: number("iterations")?.map_or(uct_default.iterations, |v| v as u32),
            ..uct_default
        }))
    };
    match (algorithm, default) {
        (Some("astar"), _) | (None, PlannerChoice::Astar(_)) => astar(),
        (Some("uct"), _) | (None, PlannerChoice::Uct(_)) => uct(),
        (Some(other), _) => Err(CosimError::Plugin(format!(
            "node `{name}`: unknown algorithm `{other}` (astar or uct)"
        ))),
    }
}
