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
        }
    }

    /// Every port, in the order of a step.
    pub const ALL: [Port; 6] = [
        Port::State,
        Port::Fluents,
        Port::Stage,
        Port::Action,
        Port::Plan,
        Port::Label,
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
        }
    }

    /// What the node writes.
    pub fn outputs(self) -> &'static [Port] {
        match self {
            NodeKind::Environment => &[Port::State],
            NodeKind::Extractor => &[Port::Fluents],
            NodeKind::Tracker => &[Port::Stage],
            NodeKind::Planner => &[Port::Action, Port::Plan],
            NodeKind::Teacher => &[Port::Label],
            NodeKind::Viewer => &[],
        }
    }
}

/// The run-wide settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// The scenario file (relative to the graph file).
    pub scenario: PathBuf,
    /// A verb model file (relative to the graph file); the verb's ground truth when absent.
    #[serde(default)]
    pub verb: Option<PathBuf>,
    /// The run's seed.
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraphFile {
    run: RunSettings,
    nodes: BTreeMap<String, NodeSpec>,
}

/// A checked graph.
#[derive(Clone, Debug)]
pub struct Graph {
    /// Where it was read from (for messages and relative paths).
    pub path: PathBuf,
    /// The run settings, paths resolved.
    pub run: RunSettings,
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
        run.scenario = base.join(&run.scenario);
        run.verb = run.verb.map(|v| base.join(v));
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
            nodes,
        };
        graph.check_topics().map_err(bad)?;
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
        assert_eq!(g.run.scenario, Path::new("dir/s.toml"));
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
}
