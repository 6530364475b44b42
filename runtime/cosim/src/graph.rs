//! The graph description: the nodes of a run (each a plugin and its configuration) and the
//! topics that connect them.
//!
//! ```toml
//! [run]
//! scenario = "../scenarios/3d/deliver/01.toml"   # relative to this file
//! seed = 7
//!
//! [nodes.environment]
//! kind = "environment"
//! plugin = "builtin:worlds"
//!
//! [nodes.planner]
//! kind = "planner"
//! plugin = "builtin:astar"
//! settings = { max-expansions = "10000" }
//! ```
//!
//! A node's ports default to topics of the same name (`state`, `fluents`, `stage`, `action`,
//! `plan`, `label`); `inputs`/`outputs` rename them. Every topic has exactly one publisher.

use crate::CosimError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a node does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum NodeKind {
    /// The true world: publishes states, steps on actions.
    Environment,
    /// The fluent extractor: states to true fluents.
    Extractor,
    /// The verb tracker: fluents to the verb machine's stage.
    Tracker,
    /// The planner, searching the agent's own world model combined with the verb.
    Planner,
    /// The teacher: labels the execution once it ends.
    Teacher,
    /// A Rerun sink.
    Viewer,
    /// A teaching graph's learner: relearns the verb from each episode's lesson.
    Learner,
}

/// The kinds of message a topic carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Port {
    /// World states.
    State,
    /// True fluent sets.
    Fluents,
    /// Verb stages: active set, outcome, Φ.
    Stage,
    /// The action to take (or the end of the run).
    Action,
    /// The planner's intended plan and statistics.
    Plan,
    /// The teacher's label.
    Label,
    /// A teaching graph's lesson: the labelled execution and the teacher's demonstration.
    Lesson,
    /// A teaching graph's learned verb model.
    Model,
}

impl Port {
    /// The port's default topic name.
    pub fn name(self) -> &'static str {
        match self {
            Port::State => "state",
            Port::Fluents => "fluents",
            Port::Stage => "stage",
            Port::Action => "action",
            Port::Plan => "plan",
            Port::Label => "label",
            Port::Lesson => "lesson",
            Port::Model => "model",
        }
    }

    /// Every port, in the order of a step (a teaching episode's lesson and model last).
    pub const ALL: [Port; 8] = [
        Port::State,
        Port::Fluents,
        Port::Stage,
        Port::Action,
        Port::Plan,
        Port::Label,
        Port::Lesson,
        Port::Model,
    ];
}

impl NodeKind {
    /// What the node reads.
    pub fn inputs(self) -> &'static [Port] {
        match self {
            NodeKind::Environment => &[Port::Action],
            NodeKind::Extractor => &[Port::State],
            NodeKind::Tracker => &[Port::Fluents],
            NodeKind::Planner => &[Port::State, Port::Fluents, Port::Stage],
            NodeKind::Teacher => &[Port::Stage, Port::Action],
            NodeKind::Viewer => &[
                Port::State,
                Port::Fluents,
                Port::Stage,
                Port::Action,
                Port::Plan,
            ],
            NodeKind::Learner => &[Port::Lesson],
        }
    }

    /// What the node writes.
    pub fn outputs(self) -> &'static [Port] {
        match self {
            NodeKind::Environment => &[Port::State],
            NodeKind::Extractor => &[Port::Fluents],
            NodeKind::Tracker => &[Port::Stage],
            NodeKind::Planner => &[Port::Action, Port::Plan],
            NodeKind::Teacher => &[Port::Label, Port::Lesson],
            NodeKind::Viewer => &[],
            NodeKind::Learner => &[Port::Model],
        }
    }
}

/// The run-wide settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// The scenario file (relative to the graph file); a teaching graph's scenarios are its
    /// `[teach]` section's instead.
    #[serde(default)]
    pub scenario: Option<PathBuf>,
    /// A verb model file (relative to the graph file); the verb's ground truth when absent.
    #[serde(default)]
    pub verb: Option<PathBuf>,
    /// The run's seed (a teaching graph's: the teaching run's, as `enact teach --seed`).
    #[serde(default)]
    pub seed: u64,
    /// Most steps (the paper: 30).
    #[serde(default = "default_horizon")]
    pub horizon: u32,
    /// Longest any step may take before the run gives up naming the silent nodes (seconds).
    #[serde(default = "default_step_timeout")]
    pub step_timeout_s: f64,
    /// Longest the nodes may take to load their plugins and say they are ready (seconds).
    #[serde(default = "default_startup_timeout")]
    pub startup_timeout_s: f64,
}

