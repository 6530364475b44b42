//! `enact`: teach a robot verbs, compose them, check and recognise traces.

mod args;
mod backend;
mod cosim;
mod demo;
mod execute;
mod files;
mod plugins;
mod scenario;
mod teach;
mod verb;

use args::{EngineArgs, RerunArgs};
use clap::{Parser, Subcommand, ValueEnum};
use enact_cosim::TransportKind;
use enact_vfsm::MatchMode;
use std::path::PathBuf;
use std::process::ExitCode;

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
enum LexiconCommand {
    /// Every verb: signature, world, machine size, episodes, traces, definition.
    List {
        /// The lexicon folder.
        #[arg(long, default_value = "lexicon")]
        lexicon: PathBuf,
    },
}

#[derive(Subcommand)]
enum ExperimentCommand {
    /// Figure 2: learning curves of VFSM, ML and IRL (CSV, JSON, PNG, SVG, a planning-time table).
    Figure2 {
        /// Learning trajectories per curve.
        #[arg(long, default_value_t = 15)]
        trajectories: u32,
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// The run's seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Comma-separated curve ids (e.g. `go-2d-vfsm,go-3d-ml`; also `go-2d-irl-unpadded`,
        /// `go-3d-irl-unpadded`); default: every curve of Figure 2.
        #[arg(long)]
        curves: Option<String>,
        /// Only VFSM and ML on go (a quick look).
        #[arg(long)]
        quick: bool,
        /// Episodes per trajectory (default: the size of the verb's scenario set).
        #[arg(long)]
        episodes: Option<u32>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// `native`: the ML and IRL baselines linked in (the default, for speed); `wasm`: as
        /// their policy-learner components (the same results, tested).
        #[arg(long, value_name = "native|wasm", default_value_t = enact_teach::Engine::Native)]
        engine: enact_teach::Engine,
        /// Run the trajectories on N local worker processes over zenoh (0: only workers that
        /// join with `enact worker --connect`).
        #[arg(long, value_name = "N")]
        workers: Option<usize>,
        /// Where workers connect (zenoh endpoint; loopback unless told otherwise).
        #[arg(
            long,
            value_name = "tcp/HOST:PORT",
            default_value = "tcp/127.0.0.1:7447"
        )]
        listen: String,
        /// Accept only workers with these credentials (`user:password` lines).
        #[arg(long, value_name = "FILE")]
        users: Option<PathBuf>,
        #[command(flatten)]
        rerun: RerunArgs,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Learn a verb from recorded traces, show it, compose go-via from it, recognise journeys.
    Demo {
        /// Also save the learned models and their DOT drawings in this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        engine: EngineArgs,
    },
    /// Learn, show, check and compose verb models.
    Verb {
        #[command(subcommand)]
        command: VerbCommand,
        #[command(flatten)]
        engine: EngineArgs,
    },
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
    Scenario(ScenarioCommand),
    /// List the built-in plugins, or check a plugin component.
    #[command(subcommand)]
    Plugins(PluginsCommand),
    /// Teach a verb: the robot executes it scenario by scenario, the teacher labels each
    /// execution and demonstrates where it failed, and everything goes into the lexicon.
    Teach(teach::TeachArgs),
    /// Define a verb from others in the lexicon: 'go-via(R,W,T) = go(R,W) then go(R,T)'. It
    /// improves whenever the verbs it uses are taught.
    Define {
        /// The definition.
        definition: String,
        /// The lexicon folder.
        #[arg(long, default_value = "lexicon")]
        lexicon: PathBuf,
    },
    /// Show the verbs in a lexicon.
    #[command(subcommand)]
    Lexicon(LexiconCommand),
    /// Reproduce the paper's experiments.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Run a graph of nodes (environment, extractor, tracker, planner, teacher, viewer) in
    /// lockstep over a transport, and print the execution.
    Run {
        /// The graph file (TOML).
        graph: PathBuf,
        /// `inproc` (threads of this process), `iceoryx2` (processes, shared memory) or
        /// `zenoh` (processes, TCP).
        #[arg(long, default_value = "inproc")]
        transport: TransportKind,
        /// Replace the graph's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// zenoh: the endpoint this coordinator listens on (default: a free loopback port).
        #[arg(long, value_name = "tcp/HOST:PORT")]
        listen: Option<String>,
        /// Do not start this node: it is started by hand with `enact node` (repeatable).
        #[arg(long, value_name = "NODE")]
        external: Vec<String>,
        /// The run's id, which hand-started nodes need (default: a fresh one, logged with -v).
        #[arg(long, value_name = "ID")]
        run_id: Option<String>,
        /// Print the whole execution as JSON.
        #[arg(long)]
        json: bool,
        /// Save the execution as JSON.
        #[arg(long, value_name = "FILE")]
        save: Option<PathBuf>,
        #[command(flatten)]
        rerun: RerunArgs,
    },
    /// Join a distributed experiment (`enact experiment ... --workers N`) and run its learning
    /// trajectories until it is done.
    Worker {
        /// The coordinator's endpoint.
        #[arg(long, value_name = "tcp/HOST:PORT")]
        connect: String,
        /// User name, when the coordinator asks for credentials.
        #[arg(long)]
        user: Option<String>,
        /// Password (or `ENACT_ZENOH_PASSWORD`).
        #[arg(long, env = "ENACT_ZENOH_PASSWORD", hide_env_values = true)]
        password: Option<String>,
        /// Exit when stdin closes (set by the coordinator for the workers it starts).
        #[arg(long, hide = true)]
        watch_stdin: bool,
    },
    /// Run one node of a graph in this process, joining a run started by `enact run`.
    Node {
        /// The graph file (TOML).
        graph: PathBuf,
        /// The node to run.
        #[arg(long)]
        name: String,
        /// The run's id (printed by the coordinator).
        #[arg(long)]
        run: String,
        /// `iceoryx2` or `zenoh`.
        #[arg(long)]
        transport: TransportKind,
        /// zenoh: the coordinator's endpoint.
        #[arg(long, value_name = "tcp/HOST:PORT")]
        connect: Option<String>,
        /// zenoh: user name, when the coordinator asks for credentials.
        #[arg(long)]
        user: Option<String>,
        /// zenoh: password (or `ENACT_ZENOH_PASSWORD`).
        #[arg(long, env = "ENACT_ZENOH_PASSWORD", hide_env_values = true)]
        password: Option<String>,
        /// Replace the graph's seed (must match the coordinator's).
        #[arg(long)]
        seed: Option<u64>,
        /// Exit when stdin closes (set by `enact run` for the nodes it starts).
        #[arg(long, hide = true)]
        watch_stdin: bool,
    },
    /// Say which verbs a trace of ground fluents completes, violates or leaves incomplete.
    Recognize {
        /// A folder of verb models (*.json).
        #[arg(long)]
        models: PathBuf,
        /// The trace: {"states": [["At(robot,goal)", ...], ...]}.
        trace: PathBuf,
        /// Bind roles to objects (`Robot=robot,Target=goal`) instead of trying every binding.
        #[arg(long)]
        bind: Option<String>,
        /// Print every binding that completes or violates a verb, not only the best.
        #[arg(long)]
        all: bool,
        #[command(flatten)]
        engine: EngineArgs,
    },
}

