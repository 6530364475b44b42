//! The nodes of a graph and the lockstep loop that drives each of them.
//!
//! A node acts on step `k` only when it holds all of its inputs for `k` (the environment reads
//! the action of step `k - 1`). It publishes its outputs for `k`, then waits for `k + 1`. The
//! nodes compute exactly what [`enact_exec::execute`] computes, split at the topics: the same
//! seeds, the same search ([`enact_exec::plan_step`]), so a run's trace does not depend on
//! where its nodes run.

use crate::context::{render_observed, RunContext};
use crate::graph::{Graph, NodeKind, NodeSpec, PluginSource, Port};
use crate::message::{decode, encode, Body, Control, Envelope, FluentDecl, VocabularyDecl};
use crate::transport::{Bus, Mailbox, Outlet};
use crate::CosimError;
use enact_components::{ComponentPlanner, ComponentRelations, ComponentVerb, ComponentWorld};
use enact_exec::combined::{Combined, Lifting, Node as CombinedNode};
use enact_exec::{
    plan_step, NativeRelations, NativeWorld, PlannerChoice, PlannerComponent, Planning, Relations,
    SharedCombined, VerbMachine, WorldSim,
};
use enact_host::{FluentExtractor, Planner, Runtime, Sandbox, VerbLearner, WorldModel};
use enact_planning::{AstarConfig, UctConfig};
use enact_vfsm::{ActiveSet, Binding, BitSet, Outcome};
use enact_worlds::fluents::GroundFluent;
use enact_worlds::Vocabulary;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The control topic every node and the coordinator share.
pub const CONTROL: &str = "control";

/// Loads components once per node, each instance in the node's sandbox.
struct Plugins {
    runtime: Option<Runtime>,
    sandbox: Sandbox,
}

impl Plugins {
    fn runtime(&mut self) -> Result<&Runtime, CosimError> {
        if self.runtime.is_none() {
            self.runtime = Some(Runtime::new()?);
        }
        self.runtime
            .as_ref()
            .ok_or_else(|| CosimError::Transport("no runtime".into()))
    }

    fn load(&mut self, source: &PluginSource) -> Result<enact_host::Loaded, CosimError> {
        let runtime = self.runtime()?;
        Ok(match source {
            PluginSource::Builtin(name) => {
                let b = enact_builtin_plugins::builtin(name).ok_or_else(|| {
                    CosimError::Plugin(format!("there is no built-in plugin `{name}`"))
                })?;
                runtime.load_bytes(b.name, b.wasm)?
            }
            PluginSource::File(path) => runtime.load_file(path)?,
            PluginSource::Native => {
                return Err(CosimError::Plugin("a native part has no component".into()))
            }
        })
    }

    fn world(
        &mut self,
        source: &PluginSource,
        context: &RunContext,
        settings: &BTreeMap<String, String>,
    ) -> Result<Box<dyn WorldSim + Send>, CosimError> {
        Ok(match source {
            PluginSource::Native => Box::new(NativeWorld {
                scenario: context.scenario.clone(),
            }),
            other => Box::new(ComponentWorld {
                world: WorldModel::new(&self.load(other)?, self.sandbox.clone(), pairs(settings))?,
                scenario: context.scenario_text.clone(),
            }),
        })
    }

    fn relations(
        &mut self,
        source: &PluginSource,
        settings: &BTreeMap<String, String>,
    ) -> Result<Box<dyn Relations + Send>, CosimError> {
        Ok(match source {
            PluginSource::Native => Box::new(NativeRelations::default()),
            other => Box::new(ComponentRelations {
                extractor: FluentExtractor::new(
                    &self.load(other)?,
                    self.sandbox.clone(),
                    pairs(settings),
                )?,
            }),
        })
    }

    fn verb(
        &mut self,
        source: &PluginSource,
        context: &RunContext,
        settings: &BTreeMap<String, String>,
    ) -> Result<Arc<dyn VerbMachine>, CosimError> {
        Ok(match source {
            PluginSource::Native => Arc::new(context.verb.clone()),
            other => {
                let learner =
                    VerbLearner::new(&self.load(other)?, self.sandbox.clone(), pairs(settings))?;
                Arc::new(ComponentVerb::load(learner, &context.verb.to_json())?)
            }
        })
    }
}