fn default_startup_timeout() -> f64 {
    300.0
}

fn default_horizon() -> u32 {
    enact_exec::HORIZON
}
fn default_step_timeout() -> f64 {
    120.0
}

/// One node.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// What it does.
    pub kind: NodeKind,
    /// Its plugin: `builtin:NAME`, `native` (linked in, no component) or a `.wasm` path.
    #[serde(default)]
    pub plugin: Option<String>,
    /// Settings handed to the plugin at instantiation.
    #[serde(default)]
    pub settings: BTreeMap<String, String>,
    /// Planner only: the agent's world model it searches (same forms as `plugin`).
    #[serde(default)]
    pub model: Option<String>,
    /// Planner only: the fluent extractor of its world model.
    #[serde(default)]
    pub relations: Option<String>,
    /// Viewer only: `save FILE.rrd`, `spawn [PORT]` or `connect [HOST:PORT]`.
    #[serde(default)]
    pub sink: Option<String>,
    /// Longest one call into this node's plugins may run, in seconds (default 30, at most
    /// [`MAX_TIMEOUT_S`]); a call past it is stopped and the run fails naming the plugin.
    #[serde(default)]
    pub deadline_s: Option<f64>,
    /// Port → topic renames for inputs.
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// Port → topic renames for outputs.
    #[serde(default)]
    pub outputs: BTreeMap<String, String>,
}

/// A teaching graph's `[teach]` section: the verb taught, episode after episode, as
/// `enact teach` teaches it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TeachText {
    verb: String,
    world: String,
    #[serde(default)]
    episodes: Option<u32>,
    #[serde(default)]
    scenarios: Option<PathBuf>,
    #[serde(default)]
    learner: Option<String>,
    #[serde(default)]
    demonstrate: Option<String>,
}

/// What a teaching graph teaches (its `[teach]` section, checked).
#[derive(Clone, Debug)]
pub struct Teaching {
    /// The verb (its ground truth teaches).
    pub verb: String,
    /// The world.
    pub world: enact_worlds::WorldKind,
    /// Episodes in all (`None`: one per scenario).
    pub episodes: Option<u32>,
    /// A folder of scenarios (resolved against the graph file); `None`: the verb's built-in set.
    pub scenarios: Option<PathBuf>,
    /// The learner of a new verb.
    pub learner: enact_vfsm::Learner,
    /// When the teacher demonstrates.
    pub demonstrations: enact_teach::Demonstrations,
}

/// The most episodes a teaching graph may ask for.
pub const MAX_EPISODES: u32 = 10_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraphFile {
    run: RunSettings,
    #[serde(default)]
    teach: Option<TeachText>,
    nodes: BTreeMap<String, NodeSpec>,
}

/// A checked graph.
#[derive(Clone, Debug)]
pub struct Graph {
    /// Where it was read from (for messages and relative paths).
    pub path: PathBuf,
    /// The run settings, paths resolved.
    pub run: RunSettings,
    /// A teaching graph's verb and episodes (`None`: the graph runs one execution).
    pub teach: Option<Teaching>,
    /// The nodes by name.
    pub nodes: BTreeMap<String, NodeSpec>,
}

/// Where a plugin comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PluginSource {
    /// Linked natively (no component).
    Native,
    /// A built-in component, by name.
    Builtin(String),
    /// A component file.
    File(PathBuf),
}

/// The most steps a graph's run may take (the paper's executions take 30).
pub const MAX_HORIZON: u32 = 10_000;

/// The largest graph file read.
const GRAPH_BYTES: u64 = 1 << 20;

/// The longest timeout or deadline a graph may set, in seconds (one day): longer ones are
/// mistakes, and `inf` cannot be waited for.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

impl Graph {
    /// Reads and checks a graph file.
    pub fn load(path: &Path) -> Result<Graph, CosimError> {
        let text = enact_host::files::read_text_bounded(path, GRAPH_BYTES).map_err(|e| {
            CosimError::Graph {
                path: path.to_path_buf(),
                message: format!("cannot read it: {e}"),
            }
        })?;
        Graph::parse(path, &text)
    }

