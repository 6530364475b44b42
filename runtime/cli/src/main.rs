//! `enact`: teach a robot verbs, compose them, check and recognise traces.

mod demo;
mod files;
mod verb;

use clap::{Parser, Subcommand, ValueEnum};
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
enum Command {
    /// Learn a verb from recorded traces, show it, compose go-via from it, recognise journeys.
    Demo {
        /// Also save the learned models and their DOT drawings in this folder.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Learn, show, check and compose verb models.
    #[command(subcommand)]
    Verb(VerbCommand),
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
    },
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
        Command::Demo { out } => demo::run(out.as_deref()),
        Command::Recognize {
            models,
            trace,
            bind,
            all,
        } => verb::recognize_cmd(&models, &trace, bind.as_deref(), all),
        Command::Verb(v) => match v {
            VerbCommand::Learn {
                traces,
                signature,
                from,
                match_mode,
                output,
            } => verb::learn(
                &traces,
                signature.as_deref(),
                from.as_deref(),
                match_mode.map(|m| match m {
                    Mode::All => MatchMode::AllMatching,
                    Mode::MostSpecific => MatchMode::MostSpecific,
                }),
                &output,
            ),
            VerbCommand::Show { model, dot } => verb::show(&model, dot),
            VerbCommand::Check { model, trace, json } => verb::check(&model, &trace, json),
            VerbCommand::Compose {
                definition,
                with,
                output,
            } => verb::compose_cmd(&definition, &with, &output),
        },
    }
}

fn main() -> ExitCode {
    // Die quietly when the reader of our output goes away (`enact demo | head`), as Unix tools do,
    // instead of panicking on the failed write.
    #[cfg(unix)]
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