fn pairs(settings: &BTreeMap<String, String>) -> Vec<(String, String)> {
    settings
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

fn source(spec: Option<&str>, default: &str) -> PluginSource {
    PluginSource::parse(spec.unwrap_or(default))
}

/// The vocabulary as a message.
pub fn declare_vocabulary(v: &Vocabulary) -> VocabularyDecl {
    VocabularyDecl {
        objects: v.objects.clone(),
        attributes: v.attributes.clone(),
        actions: v.actions.clone(),
    }
}

fn vocabulary_of(d: &VocabularyDecl) -> Vocabulary {
    Vocabulary {
        objects: d.objects.clone(),
        attributes: d.attributes.clone(),
        actions: d.actions.clone(),
    }
}

fn fluents_of(d: &FluentDecl) -> Vec<GroundFluent> {
    d.fluents
        .iter()
        .map(|(p, args)| GroundFluent {
            predicate: enact_exec::intern(p),
            args: args.clone(),
        })
        .collect()
}

/// One step's inputs, by port.
type Inputs = BTreeMap<Port, Envelope>;

/// What a node does with a step's inputs.
trait Behaviour {
    /// The outputs for step `step`. An empty list from the environment ends its part.
    fn act(&mut self, step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError>;
    /// Called once when the run stops.
    fn finish(&mut self) -> Result<(), CosimError> {
        Ok(())
    }
}

fn missing(port: Port) -> CosimError {
    CosimError::Protocol(format!("no {} message", port.name()))
}

struct Environment {
    world: Box<dyn WorldSim + Send>,
    seed: u64,
    state: Vec<f64>,
}

impl Behaviour for Environment {
    fn act(&mut self, step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        if step == 0 {
            let vocabulary = self.world.vocabulary()?;
            self.state = self.world.reset(self.seed)?;
            return Ok(vec![(
                Port::State,
                Body::State {
                    state: self.state.clone(),
                    vocabulary: Some(declare_vocabulary(&vocabulary)),
                },
            )]);
        }
        let action = match inputs.get(&Port::Action).map(|e| &e.body) {
            Some(Body::Action { action }) => *action,
            _ => return Err(missing(Port::Action)),
        };
        let Some(action) = action else {
            return Ok(Vec::new());
        };
        let t = u64::from(step - 1);
        self.state = self
            .world
            .step(&self.state, action, enact_worlds::step_seed(self.seed, t))?;
        Ok(vec![(
            Port::State,
            Body::State {
                state: self.state.clone(),
                vocabulary: None,
            },
        )])
    }
}

struct Extractor {
    relations: Box<dyn Relations + Send>,
    previous: Option<Vec<f64>>,
}

impl Behaviour for Extractor {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::State { state, vocabulary }) = inputs.get(&Port::State).map(|e| &e.body)
        else {
            return Err(missing(Port::State));
        };
        let declared = match vocabulary {
            Some(decl) => {
                let vocabulary = vocabulary_of(decl);
                let fluents = self.relations.declare(&vocabulary)?;
                Some(FluentDecl {
                    vocabulary: decl.clone(),
                    names: fluents
                        .iter()
                        .map(|f| enact_worlds::fluents::render(f, &vocabulary))
                        .collect(),
                    fluents: fluents
                        .into_iter()
                        .map(|f| (f.predicate.to_string(), f.args))
                        .collect(),
                })
            }
            None => None,
        };
        let set = self.relations.extract(self.previous.as_deref(), state)?;
        self.previous = Some(state.clone());
        Ok(vec![(
            Port::Fluents,
            Body::Fluents {
                words: set.words().to_vec(),
                declared,
            },
        )])
    }
}

/// The lifting of a run, built from the extractor's declaration.
fn lifting_from(decl: &FluentDecl, verb: &dyn VerbMachine, binding: &Binding) -> Lifting {
    Lifting::new(
        &fluents_of(decl),
        &vocabulary_of(&decl.vocabulary),
        verb,
        binding,
    )
}

struct Tracker {
    verb: Arc<dyn VerbMachine>,
    binding: Binding,
    lifting: Option<Lifting>,
    node: Option<CombinedNode>,
}