    /// Parses and checks a graph's text; `path` names it and anchors its relative paths.
    pub fn parse(path: &Path, text: &str) -> Result<Graph, CosimError> {
        use enact_worlds::toml_at::{at, Key};
        let bad = |message: String| CosimError::Graph {
            path: path.to_path_buf(),
            message,
        };
        // An error about the value at `keys`, with its line and column.
        let bad_at = |keys: &[Key<'_>], message: String| bad(at(text, keys, message));
        let file: GraphFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        let base = path.parent().unwrap_or(Path::new("."));
        let mut run = file.run;
        run.scenario = run.scenario.map(|p| base.join(p));
        run.verb = run.verb.map(|v| base.join(v));
        let teach = match file.teach {
            None => {
                if run.scenario.is_none() {
                    return Err(bad(
                        "`run.scenario` is missing: name the scenario file the run executes \
                         in (or add a `[teach]` section to teach a verb over many)"
                            .into(),
                    ));
                }
                None
            }
            Some(t) => {
                let key = |field: &'static str| [Key::Name("teach"), Key::Name(field)];
                if run.scenario.is_some() || run.verb.is_some() {
                    let field = if run.scenario.is_some() {
                        "scenario"
                    } else {
                        "verb"
                    };
                    return Err(bad_at(
                        &[Key::Name("run"), Key::Name(field)],
                        format!(
                            "`run.{field}`: a teaching graph takes its scenarios and its verb \
                             from `[teach]` (the verb as learned so far)"
                        ),
                    ));
                }
                let world = enact_teach::lexicon::parse_world(&t.world)
                    .map_err(|e| bad_at(&key("world"), format!("`teach.world`: {e}")))?;
                enact_exec::ground_truth::load(world, &t.verb).map_err(|e| {
                    bad_at(&key("verb"), format!("`teach.verb` = {:?}: {e}", t.verb))
                })?;
                if let Some(n) = t.episodes.filter(|&n| n == 0 || n > MAX_EPISODES) {
                    return Err(bad_at(
                        &key("episodes"),
                        format!("`teach.episodes` = {n}: give 1 to {MAX_EPISODES}"),
                    ));
                }
                let learner = match &t.learner {
                    Some(l) => enact_vfsm::Learner::parse(l)
                        .map_err(|e| bad_at(&key("learner"), format!("`teach.learner`: {e}")))?,
                    None => enact_vfsm::Learner::default(),
                };
                let demonstrations = match &t.demonstrate {
                    Some(d) => enact_teach::Demonstrations::parse(d).map_err(|e| {
                        bad_at(&key("demonstrate"), format!("`teach.demonstrate`: {e}"))
                    })?,
                    None => enact_teach::Demonstrations::default(),
                };
                Some(Teaching {
                    verb: t.verb,
                    world,
                    episodes: t.episodes,
                    scenarios: t.scenarios.map(|p| base.join(p)),
                    learner,
                    demonstrations,
                })
            }
        };
        if run.horizon == 0 || run.horizon > MAX_HORIZON {
            return Err(bad_at(
                &[Key::Name("run"), Key::Name("horizon")],
                format!(
                    "`run.horizon` = {}: give a number of steps from 1 to {MAX_HORIZON}",
                    run.horizon
                ),
            ));
        }
        for (name, value) in [
            ("step_timeout_s", run.step_timeout_s),
            ("startup_timeout_s", run.startup_timeout_s),
        ] {
            if !(value > 0.0 && value <= MAX_TIMEOUT_S) {
                return Err(bad_at(
                    &[Key::Name("run"), Key::Name(name)],
                    format!(
                        "`run.{name}` = {value}: give a number of seconds above 0 and at most \
                     {MAX_TIMEOUT_S} (one day)"
                    ),
                ));
            }
        }
        let mut nodes = file.nodes;
        for (name, node) in nodes.iter_mut() {
            let node_key =
                |field: &'static str| [Key::Name("nodes"), Key::Name(name), Key::Name(field)];
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                return Err(bad_at(
                    &[Key::Name("nodes"), Key::Name(name)],
                    format!("node name `{name}`: use letters, digits, `-` and `_`"),
                ));
            }
            for (field, renames, ports) in [
                ("inputs", &node.inputs, node.kind.inputs()),
                ("outputs", &node.outputs, node.kind.outputs()),
            ] {
                for port in renames.keys() {
                    if !ports.iter().any(|p| p.name() == port) {
                        let keys = [
                            Key::Name("nodes"),
                            Key::Name(name),
                            Key::Name(field),
                            Key::Name(port),
                        ];
                        return Err(bad_at(
                            &keys,
                            format!(
                                "node `{name}`: {field} has no port `{port}` (a {:?} has {})",
                                node.kind,
                                ports
                                    .iter()
                                    .map(|p| p.name())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        ));
                    }
                }
            }
            // Component files are found next to the graph, wherever it is run from.
            for source in [&mut node.plugin, &mut node.model, &mut node.relations] {
                if let Some(PluginSource::File(p)) = source.as_deref().map(PluginSource::parse) {
                    *source = Some(base.join(p).display().to_string());
                }
            }
            if let Some(deadline) = node.deadline_s {
                if !(deadline > 0.0 && deadline <= MAX_TIMEOUT_S) {
                    return Err(bad_at(
                        &node_key("deadline_s"),
                        format!(
                            "node `{name}`: `deadline_s` = {deadline}: give a number of seconds \
                         above 0 and at most {MAX_TIMEOUT_S}"
                        ),
                    ));
                }
            }
            if node.sink.is_some() && node.kind != NodeKind::Viewer {
                return Err(bad_at(
                    &node_key("sink"),
                    format!("node `{name}`: only a viewer has a `sink`"),
                ));
            }
            if (node.model.is_some() || node.relations.is_some()) && node.kind != NodeKind::Planner
            {
                let field = if node.model.is_some() {
                    "model"
                } else {
                    "relations"
                };
                return Err(bad_at(
                    &node_key(field),
                    format!("node `{name}`: only a planner has a `model` or `relations`"),
                ));
            }
        }
        let graph = Graph {
            path: path.to_path_buf(),
            run,
            teach,
            nodes,
        };
        graph.check_topics().map_err(bad)?;
        graph.check_teaching().map_err(bad)?;
        Ok(graph)
    }

    fn check_topics(&self) -> Result<(), String> {
        let mut publishers: BTreeMap<String, (&str, Port)> = BTreeMap::new();
        for (name, node) in &self.nodes {
            for &port in node.kind.outputs() {
                let topic = self.output_topic(name, port);
                if let Some((other, _)) = publishers.insert(topic.clone(), (name, port)) {
                    return Err(format!(
                        "topic `{topic}` has two publishers: `{other}` and `{name}`"
                    ));
                }
            }
        }
        for (name, node) in &self.nodes {
            for &port in node.kind.inputs() {
                let topic = self.input_topic(name, port);
                match publishers.get(&topic) {
                    Some((_, p)) if *p == port => {}
                    Some((other, p)) => {
                        return Err(format!(
                        "node `{name}` reads {} from `{topic}`, but `{other}` publishes {} there",
                        port.name(),
                        p.name()
                    ))
                    }
                    // A viewer shows what there is; everything else needs all its inputs.
                    None if node.kind == NodeKind::Viewer => {}
                    None => {
                        return Err(format!(
                            "node `{name}` reads `{topic}`, which no node publishes"
                        ))
                    }
                }
            }
        }
        for needed in [
            NodeKind::Environment,
            NodeKind::Extractor,
            NodeKind::Tracker,
            NodeKind::Planner,
        ] {
            if !self.nodes.values().any(|n| n.kind == needed) {
                return Err(format!("the graph has no {needed:?} node"));
            }
        }
        Ok(())
    }

    /// A teaching graph has a teacher and a learner and no viewer (yet); any other graph has
    /// no learner.
    fn check_teaching(&self) -> Result<(), String> {
        let has = |kind| self.node_of(kind).is_some();
        match &self.teach {
            None if has(NodeKind::Learner) => Err(
                "a learner node is for a teaching graph: add a `[teach]` section naming the verb, \
                 or remove the learner"
                    .into(),
            ),
            Some(_) if !has(NodeKind::Teacher) || !has(NodeKind::Learner) => {
                Err("a teaching graph (`[teach]`) needs a teacher node and a learner node".into())
            }
            Some(_) if has(NodeKind::Viewer) => Err(
                "a teaching graph cannot have a viewer node yet: a viewer shows one execution"
                    .into(),
            ),
            _ => Ok(()),
        }
    }

    /// The topic a node reads a port from.
    pub fn input_topic(&self, node: &str, port: Port) -> String {
        self.nodes
            .get(node)
            .and_then(|n| n.inputs.get(port.name()))
            .cloned()
            .unwrap_or_else(|| port.name().to_string())
    }

    /// The topic a node writes a port to.
    pub fn output_topic(&self, node: &str, port: Port) -> String {
        self.nodes
            .get(node)
            .and_then(|n| n.outputs.get(port.name()))
            .cloned()
            .unwrap_or_else(|| port.name().to_string())
    }

    /// The topic carrying a port's messages, from whichever node publishes it.
    pub fn published_topic(&self, port: Port) -> Option<String> {
        self.nodes
            .iter()
            .find(|(_, n)| n.kind.outputs().contains(&port))
            .map(|(name, _)| self.output_topic(name, port))
    }

    /// The node of a kind, if the graph has one.
    pub fn node_of(&self, kind: NodeKind) -> Option<&str> {
        self.nodes
            .iter()
            .find(|(_, n)| n.kind == kind)
            .map(|(name, _)| name.as_str())
    }
}

impl PluginSource {
    /// `native`, `builtin:NAME` or a path.
    pub fn parse(text: &str) -> PluginSource {
        if text == "native" {
            PluginSource::Native
        } else if let Some(name) = text.strip_prefix("builtin:") {
            PluginSource::Builtin(name.to_string())
        } else {
            PluginSource::File(PathBuf::from(text))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[run]
scenario = "s.toml"
[nodes.env]
kind = "environment"
[nodes.ex]
kind = "extractor"
[nodes.tr]
kind = "tracker"
[nodes.pl]
kind = "planner"
"#;

    fn parse(text: &str) -> Result<Graph, String> {
        Graph::parse(Path::new("dir/g.toml"), text).map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_connect_the_four_required_nodes() {
        let g = parse(BASE).unwrap();
        assert_eq!(g.run.scenario.as_deref(), Some(Path::new("dir/s.toml")));
        assert_eq!(g.run.horizon, 30);
        assert_eq!(g.input_topic("pl", Port::Stage), "stage");
        assert_eq!(g.published_topic(Port::Fluents).as_deref(), Some("fluents"));
    }

    #[test]
    fn renamed_topics_must_still_meet() {
        let renamed = BASE.replace(
            "kind = \"extractor\"",
            "kind = \"extractor\"\noutputs = { fluents = \"true-fluents\" }",
        );
        let err = parse(&renamed).unwrap_err();
        assert!(
            err.contains("dir/g.toml") && err.contains("`fluents`, which no node publishes"),
            "{err}"
        );
        let both = renamed
            .replace(
                "kind = \"tracker\"",
                "kind = \"tracker\"\ninputs = { fluents = \"true-fluents\" }",
            )
            .replace(
                "kind = \"planner\"",
                "kind = \"planner\"\ninputs = { fluents = \"true-fluents\" }",
            );
        assert!(parse(&both).is_ok());
    }

    #[test]
    fn mistakes_are_named() {
        let two = format!("{BASE}[nodes.env2]\nkind = \"environment\"\n");
        assert!(parse(&two)
            .unwrap_err()
            .contains("topic `state` has two publishers"));
        let crossed = BASE.replace(
            "kind = \"tracker\"",
            "kind = \"tracker\"\ninputs = { fluents = \"state\" }",
        );
        assert!(parse(&crossed)
            .unwrap_err()
            .contains("reads fluents from `state`"));
        let no_port = BASE.replace(
            "kind = \"tracker\"",
            "kind = \"tracker\"\ninputs = { plan = \"x\" }",
        );
        assert!(parse(&no_port).unwrap_err().contains("has no port `plan`"));
        let missing = BASE.replace("[nodes.pl]\nkind = \"planner\"\n", "");
        assert!(parse(&missing).unwrap_err().contains("no node publishes"));
        let bad_name = format!("{BASE}[nodes.\"a b\"]\nkind = \"teacher\"\n");
        assert!(parse(&bad_name).unwrap_err().contains("node name `a b`"));
        let sink = BASE.replace("kind = \"planner\"", "kind = \"planner\"\nsink = \"spawn\"");
        assert!(parse(&sink)
            .unwrap_err()
            .contains("only a viewer has a `sink`"));
        let zero = BASE.replace(
            "scenario = \"s.toml\"",
            "scenario = \"s.toml\"\nstep_timeout_s = 0",
        );
        assert!(parse(&zero)
            .unwrap_err()
            .contains("`run.step_timeout_s` = 0: give a number of seconds above 0"));
        // Timeouts that cannot be waited for are refused, not panicked on later.
        for (field, value) in [
            ("step_timeout_s", "inf"),
            ("step_timeout_s", "1e308"),
            ("startup_timeout_s", "1e300"),
            ("step_timeout_s", "nan"),
        ] {
            let text = BASE.replace(
                "scenario = \"s.toml\"",
                &format!("scenario = \"s.toml\"\n{field} = {value}"),
            );
            let err = parse(&text).unwrap_err();
            assert!(
                err.contains(&format!("`run.{field}`")) && err.contains("at most 86400"),
                "{err}"
            );
        }
        let deadline = BASE.replace("kind = \"planner\"", "kind = \"planner\"\ndeadline_s = inf");
        assert!(parse(&deadline)
            .unwrap_err()
            .contains("node `pl`: `deadline_s` = inf"));
        // A horizon that would run for hours is refused with the limit.
        for horizon in ["0", "4294967295"] {
            let text = BASE.replace(
                "scenario = \"s.toml\"",
                &format!("scenario = \"s.toml\"\nhorizon = {horizon}"),
            );
            let err = parse(&text).unwrap_err();
            assert!(err.contains("from 1 to 10000"), "{err}");
        }
    }

    const TEACHING: &str = r#"
[run]
seed = 4
[teach]
verb = "go"
world = "2d"
episodes = 3
learner = "signature:0.5"
demonstrate = "always"
[nodes.env]
kind = "environment"
[nodes.ex]
kind = "extractor"
[nodes.tr]
kind = "tracker"
[nodes.pl]
kind = "planner"
[nodes.te]
kind = "teacher"
[nodes.le]
kind = "learner"
"#;

    #[test]
    fn a_teaching_graph_names_its_verb_and_has_a_teacher_and_a_learner() {
        let g = parse(TEACHING).unwrap();
        let t = g.teach.as_ref().unwrap();
        assert_eq!((t.verb.as_str(), t.episodes), ("go", Some(3)));
        assert_eq!(t.demonstrations, enact_teach::Demonstrations::Always);
        assert_eq!(g.published_topic(Port::Lesson).as_deref(), Some("lesson"));
        assert_eq!(g.input_topic("le", Port::Lesson), "lesson");
        let no_learner = TEACHING.replace("[nodes.le]\nkind = \"learner\"\n", "");
        assert!(parse(&no_learner)
            .unwrap_err()
            .contains("needs a teacher node and a learner node"));
        let learner_alone =
            format!("{BASE}[nodes.te]\nkind = \"teacher\"\n[nodes.le]\nkind = \"learner\"\n");
        assert!(parse(&learner_alone)
            .unwrap_err()
            .contains("a learner node is for a teaching graph"));
        let scenario = TEACHING.replace("seed = 4", "seed = 4\nscenario = \"s.toml\"");
        assert!(parse(&scenario)
            .unwrap_err()
            .contains("a teaching graph takes its scenarios"));
        for (from, to, needle) in [
            ("verb = \"go\"", "verb = \"fly\"", "`teach.verb` = \"fly\""),
            ("episodes = 3", "episodes = 0", "`teach.episodes` = 0"),
            (
                "learner = \"signature:0.5\"",
                "learner = \"magic\"",
                "`teach.learner`",
            ),
            (
                "demonstrate = \"always\"",
                "demonstrate = \"never\"",
                "after-failure",
            ),
            ("world = \"2d\"", "world = \"4d\"", "`teach.world`"),
        ] {
            let err = parse(&TEACHING.replace(from, to)).unwrap_err();
            assert!(err.contains(needle) && err.contains("dir/g.toml"), "{err}");
        }
        let no_scenario = BASE.replace("scenario = \"s.toml\"", "");
        assert!(parse(&no_scenario)
            .unwrap_err()
            .contains("`run.scenario` is missing"));
    }
}
