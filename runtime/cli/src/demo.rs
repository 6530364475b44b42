//! `enact demo`: teach `go` from recorded traces, show the machine, define `go-via` from it and
//! recognise recorded journeys. Everything it reads is built into the binary, so it runs from any
//! folder.

use crate::files;
use crate::verb;
use anyhow::Result;
use enact_vfsm::{dot, recognize, Outcome, Signature, VerbModel};
use std::collections::HashMap;
use std::path::Path;

const GO_TRACES: &str = include_str!("../../../worlds/traces/go.jsonl");
const JOURNEYS: [(&str, &str); 2] = [
    (
        "visit-place1-then-place2.json",
        include_str!("../../../worlds/traces/visit-place1-then-place2.json"),
    ),
    (
        "straight-to-place2.json",
        include_str!("../../../worlds/traces/straight-to-place2.json"),
    ),
];
const GO_VIA: &str = "go-via(R,W,T) = go(R,W) then go(R,T)";

/// Runs the demo; with `out`, also saves the models and their DOT drawings there.
pub fn run(out: Option<&Path>) -> Result<()> {
    println!("== Teaching go(Robot,Target) from recorded traces (worlds/traces/go.jsonl)\n");
    let mut go = VerbModel::new(Signature::parse("go(Robot,Target)")?);
    let records = files::parse_traces_jsonl(GO_TRACES, "worlds/traces/go.jsonl")?;
    for step in verb::learn_records(&mut go, &records)? {
        let line = step.place.rsplit(':').next().unwrap_or("?");
        println!(
            "  trace {line:>2}  {:<10}  {:<40} machine: {} states",
            step.label.to_string(),
            verb::describe(step.effect),
            step.states_after
        );
    }
    println!("\n== What the agent learned\n");
    print!("{}", verb::show_text(&go));

    println!("\n== Defining a verb from it: {GO_VIA}\n");
    let models = HashMap::from([("go".to_string(), go.clone())]);
    let go_via = verb::compose_models(GO_VIA, &models)?;
    println!(
        "  go-via has {} states and {} edges; it improves whenever go is taught more.",
        go_via.machine().state_count(),
        go_via.machine().edge_count()
    );

    println!("\n== Recognising recorded journeys (every binding of objects to roles is tried)\n");
    for (name, text) in JOURNEYS {
        let record: files::TraceRecord = serde_json::from_str(text)?;
        let located = files::Located {
            place: name.to_string(),
            value: record,
        };
        let steps = files::ground_steps(&located)?;
        println!("  {name}:");
        for model in [&go, &go_via] {
            let results = recognize(model, &steps, None, 1000)?;
            let decided: Vec<_> = results
                .iter()
                .filter(|r| r.outcome != Outcome::Incomplete)
                .collect();
            if decided.is_empty() {
                println!(
                    "    {:<12} incomplete under every binding",
                    model.signature().name
                );
            }
            for r in decided {
                println!("    {}", verb::recognition_line(model, r));
            }
        }
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)?;
        files::write_model(&dir.join("go.json"), &go)?;
        files::write_model(&dir.join("go-via.json"), &go_via)?;
        files::write_atomic(&dir.join("go.dot"), &dot::to_dot(&go))?;
        files::write_atomic(&dir.join("go-via.dot"), &dot::to_dot(&go_via))?;
        println!(
            "\nsaved go.json, go-via.json and their .dot drawings in {}",
            dir.display()
        );
    }
    println!("\nNext: `enact verb show go.json --dot | dot -Tpng > go.png` draws a machine.");
    Ok(())
}