impl Behaviour for Tracker {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::Fluents { words, declared }) = inputs.get(&Port::Fluents).map(|e| &e.body)
        else {
            return Err(missing(Port::Fluents));
        };
        let fluents = BitSet::from_words(words);
        let mut propositions = None;
        if let Some(decl) = declared {
            let lifting = lifting_from(decl, self.verb.as_ref(), &self.binding);
            propositions = Some(lifting.full_names(self.verb.signature()));
            self.lifting = Some(lifting);
        }
        let lifting = self
            .lifting
            .as_ref()
            .ok_or_else(|| CosimError::Protocol("fluents before their declaration".into()))?;
        // The tracker holds no world state: the combined node's state stays empty here.
        let node = match &self.node {
            None => CombinedNode::start(self.verb.as_ref(), lifting, Vec::new(), fluents)?,
            Some(n) => n.then(self.verb.as_ref(), lifting, Vec::new(), fluents)?,
        };
        let out = Body::Stage {
            observed: node.observed.words().to_vec(),
            active: node.active.to_vec(),
            outcome: node.outcome,
            heuristic: node.heuristic,
            propositions,
        };
        self.node = Some(node);
        Ok(vec![(Port::Stage, out)])
    }
}

enum PlannerEngine {
    Native(PlannerChoice),
    Component(Box<ComponentPlanner>),
}

struct PlannerNode {
    verb: Arc<dyn VerbMachine>,
    binding: Binding,
    seed: u64,
    horizon: u32,
    engine: PlannerEngine,
    model: Option<(Box<dyn WorldSim + Send>, Box<dyn Relations + Send>)>,
    lifting: Option<Arc<Lifting>>,
    combined: Option<Arc<Mutex<Combined>>>,
    actions: u32,
    idle: u32,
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
    fn node(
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

struct TeacherNode {
    teacher: enact_teach::Teacher,
    propositions: Vec<String>,
    states: Vec<Vec<String>>,
}

impl Behaviour for TeacherNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::Stage {
            observed,
            propositions,
            ..
        }) = inputs.get(&Port::Stage).map(|e| &e.body)
        else {
            return Err(missing(Port::Stage));
        };
        if let Some(p) = propositions {
            self.propositions = p.clone();
        }
        self.states
            .push(render_observed(observed, &self.propositions));
        match inputs.get(&Port::Action).map(|e| &e.body) {
            Some(Body::Action { action: None }) => {
                let label = self.teacher.label(&self.states)?;
                Ok(vec![(Port::Label, Body::Label { label })])
            }
            Some(Body::Action { .. }) => Ok(Vec::new()),
            _ => Err(missing(Port::Action)),
        }
    }
}

struct ViewerNode {
    trace: crate::trace::TraceBuilder,
    view: Option<crate::trace::LiveView>,
}

impl Behaviour for ViewerNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        for (port, envelope) in inputs {
            self.trace.push(*port, envelope.clone())?;
        }
        if let Some(v) = self.view.as_mut() {
            v.update(&self.trace);
        }
        Ok(Vec::new())
    }
    fn finish(&mut self) -> Result<(), CosimError> {
        if let Some(v) = self.view.take() {
            v.finish()?;
        }
        Ok(())
    }
}

