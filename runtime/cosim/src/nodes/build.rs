//! A node's behaviour built from its graph entry.

use super::*;

/// The plugin loader of a node: one runtime for the node's whole life (a teaching graph's node
/// builds its part again for every episode), each instance in the node's sandbox.
pub(super) fn plugins_for(spec: &NodeSpec) -> Plugins {
    let mut sandbox = Sandbox::default();
    if let Some(deadline) = spec.deadline_s {
        // Checked when the graph was read: positive and at most a day.
        sandbox.call_deadline = Duration::from_secs_f64(deadline);
    }
    Plugins {
        runtime: None,
        sandbox,
    }
}

pub(super) fn build(
    graph: &Graph,
    name: &str,
    spec: &NodeSpec,
    context: &RunContext,
    episode: Option<&crate::message::EpisodeSpec>,
    plugins: &mut Plugins,
) -> Result<Box<dyn Behaviour>, CosimError> {
    let plugin = spec.plugin.as_deref();
    Ok(match spec.kind {
        NodeKind::Environment => Box::new(WorldNode {
            world: plugins.world(&source(plugin, "builtin:worlds"), context, &spec.settings)?,
            seed: graph.run.seed,
            state: Vec::new(),
        }),
        NodeKind::Extractor => Box::new(ExtractorNode {
            relations: plugins
                .relations(&source(plugin, "builtin:spatial-fluents"), &spec.settings)?,
            previous: None,
        }),
        NodeKind::Tracker => Box::new(TrackerNode {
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
            lesson: match (episode, &graph.teach) {
                (Some(e), Some(teach)) => Some((
                    enact_teach::Task::parse(&e.name, &e.scenario)?,
                    e.seed,
                    teach.demonstrations,
                )),
                _ => None,
            },
        }),
        NodeKind::Learner => Box::new(LearnerNode {
            learner: match source(plugin, "builtin:vfsm-learner") {
                PluginSource::Native => LearnerEngine::Native(Box::new(context.verb.clone())),
                other => {
                    let learner = VerbLearner::new(
                        &plugins.load(&other)?,
                        plugins.sandbox.clone(),
                        pairs(&spec.settings),
                    )?;
                    LearnerEngine::Component(Arc::new(ComponentVerb::load(
                        learner,
                        &context.verb.to_json(),
                    )?))
                }
            },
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
