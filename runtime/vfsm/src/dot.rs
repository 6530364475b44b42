//! Graphviz rendering of a verb machine.

use crate::machine::StateKind;
use crate::model::VerbModel;
use std::fmt::Write;

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// Renders a verb's machine as DOT: starts as diamonds, stages as circles (entries doubled),
/// accepting states green, violation states red; edge labels are role-level propositions (`∅`
/// for an empty label, which matches every observation).
pub fn to_dot(model: &VerbModel) -> String {
    let m = model.machine();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "digraph \"{}\" {{",
        escape(&model.signature().to_string())
    );
    let _ = writeln!(out, "  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n  edge [fontname=\"Helvetica\", fontsize=10];");
    for (id, s) in m.states().iter().enumerate() {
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
            "  s{id} [label=\"{id}\\n{kind}{track}\", shape={shape}, color={color}, fontcolor={color}];"
        );
    }
    for from in 0..m.state_count() as u32 {
        for (label, to) in m.edges_from(from) {
            let props = model.table().render_set(label, model.signature());
            let text = if props.is_empty() {
                "∅".to_string()
            } else {
                props.join("\\n")
            };
            let _ = writeln!(
                out,
                "  s{from} -> s{to} [label=\"{}\"];",
                escape(&text).replace("\\\\n", "\\n")
            );
        }
    }
    out.push_str("}\n");
    out
}