fn build(
    graph: &Graph,
    name: &str,
    spec: &NodeSpec,
    context: &RunContext,
) -> Result<Box<dyn Behaviour>, CosimError> {
    let mut sandbox = Sandbox::default();
    if let Some(deadline) = spec.deadline_s {
        // Checked when the graph was read: positive and at most a day.
        sandbox.call_deadline = Duration::from_secs_f64(deadline);
    }
    let mut plugins = Plugins {
        runtime: None,
        sandbox,
    };
    let plugin = spec.plugin.as_deref();
    Ok(match spec.kind {
        NodeKind::Environment => Box::new(Environment {
            world: plugins.world(&source(plugin, "builtin:worlds"), context, &spec.settings)?,
            seed: graph.run.seed,
            state: Vec::new(),
        }),
        NodeKind::Extractor => Box::new(Extractor {
            relations: plugins
                .relations(&source(plugin, "builtin:spatial-fluents"), &spec.settings)?,
            previous: None,
        }),
        NodeKind::Tracker => Box::new(Tracker {
            verb: plugins.verb(
                &source(plugin, "builtin:vfsm-learner"),
                context,
                &spec.settings,
            )?,
            binding: context.binding.clone(),
            lifting: None,
            node: None,
        }),
        NodeKind::Planner => {
            let world = context.scenario.world;
            let default = enact_teach::teacher::planner_for(world, &context.verb.signature().name);
            let engine = match source(
                plugin,
                match default {
                    PlannerChoice::Astar(_) => "builtin:astar",
                    PlannerChoice::Uct(_) => "builtin:uct",
                },
            ) {
                PluginSource::Native => {
                    PlannerEngine::Native(native_planner(name, default, &spec.settings)?)
                }
                other => PlannerEngine::Component(Box::new(ComponentPlanner(Planner::new(
                    &plugins.load(&other)?,
                    plugins.sandbox.clone(),
                    pairs(&spec.settings),
                )?))),
            };
            // The agent's world model and relations: the planner searches them thousands of
            // times per decision, so they live in the planner's process, not behind a topic.
            let model_world = plugins.world(
                &source(spec.model.as_deref(), "builtin:worlds"),
                context,
                &BTreeMap::new(),
            )?;
            let model_relations = plugins.relations(
                &source(spec.relations.as_deref(), "builtin:spatial-fluents"),
                &BTreeMap::new(),
            )?;
            // The planner tracks the verb inside its search with the same learner as the tracker.
            let tracker_plugin = graph
                .node_of(NodeKind::Tracker)
                .and_then(|t| graph.nodes.get(t))
                .and_then(|t| t.plugin.clone());
            let verb = plugins.verb(
                &source(tracker_plugin.as_deref(), "builtin:vfsm-learner"),
                context,
                &BTreeMap::new(),
            )?;
            Box::new(PlannerNode {
                verb,
                binding: context.binding.clone(),
                seed: graph.run.seed,
                horizon: graph.run.horizon,
                engine,
                model: Some((model_world, model_relations)),
                lifting: None,
                combined: None,
                actions: 0,
                idle: 0,
            })
        }
        NodeKind::Teacher => Box::new(TeacherNode {
            teacher: enact_teach::Teacher::builtin(
                context.scenario.world,
                &context.scenario.command.verb,
            )?,
            propositions: Vec::new(),
            states: Vec::new(),
        }),
        NodeKind::Viewer => {
            let words: Vec<String> = spec
                .sink
                .as_deref()
                .unwrap_or("spawn")
                .split_whitespace()
                .map(String::from)
                .collect();
            let sink = enact_viewer::Sink::parse(&words)
                .map_err(|e| CosimError::Plugin(format!("node `{name}`: sink: {e}")))?;
            Box::new(ViewerNode {
                trace: crate::trace::TraceBuilder::new(context, graph.run.seed),
                view: Some(crate::trace::LiveView::open(&sink, context)?),
            })
        }
    })
}

