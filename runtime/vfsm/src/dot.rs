//! Drawable descriptions of a verb machine: [`describe`] for any renderer (the Rerun viewer
//! draws it as a graph) and [`to_dot`] for Graphviz.

use crate::machine::StateKind;
use crate::model::VerbModel;
use serde::Serialize;
use std::fmt::Write;

/// One state of a [`MachineDescription`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct StateDescription {
    /// The state's id in the machine (what trackers report as active).
    pub id: u32,
    /// Its role.
    pub kind: StateKind,
    /// Whether it stays active once reached (starts and concatenation junctions).
    pub entry: bool,
    /// 0 for the verb, higher for constraint tracks.
    pub track: u16,
    /// Edges to the verb's acceptance avoiding violation; `None` if unreachable.
    pub distance: Option<u32>,
}

/// One edge of a [`MachineDescription`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct EdgeDescription {
    /// Source state id.
    pub from: u32,
    /// Target state id.
    pub to: u32,
    /// The label as role-level propositions (empty: matches every observation).
    pub label: Vec<String>,
}

/// A verb machine as states and labelled edges, ready to draw.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct MachineDescription {
    /// The verb's signature.
    pub signature: String,
    /// Every state, by id.
    pub states: Vec<StateDescription>,
    /// Every edge, grouped by source state.
    pub edges: Vec<EdgeDescription>,
}

/// Describes a verb's machine for drawing.
pub fn describe(model: &VerbModel) -> MachineDescription {
    let m = model.machine();
    let states = m
        .states()
        .iter()
        .enumerate()
        .map(|(id, s)| StateDescription {
            id: id as u32,
            kind: s.kind,
            entry: s.entry,
            track: s.track,
            distance: m.distance(id as u32),
        })
        .collect();
    let edges = (0..m.state_count() as u32)
        .flat_map(|from| {
            m.edges_from(from)
                .iter()
                .map(move |(label, to)| EdgeDescription {
                    from,
                    to: *to,
                    label: model.table().render_set(label, model.signature()),
                })
        })
        .collect();
    MachineDescription {
        signature: model.signature().to_string(),
        states,
        edges,
    }
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// Renders a verb's machine as DOT: starts as diamonds, stages as circles (entries doubled),
/// accepting states green, violation states red; edge labels are role-level propositions (`∅`
/// for an empty label, which matches every observation).
pub fn to_dot(model: &VerbModel) -> String {
    let d = describe(model);
    let mut out = String::new();
    let _ = writeln!(out, "digraph \"{}\" {{", escape(&d.signature));
    let _ = writeln!(out, "  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n  edge [fontname=\"Helvetica\", fontsize=10];");
    for s in &d.states {
        let (shape, color, kind) = match s.kind {
            StateKind::Start => ("diamond", "black", "start"),
            StateKind::Stage if s.entry => ("doublecircle", "black", "stage"),
            StateKind::Stage => ("circle", "black", "stage"),
            StateKind::Accepting => ("doublecircle", "darkgreen", "accepting"),
            StateKind::Violation => ("doubleoctagon", "red", "violation"),
        };
        let track = if s.track > 0 {
            format!(" t{}", s.track)
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "  s{} [label=\"{}\\n{kind}{track}\", shape={shape}, color={color}, fontcolor={color}];",
            s.id, s.id
        );
    }
    for e in &d.edges {
        let text = if e.label.is_empty() {
            "∅".to_string()
        } else {
            e.label.join("\\n")
        };
        let _ = writeln!(
            out,
            "  s{} -> s{} [label=\"{}\"];",
            e.from,
            e.to,
            escape(&text).replace("\\\\n", "\\n")
        );
    }
    out.push_str("}\n");
    out
}
