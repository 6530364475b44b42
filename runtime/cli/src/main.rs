//! `enact`: teach a robot verbs, compose them, check and recognise traces.

mod args;
mod backend;
mod cosim;
mod demo;
mod execute;
mod experiment;
mod files;
mod plugins;
mod progress;
mod scenario;
mod teach;
mod verb;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// mimalloc, not glibc's allocator: in a long experiment (the native 3D world's memo and the
/// planners' caches make a large, fragmented heap) glibc's `malloc` came to a sixth of the
/// time; Figure 2's curves, two trajectories each, took 287 s with it and 229 s with mimalloc,
/// every record the same (README, "Figure 2").
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Teach a robot what verbs mean, and have it carry them out.
#[derive(Parser)]
#[command(name = "enact", version, about, propagate_version = true)]
struct Cli {
    /// More log output (repeat for more); `RUST_LOG` overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Learn a verb from recorded traces, show it, define a verb from it, recognise journeys
    /// and carry the learned verb out.
    Demo(demo::DemoArgs),
    /// Learn, show, check and compose verb models.
    Verb(verb::VerbArgs),
    /// Carry a verb out in a scenario (plan, act, observe, track; Algorithm 2). The last line
    /// is the outcome.
    Execute(execute::ExecuteArgs),
    /// Open a Rerun recording (`--rerun save FILE.rrd`) in the Rerun viewer.
    View {
        /// The recording.
        file: PathBuf,
    },
    /// Show a scenario: its start state, and for each action the next state and the true
    /// relations.
    #[command(subcommand)]
    Scenario(scenario::ScenarioCommand),
    /// List the built-in plugins, or check a plugin component.
    #[command(subcommand)]
    Plugins(plugins::PluginsCommand),
    /// Teach a verb: the robot executes it scenario by scenario, the teacher labels each
    /// execution and demonstrates where it failed, and everything goes into the lexicon.
    Teach(teach::TeachArgs),
    /// Define a verb from others in the lexicon: 'go-via(R,W,T) = go(R,W) then go(R,T)'. It
    /// improves whenever the verbs it uses are taught.
    Define(teach::DefineArgs),
    /// Show the verbs in a lexicon.
    #[command(subcommand)]
    Lexicon(teach::LexiconCommand),
    /// Run an experiment file (learning curves over any scenario sets), or the paper's
    /// experiments (`figure2`, `demonstrations`).
    Experiment(Box<experiment::ExperimentArgs>),
    /// Run a graph of nodes (environment, extractor, tracker, planner, teacher, viewer) in
    /// lockstep over a transport, and print the execution; a teaching graph (`[teach]`, with a
    /// learner node) teaches a verb episode after episode into the lexicon.
    Run(cosim::RunArgs),
    /// Join a distributed experiment (`enact experiment ... --workers N`) and run its learning
    /// trajectories until it is done.
    Worker(cosim::WorkerArgs),
    /// Run one node of a graph in this process, joining a run started by `enact run`.
    Node(cosim::NodeArgs),
    /// Say which verbs a trace of ground fluents completes, violates or leaves incomplete.
    Recognize(verb::RecognizeArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo(args) => demo::run(&args),
        Command::Verb(args) => verb::run(&args),
        Command::Execute(args) => execute::run(&args),
        Command::View { file } => Ok(enact_viewer::view(&file)?),
        Command::Scenario(command) => scenario::run(&command),
        Command::Plugins(command) => plugins::run(&command),
        Command::Teach(args) => teach::teach(&args),
        Command::Define(args) => teach::define(&args),
        Command::Lexicon(command) => teach::lexicon(&command),
        Command::Experiment(command) => experiment::run(&command),
        Command::Run(args) => cosim::run(&args),
        Command::Worker(args) => cosim::worker(&args),
        Command::Node(args) => cosim::node(&args),
        Command::Recognize(args) => verb::recognize(&args),
    }
}

/// Ends the process quietly, with the status a shell gives a process killed by SIGPIPE (141),
/// when the reader of our output goes away (`enact demo | head`), as Unix tools do, instead of
/// panicking on the failed write. SIGPIPE itself stays ignored (Rust's default): restored to
/// its default action, it killed a co-simulation's coordinator when rustls wrote a TLS alert
/// (with `writev`, which does not take `MSG_NOSIGNAL`) to a node's socket already closed.
fn end_quietly_when_output_is_closed() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to std") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        report(info);
    }));
}

fn main() -> ExitCode {
    // Before any thread starts (see the function).
    enact_cosim::transport::prefer_two_zenoh_threads();
    end_quietly_when_output_is_closed();
    // The components inside this binary, where every library that loads one by name finds it.
    enact_builtin_plugins::register();
    let cli = Cli::parse();
    let default = match cli.verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A plugin's or a peer's words may be in the message: shown, never obeyed.
            eprintln!("error: {}", enact_host::text::printable(&format!("{e:#}")));
            // Bad input of any kind exits 2, as clap does for bad arguments.
            ExitCode::from(2)
        }
    }
}