fn native_planner(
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

/// Sends control messages.
pub struct ControlOutlet(Box<dyn Outlet>);

impl ControlOutlet {
    /// Opens the run's control topic for sending.
    pub fn open(bus: &mut dyn Bus) -> Result<ControlOutlet, CosimError> {
        Ok(ControlOutlet(bus.publisher(CONTROL)?))
    }
    /// Sends one control message.
    pub fn send(&mut self, message: &Control) -> Result<(), CosimError> {
        self.0.send(&encode(message)?)
    }
}

/// Runs one node of a graph until the run stops. Errors are reported on the control topic too,
/// so the coordinator can name the node.
pub fn run_node(graph: &Graph, name: &str, bus: &mut dyn Bus) -> Result<(), CosimError> {
    let mut control = ControlOutlet::open(bus)?;
    let result = drive(graph, name, bus, &mut control);
    if let Err(e) = &result {
        let _ = control.send(&Control::Failed {
            node: name.to_string(),
            error: e.to_string(),
        });
    }
    result
}

fn drive(
    graph: &Graph,
    name: &str,
    bus: &mut dyn Bus,
    control: &mut ControlOutlet,
) -> Result<(), CosimError> {
    let spec = graph
        .nodes
        .get(name)
        .ok_or_else(|| CosimError::Protocol(format!("the graph has no node `{name}`")))?;
    let context = RunContext::load(graph)?;
    let inputs: Vec<Port> = spec
        .kind
        .inputs()
        .iter()
        .copied()
        .filter(|&p| spec.kind != NodeKind::Viewer || graph.published_topic(p).is_some())
        .collect();
    let mut topics = vec![CONTROL.to_string()];
    topics.extend(inputs.iter().map(|&p| graph.input_topic(name, p)));
    let mut mailbox = bus.mailbox(&topics)?;
    let mut outlets: BTreeMap<Port, Box<dyn Outlet>> = BTreeMap::new();
    for &port in spec.kind.outputs() {
        outlets.insert(port, bus.publisher(&graph.output_topic(name, port))?);
    }
    // Plugins are compiled before the node says it is ready, so step 0 is not slower than the rest.
    let mut behaviour = build(graph, name, spec, &context)?;
    let mut early = wait_for_go(name, control, mailbox.as_mut())?.into_iter();

    // The environment reads the previous step's action; everything else reads its own step.
    let lag = |p: Port| u32::from(spec.kind == NodeKind::Environment && p == Port::Action);
    let mut pending: BTreeMap<(u32, Port), Envelope> = BTreeMap::new();
    let mut step = 0u32;
    let patience = Duration::from_secs_f64(graph.run.step_timeout_s * 2.0);
    let mut last_input = Instant::now();
    let mut finished = false;
    loop {
        let needed: Vec<Port> = inputs.iter().copied().filter(|&p| step >= lag(p)).collect();
        let ready = needed
            .iter()
            .all(|&p| pending.contains_key(&(step - lag(p), p)));
        if ready && !finished && spec.kind != NodeKind::Viewer {
            let mut have = Inputs::new();
            for &p in &needed {
                if let Some(e) = pending.remove(&(step - lag(p), p)) {
                    have.insert(p, e);
                }
            }
            let ends = have
                .get(&Port::Action)
                .is_some_and(|e| matches!(e.body, Body::Action { action: None }));
            let outputs = behaviour.act(step, &have)?;
            tracing::debug!(node = name, step, outputs = outputs.len(), "acted");
            for (port, body) in outputs {
                let envelope = Envelope { step, body };
                if let Some(outlet) = outlets.get_mut(&port) {
                    outlet.send(&encode(&envelope)?)?;
                }
            }
            // After the last action nothing more comes for this node; it waits for `Stop`.
            finished = ends;
            step += 1;
            continue;
        }
        let next = match early.next() {
            Some(m) => Some(m),
            None => mailbox.recv(Duration::from_millis(200))?,
        };
        match next {
            Some((0, bytes)) => {
                if let Control::Stop = decode::<Control>(&bytes, CONTROL)? {
                    behaviour.finish()?;
                    return Ok(());
                }
            }
            Some((i, bytes)) => {
                last_input = Instant::now();
                let port = inputs[i - 1];
                let envelope: Envelope = decode(&bytes, &topics[i])?;
                tracing::debug!(node = name, topic = %topics[i], step = envelope.step, "received");
                if spec.kind == NodeKind::Viewer {
                    // A viewer shows each message as it comes; it never holds the run back.
                    let step = envelope.step;
                    behaviour.act(step, &Inputs::from([(port, envelope)]))?;
                } else {
                    pending.insert((envelope.step, port), envelope);
                }
            }
            None if last_input.elapsed() > patience => {
                return Err(CosimError::Protocol(format!(
                    "no input for step {step} in {:.0} s (waiting on {})",
                    patience.as_secs_f64(),
                    needed
                        .iter()
                        .filter(|&&p| !pending.contains_key(&(step - lag(p), p)))
                        .map(|&p| graph.input_topic(name, p))
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            None => {}
        }
    }
}

/// Announces the node until the coordinator says go (announcements repeat: a transport may
/// still be connecting when the first one is sent). Data that arrives first (a faster node
/// already started) is returned, not dropped.
fn wait_for_go(
    name: &str,
    control: &mut ControlOutlet,
    mailbox: &mut dyn Mailbox,
) -> Result<Vec<(usize, Vec<u8>)>, CosimError> {
    let mut early = Vec::new();
    let started = Instant::now();
    loop {
        control.send(&Control::Ready {
            node: name.to_string(),
        })?;
        let until = Instant::now() + Duration::from_millis(100);
        while Instant::now() < until {
            match mailbox.recv(Duration::from_millis(20))? {
                Some((0, bytes)) => match decode::<Control>(&bytes, CONTROL)? {
                    Control::Go => return Ok(early),
                    Control::Stop => {
                        return Err(CosimError::Protocol("stopped before the start".into()))
                    }
                    _ => {}
                },
                Some(data) => early.push(data),
                None => {}
            }
        }
        if started.elapsed() > Duration::from_secs(300) {
            return Err(CosimError::Protocol(
                "the coordinator never started the run".into(),
            ));
        }
    }
}
