//! `enact demo`: teach `go` from recorded traces, show the machine, define `go-via` from it and
//! recognise recorded journeys. Everything it reads is built into the binary, so it runs from any
//! folder.

use crate::backend::{EngineChoice, Verbs};
use crate::files;
use crate::verb;
use anyhow::Result;
use enact_exec::{ExecConfig, PlannerChoice};
use enact_planning::UctConfig;
use enact_vfsm::Binding;
use enact_vfsm::{Outcome, Signature, VerbModel};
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
const SCENARIO: (&str, &str) = (
    "worlds/scenarios/2d/go/06.toml",
    include_str!("../../../worlds/scenarios/2d/go/06.toml"),
);

/// Runs the demo; with `out`, also saves the models and their DOT drawings there.
pub fn run(engine: &EngineChoice, out: Option<&Path>) -> Result<()> {
    let mut verbs = Verbs::open(engine)?;
    let where_ = match engine {
        EngineChoice::Builtin => {
            "the built-in verb-learner component, sandboxed in wasmtime".to_string()
        }
        EngineChoice::File(p) => format!("the verb-learner component {}", p.display()),
        EngineChoice::Native => "the verb model linked natively".to_string(),
    };
    println!("== Teaching go(Robot,Target) from recorded traces (worlds/traces/go.jsonl)");
    println!("   (learning runs in {where_})\n");
    let go = verbs.create(&Signature::parse("go(Robot,Target)")?)?;
    let records = files::parse_traces_jsonl(GO_TRACES, "worlds/traces/go.jsonl")?;
    for step in verb::learn_records(&mut verbs, go, &records)? {
        let line = step.place.rsplit(':').next().unwrap_or("?");
        println!(
            "  trace {line:>2}  {:<10}  {:<40} machine: {} states",
            step.label.to_string(),
            verb::describe(step.effect),
            step.states_after
        );
    }
    println!("\n== What the agent learned\n");
    let go_model = VerbModel::from_json(&verbs.save(go)?)?;
    print!("{}", verb::show_text(&go_model));

    println!("\n== Defining a verb from it: {GO_VIA}\n");
    let via = verbs.compose(GO_VIA, &[go])?;
    let via_model = VerbModel::from_json(&verbs.save(via)?)?;
    println!(
        "  go-via has {} states and {} edges; it improves whenever go is taught more.",
        via_model.machine().state_count(),
        via_model.machine().edge_count()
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
        for v in [go, via] {
            let signature = verbs.signature(v).clone();
            let results = verb::recognize_verb(&mut verbs, v, &steps, None)?;
            let decided: Vec<_> = results
                .iter()
                .filter(|r| r.outcome != Outcome::Incomplete)
                .collect();
            if decided.is_empty() {
                println!("    {:<12} incomplete under every binding", signature.name);
            }
            for r in decided {
                println!("    {}", verb::recognition_line(&signature, r));
            }
        }
    }
    carry_out(engine, &verbs.save(go)?)?;

    if let Some(dir) = out {
        std::fs::create_dir_all(dir)?;
        for (v, name) in [(go, "go"), (via, "go-via")] {
            files::write_atomic(&dir.join(format!("{name}.json")), &(verbs.save(v)? + "\n"))?;
            files::write_atomic(&dir.join(format!("{name}.dot")), &verbs.dot(v)?)?;
        }
        println!(
            "\nsaved go.json, go-via.json and their .dot drawings in {}",
            dir.display()
        );
    }
    println!("\nNext: `enact verb show go.json --dot | dot -Tpng > go.png` draws a machine.");
    Ok(())
}

/// Carries the learned `go` out in a 2D scenario with UCT (Algorithm 2), step by step.
fn carry_out(engine: &EngineChoice, saved_go: &str) -> Result<()> {
    let (name, text) = SCENARIO;
    let scenario = enact_worlds::Scenario::parse(text)?;
    let go = VerbModel::from_json(saved_go)?;
    let binding = Binding::parse("Robot=agent,Target=place1", go.signature())?;
    let config = ExecConfig {
        horizon: enact_exec::HORIZON,
        seed: 1,
    };
    println!(
        "\n== Carrying out the learned go in {name}: {} (UCT, 500 simulations a step)\n",
        scenario.description
    );
    let planner = PlannerChoice::Uct(UctConfig::default());
    let native = matches!(engine, EngineChoice::Native);
    let execution = crate::execute::run_execution(
        native,
        text,
        &scenario,
        go,
        &binding,
        planner,
        &config,
        &mut |_| {},
    )?;
    for s in &execution.steps {
        println!(
            "  {} {}",
            crate::execute::step_summary(s),
            s.relational.join(", ")
        );
    }
    println!(
        "\n  {} in {} steps ({:.0} ms of planning). The agent learned go from nine labelled traces and",
        execution.outcome,
        execution.steps.len(),
        execution.planning_ms()
    );
    println!("  no demonstration in this world; the machine's stages guide the search.");
    Ok(())
}