#[derive(Subcommand)]
enum ScenarioCommand {
    /// Print the start state, then each action's next state and true fluents.
    Show {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Seed for sampled attributes and the world's noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Actions to take, by name, comma-separated.
        #[arg(long, value_delimiter = ',')]
        actions: Vec<String>,
    },
}

#[derive(Subcommand)]
enum PluginsCommand {
    /// The plugins built into this binary: name, kind, WIT version.
    List,
    /// Load a component, say which plugin kind it implements (or exactly why it implements
    /// none), and exercise it once.
    Check {
        /// The component.
        file: PathBuf,
        /// A setting passed to the plugin's `init` (repeatable).
        #[arg(long = "config", value_name = "KEY=VALUE", value_parser = parse_setting)]
        config: Vec<(String, String)>,
    },
}

fn parse_setting(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))
}

#[derive(Clone, Copy, ValueEnum)]
enum Mode {
    /// Follow every matching edge (the paper's definition).
    All,
    /// Follow only the most specific matching edges (the original implementation).
    MostSpecific,
}

#[derive(Subcommand)]
enum VerbCommand {
    /// Learn a verb from labelled traces (JSON Lines: {"label": ..., "states": [[...], ...]}).
    Learn {
        /// The traces, one JSON object per line.
        traces: PathBuf,
        /// The verb's signature, e.g. 'go(Robot,Target)'.
        #[arg(long)]
        signature: Option<String>,
        /// Continue learning from an existing model instead of starting afresh.
        #[arg(long)]
        from: Option<PathBuf>,
        /// How the tracker matches edges.
        #[arg(long, value_enum)]
        match_mode: Option<Mode>,
        /// Where to save the model.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print a model's states, edges and core paths.
    Show {
        /// The model.
        model: PathBuf,
        /// Print Graphviz DOT instead.
        #[arg(long)]
        dot: bool,
    },
    /// Track one trace; the last line is its outcome.
    Check {
        /// The model.
        model: PathBuf,
        /// The trace: {"states": [[...], ...]} in the verb's role names.
        trace: PathBuf,
        /// Print active states and the heuristic per step as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Define a verb from others: 'go-via(R,W,T) = go(R,W) then go(R,T)' (also `or`, `while`,
    /// `and avoid`).
    Compose {
        /// The definition.
        definition: String,
        /// The models it uses.
        #[arg(long = "with", required = true)]
        with: Vec<PathBuf>,
        /// Where to save the composed model.
        #[arg(short, long)]
        output: PathBuf,
    },
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo { out, engine } => demo::run(&engine.choice(), out.as_deref()),
        Command::Recognize {
            models,
            trace,
            bind,
            all,
            engine,
        } => verb::recognize_cmd(&engine.choice(), &models, &trace, bind.as_deref(), all),
        Command::Execute(args) => execute::run(&args),
        Command::Run {
            graph,
            transport,
            seed,
            listen,
            external,
            run_id,
            json,
            save,
            rerun,
        } => cosim::run(&cosim::RunArgs {
            graph: &graph,
            transport,
            seed,
            listen,
            external,
            run_id,
            json,
            save: save.as_deref(),
            rerun: rerun.sink()?,
        }),
        Command::Node {
            graph,
            name,
            run,
            transport,
            connect,
            user,
            password,
            seed,
            watch_stdin,
        } => cosim::node(&cosim::NodeArgs {
            graph: &graph,
            name: &name,
            run: &run,
            transport,
            connect,
            credentials: user.map(|u| (u, password.unwrap_or_default())),
            watch_stdin,
            seed,
        }),
        Command::View { file } => Ok(enact_viewer::view(&file)?),
        Command::Scenario(ScenarioCommand::Show {
            file,
            seed,
            actions,
        }) => scenario::show(&file, seed, &actions),
        Command::Teach(args) => teach::teach(&args),
        Command::Define {
            definition,
            lexicon,
        } => teach::define(&definition, &lexicon),
        Command::Lexicon(LexiconCommand::List { lexicon }) => teach::list(&lexicon),
        Command::Experiment(ExperimentCommand::Figure2 {
            trajectories,
            out,
            seed,
            curves,
            quick,
            episodes,
            threads,
            engine,
            workers,
            listen,
            users,
            rerun,
        }) => teach::figure2(&teach::ExperimentArgs {
            trajectories,
            out: &out,
            seed,
            curves: curves.as_deref(),
            quick,
            episodes,
            threads,
            engine,
            rerun: rerun.sink()?,
            distributed: match workers {
                Some(n) => Some(enact_cosim::distributed::CoordinatorOptions {
                    listen,
                    local_workers: n,
                    program: std::env::current_exe()?,
                    users,
                    idle_limit: std::time::Duration::from_secs(120),
                }),
                None => None,
            },
        }),
        Command::Worker {
            connect,
            user,
            password,
            watch_stdin,
        } => {
            if watch_stdin {
                cosim::watch_stdin();
            }
            Ok(enact_cosim::distributed::work(
                &enact_cosim::ZenohSettings {
                    connect: vec![connect],
                    credentials: user.map(|u| (u, password.unwrap_or_default())),
                    ..enact_cosim::ZenohSettings::default()
                },
            )?)
        }
        Command::Plugins(PluginsCommand::List) => plugins::list(),
        Command::Plugins(PluginsCommand::Check { file, config }) => plugins::check(&file, &config),
        Command::Verb { command, engine } => {
            let engine = engine.choice();
            match command {
                VerbCommand::Learn {
                    traces,
                    signature,
                    from,
                    match_mode,
                    output,
                } => verb::learn(
                    &engine,
                    &traces,
                    signature.as_deref(),
                    from.as_deref(),
                    match_mode.map(|m| match m {
                        Mode::All => MatchMode::AllMatching,
                        Mode::MostSpecific => MatchMode::MostSpecific,
                    }),
                    &output,
                ),
                VerbCommand::Show { model, dot } => verb::show(&engine, &model, dot),
                VerbCommand::Check { model, trace, json } => {
                    verb::check(&engine, &model, &trace, json)
                }
                VerbCommand::Compose {
                    definition,
                    with,
                    output,
                } => verb::compose_cmd(&engine, &definition, &with, &output),
            }
        }
    }
}

fn main() -> ExitCode {
    // Die quietly when the reader of our output goes away (`enact demo | head`), as Unix tools do,
    // instead of panicking on the failed write.
    #[cfg(unix)]
    #[allow(unsafe_code)]
    // SAFETY: called first thing, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
            eprintln!("error: {e:#}");
            // Bad input of any kind exits 2, as clap does for bad arguments.
            ExitCode::from(2)
        }
    }
}
