//! `enact demo`: learn a verb from recorded traces, show the machine, define a verb from it,
//! recognise recorded journeys and carry the learned verb out. What it teaches is data
//! (`worlds/traces/demo.toml`); everything it reads is built into the binary, so it runs from
//! any folder.

use crate::args::EngineArgs;
use crate::backend::{EngineChoice, Verbs};
use crate::files;
use crate::verb;
use anyhow::{anyhow, Context, Result};
use clap::Args;
use enact_exec::{ExecConfig, PlannerChoice};
use enact_vfsm::Binding;
use enact_vfsm::{Outcome, Signature, VerbModel};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The demo's description.
const DEMO: (&str, &str) = (
    "worlds/traces/demo.toml",
    include_str!("../../../worlds/traces/demo.toml"),
);

/// The files the description may name (relative to its folder), built in.
const FILES: [(&str, &str); 4] = [
    ("go.jsonl", include_str!("../../../worlds/traces/go.jsonl")),
    (
        "visit-place1-then-place2.json",
        include_str!("../../../worlds/traces/visit-place1-then-place2.json"),
    ),
    (
        "straight-to-place2.json",
        include_str!("../../../worlds/traces/straight-to-place2.json"),
    ),
    (
        "../scenarios/2d/go/06.toml",
        include_str!("../../../worlds/scenarios/2d/go/06.toml"),
    ),
];

/// `worlds/traces/demo.toml`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Demo {
    signature: String,
    traces: String,
    definition: String,
    journeys: Vec<String>,
    carry_out: CarryOut,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CarryOut {
    scenario: String,
    binding: String,
    seed: u64,
}

/// A file the description names: its path from the repository's root, and its text.
fn file(name: &str) -> Result<(String, &'static str)> {
    let text = FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| anyhow!("{}: `{name}` is not built into the binary", DEMO.0))?;
    let mut path = Path::new(DEMO.0)
        .parent()
        .unwrap_or(Path::new(""))
        .to_path_buf();
    for part in name.split('/') {
        if part == ".." {
            path.pop();
        } else {
            path.push(part);
        }
    }
    Ok((path.display().to_string(), text))
}

/// `enact demo`.
#[derive(Args)]
pub struct DemoArgs {
    /// Also save the learned models and their DOT drawings in this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// Runs the demo; with `--out`, also saves the models and their DOT drawings there.
pub fn run(args: &DemoArgs) -> Result<()> {
    let engine = &args.engine.choice();
    let out = args.out.as_deref();
    let demo: Demo = toml::from_str(DEMO.1).with_context(|| format!("{} is invalid", DEMO.0))?;
    let mut verbs = Verbs::open(engine)?;
    let where_ = match engine {
        EngineChoice::Builtin => {
            "the built-in verb-learner component, sandboxed in wasmtime".to_string()
        }
        EngineChoice::File(p) => format!("the verb-learner component {}", p.display()),
        EngineChoice::Native => "the verb model linked natively".to_string(),
    };
    let (traces_path, traces) = file(&demo.traces)?;
    println!(
        "== Teaching {} from recorded traces ({traces_path})",
        demo.signature
    );
    println!("   (learning runs in {where_})\n");
    let go = verbs.create(&Signature::parse(&demo.signature)?)?;
    let go_name = verbs.signature(go).name.clone();
    let records = files::parse_traces_jsonl(traces, &traces_path)?;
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
    println!(
        "  (A state's distance to acceptance is the fewest edges from it to success: the planner \
         steers by it, and `-` means success cannot be reached from there. A track is one machine \
         followed on its own; a verb defined with `while` or `avoid` has several.)"
    );

    println!("\n== Defining a verb from it: {}\n", demo.definition);
    let via = verbs.compose(&demo.definition, &[go])?;
    let via_name = verbs.signature(via).name.clone();
    let via_model = VerbModel::from_json(&verbs.save(via)?)?;
    println!(
        "  {via_name} has {} states and {} edges; it improves whenever {go_name} is taught more.",
        via_model.machine().state_count(),
        via_model.machine().edge_count()
    );

    println!("\n== Recognising recorded journeys (every binding of objects to roles is tried)\n");
    for name in &demo.journeys {
        let (path, text) = file(name)?;
        let record: files::TraceRecord =
            serde_json::from_str(text).with_context(|| format!("{path} is invalid"))?;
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
    carry_out(engine, &demo.carry_out, &verbs.save(go)?, records.len())?;

    if let Some(dir) = out {
        std::fs::create_dir_all(dir)?;
        for (v, name) in [(go, &go_name), (via, &via_name)] {
            files::write_atomic(&dir.join(format!("{name}.json")), &(verbs.save(v)? + "\n"))?;
            files::write_atomic(&dir.join(format!("{name}.dot")), &verbs.dot(v)?)?;
        }
        println!(
            "\nsaved {go_name}.json, {via_name}.json and their .dot drawings in {}",
            dir.display()
        );
    }
    match out {
        Some(dir) => println!(
            "\nNext: `enact verb show {} --svg {go_name}.svg` draws the machine (no Graphviz needed).",
            dir.join(format!("{go_name}.json")).display()
        ),
        None => println!(
            "\nNext: `enact demo --out DIR` saves the models; `enact verb show DIR/{go_name}.json \
             --svg {go_name}.svg` then draws one (no Graphviz needed)."
        ),
    }
    Ok(())
}

/// Carries the learned verb out in a scenario (Algorithm 2), step by step, with the planner its
/// world gives the verb.
fn carry_out(engine: &EngineChoice, plan: &CarryOut, saved: &str, traces: usize) -> Result<()> {
    let (name, text) = file(&plan.scenario)?;
    let scenario =
        enact_worlds::Scenario::parse(text).with_context(|| format!("{name} is invalid"))?;
    let go = VerbModel::from_json(saved)?;
    let go_name = go.signature().name.clone();
    let binding = Binding::parse(&plan.binding, go.signature())?;
    let config = ExecConfig {
        horizon: enact_exec::HORIZON,
        seed: plan.seed,
    };
    let planner = PlannerChoice::for_verb(scenario.world, &go_name);
    println!(
        "\n== Carrying out the learned {go_name} in {name}: {} ({planner})\n",
        scenario.description
    );
    let where_world_runs = match engine {
        EngineChoice::Native => enact_exec::Engine::Native,
        EngineChoice::Builtin | EngineChoice::File(_) => enact_exec::Engine::Wasm,
    };
    // The demo's own verb-learner component tracks the verb it learned.
    let plugins = crate::execute::UserPlugins {
        learner_plugin: match engine {
            EngineChoice::File(path) => Some(path.clone()),
            _ => None,
        },
        ..Default::default()
    };
    let execution = crate::execute::run_execution(
        where_world_runs,
        &plugins,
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
        "\n  {} in {} steps ({:.0} ms of planning). The agent learned {go_name} from {} labelled traces and",
        execution.outcome,
        execution.steps.len(),
        execution.planning_ms(),
        in_words(traces)
    );
    println!("  no demonstration in this world; the machine's stages guide the search.");
    Ok(())
}

/// A small count as a word, as the sentence reads ("nine labelled traces"); digits beyond.
fn in_words(n: usize) -> String {
    const WORDS: [&str; 13] = [
        "no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ];
    WORDS
        .get(n)
        .map_or_else(|| n.to_string(), |w| (*w).to_string())
}
