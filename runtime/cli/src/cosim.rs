//! `enact run` (a graph on a transport) and `enact node` (one node of a graph in this process).

use crate::files;
use anyhow::{anyhow, Context, Result};
use enact_cosim::transport::{Iceoryx2Bus, ZenohBus};
use enact_cosim::{Graph, RunOptions, TransportKind, ZenohSettings};
use std::path::Path;

/// The options of `enact run`.
pub struct RunArgs<'a> {
    /// The graph file.
    pub graph: &'a Path,
    /// The transport.
    pub transport: TransportKind,
    /// Replaces the graph's seed.
    pub seed: Option<u64>,
    /// zenoh: the coordinator's endpoint.
    pub listen: Option<String>,
    /// Nodes started by hand.
    pub external: Vec<String>,
    /// The run's id.
    pub run_id: Option<String>,
    /// Print the execution as JSON.
    pub json: bool,
    /// Save the execution (JSON) here.
    pub save: Option<&'a Path>,
    /// Stream to Rerun.
    pub rerun: Option<enact_viewer::Sink>,
}

/// `enact run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let mut graph = Graph::load(args.graph)?;
    if let Some(seed) = args.seed {
        graph.run.seed = seed;
    }
    for name in &args.external {
        if !graph.nodes.contains_key(name) {
            return Err(anyhow!(
                "{}: `--external {name}`: the graph has no such node",
                args.graph.display()
            ));
        }
    }
    if args.transport == TransportKind::Inproc && !args.external.is_empty() {
        return Err(anyhow!(
            "`--external` needs a transport between processes (iceoryx2 or zenoh)"
        ));
    }
    let program = std::env::current_exe().context("cannot find the enact binary")?;
    let result = enact_cosim::run(
        &graph,
        &RunOptions {
            transport: args.transport,
            program,
            run_id: args.run_id.clone(),
            zenoh_listen: args.listen.clone(),
            external: args.external.clone(),
            rerun: args.rerun.clone(),
        },
    )
    .with_context(|| format!("running {} over {}", args.graph.display(), args.transport))?;
    let execution = &result.execution;
    if let Some(path) = args.save {
        files::write_atomic(path, &(serde_json::to_string_pretty(execution)? + "\n"))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(execution)?);
        return Ok(());
    }
    println!(
        "run {} over {}: {} with {} (seed {}), {} nodes",
        result.run_id,
        args.transport,
        execution.verb,
        execution.binding,
        execution.seed,
        graph.nodes.len()
    );
    for s in &execution.steps {
        println!(
            "{} planning {:>8.1} ms",
            crate::execute::step_summary(s),
            s.planning_ms
        );
    }
    match result.label {
        Some(label) => println!("{} (teacher: {label})", execution.outcome),
        None => println!("{}", execution.outcome),
    }
    Ok(())
}

/// The options of `enact node`.
pub struct NodeArgs<'a> {
    /// The graph file.
    pub graph: &'a Path,
    /// The node to run.
    pub name: &'a str,
    /// The run to join.
    pub run: &'a str,
    /// The transport.
    pub transport: TransportKind,
    /// zenoh: the coordinator's endpoint.
    pub connect: Option<String>,
    /// zenoh: credentials.
    pub credentials: Option<(String, String)>,
    /// Exit when stdin closes (the coordinator went away).
    pub watch_stdin: bool,
    /// Replaces the graph's seed.
    pub seed: Option<u64>,
}

/// `enact node`.
pub fn node(args: &NodeArgs) -> Result<()> {
    let mut graph = Graph::load(args.graph)?;
    if let Some(seed) = args.seed {
        graph.run.seed = seed;
    }
    if args.watch_stdin {
        watch_stdin();
    }
    let context = || format!("node `{}` of {}", args.name, args.graph.display());
    match args.transport {
        TransportKind::Inproc => Err(anyhow!(
            "`enact node` runs a node in its own process: use --transport iceoryx2 or zenoh"
        )),
        TransportKind::Iceoryx2 => {
            // A node started by hand cleans up after crashed processes; the nodes `enact run`
            // starts leave that to it (it cleaned up before creating the run's services).
            let mut bus = Iceoryx2Bus::open(
                args.run,
                &format!("{}-{}", args.run, args.name),
                !args.watch_stdin,
            )?;
            enact_cosim::nodes::run_node(&graph, args.name, &mut bus).with_context(context)
        }
        TransportKind::Zenoh => {
            let connect = args.connect.clone().ok_or_else(|| {
                anyhow!("zenoh needs `--connect tcp/HOST:PORT` (the coordinator)")
            })?;
            let session = ZenohSettings {
                connect: vec![connect],
                credentials: args.credentials.clone(),
                ..ZenohSettings::default()
            }
            .open()?;
            let mut bus = ZenohBus::new(args.run, session);
            enact_cosim::nodes::run_node(&graph, args.name, &mut bus).with_context(context)
        }
    }
}

/// Exits the process when stdin reaches its end: the parent that holds the pipe has gone.
pub fn watch_stdin() {
    std::thread::spawn(|| {
        use std::io::Read;
        let mut sink = [0u8; 64];
        let mut stdin = std::io::stdin();
        while let Ok(n) = stdin.read(&mut sink) {
            if n == 0 {
                break;
            }
        }
        tracing::warn!("the coordinator has gone; exiting");
        std::process::exit(3);
    });
}
