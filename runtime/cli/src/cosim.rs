//! `enact run` (a graph on a transport) and `enact node` (one node of a graph in this process).

use crate::args::RerunArgs;
use crate::files;
use anyhow::{anyhow, Context, Result};
use clap::Args;
use enact_cosim::transport::{Iceoryx2Bus, ZenohBus};
use enact_cosim::{Graph, RunEvent, RunOptions, TransportKind, ZenohSettings};
use std::path::PathBuf;

/// `enact run`: a graph of nodes (environment, extractor, tracker, planner, teacher, viewer)
/// in lockstep over a transport.
#[derive(Args)]
pub struct RunArgs {
    /// The graph file (TOML).
    pub graph: PathBuf,
    /// `inproc` (threads of this process), `iceoryx2` (processes, shared memory) or
    /// `zenoh` (processes, TCP).
    #[arg(long, default_value = "inproc")]
    pub transport: TransportKind,
    /// Replace the graph's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// zenoh: the endpoint this coordinator listens on (default: a free loopback port).
    #[arg(long, value_name = "tcp/HOST:PORT")]
    pub listen: Option<String>,
    /// zenoh: accept only nodes with these credentials (`user:password` lines; a hand-started
    /// node gives `--user` and `--password`); without it, any peer that can reach the endpoint
    /// joins.
    #[arg(long, value_name = "FILE")]
    pub users: Option<PathBuf>,
    /// Do not start this node: it is started by hand with `enact node` (repeatable).
    #[arg(long, value_name = "NODE")]
    pub external: Vec<String>,
    /// The run's id, which hand-started nodes need (default: a fresh one, logged with -v).
    #[arg(long, value_name = "ID")]
    pub run_id: Option<String>,
    #[command(flatten)]
    pub tls: TlsArgs,
    /// Print the whole execution as JSON.
    #[arg(long)]
    pub json: bool,
    /// Save the execution as JSON.
    #[arg(long, value_name = "FILE")]
    pub save: Option<PathBuf>,
    /// A teaching graph: the lexicon folder the verb is taught into (as `enact teach
    /// --lexicon`).
    #[arg(long, default_value = "lexicon")]
    pub lexicon: PathBuf,
    /// A teaching graph: how many episodes the verb should have had in all (default: the
    /// graph's, else one per scenario); a run that stopped resumes where it stopped.
    #[arg(long)]
    pub episodes: Option<u32>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// `enact run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let mut graph = Graph::load(&args.graph)?;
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
    args.tls.fits(args.listen.as_deref(), "listen")?;
    let program = std::env::current_exe().context("cannot find the enact binary")?;
    // Without --json, the run is printed as it happens: what a hand-started node needs, then
    // each step as soon as it is complete.
    let (transport, graph_path, seed, nodes) = (
        args.transport,
        args.graph.clone(),
        graph.run.seed,
        graph.nodes.len(),
    );
    let awaited = move |run_id: &str, endpoint: Option<&str>, external: &[String]| {
        for name in external {
            let connect = endpoint.map_or(String::new(), |e| format!(" --connect {e}"));
            println!(
                "waiting for node `{name}`: start it with `enact node {} --name {name} --run {run_id} \
                 --transport {transport}{connect}`",
                graph_path.display()
            );
        }
    };
    let progress = move |event: RunEvent<'_>| match event {
        RunEvent::Started {
            run_id,
            endpoint,
            external,
            verb,
            binding,
        } => {
            println!(
                "run {run_id} over {transport}: {verb} with {binding} (seed {seed}), {nodes} nodes"
            );
            awaited(run_id, endpoint, external);
        }
        RunEvent::Step(s) => println!(
            "{} planning {:>8.1} ms",
            crate::execute::step_summary(s),
            s.planning_ms
        ),
        RunEvent::Teaching {
            run_id,
            endpoint,
            external,
            verb,
            from,
            until,
        } => {
            println!(
                "teaching run {run_id} over {transport}: {verb}, episodes {} to {until} (seed {seed}), {nodes} nodes",
                from + 1
            );
            awaited(run_id, endpoint, external);
        }
        RunEvent::Episode(e) => println!("{}", crate::teach::episode_line(e)),
    };
    let options = RunOptions {
        transport: args.transport,
        program,
        run_id: args.run_id.clone(),
        zenoh_listen: args.listen.clone(),
        users: args.users.clone(),
        external: args.external.clone(),
        rerun: args.rerun.sink()?,
        tls: args.tls.router()?,
        progress: if args.json {
            None
        } else {
            Some(enact_cosim::Progress(std::sync::Arc::new(progress)))
        },
    };
    if graph.teach.is_some() {
        return teach_graph(args, &graph, &options);
    }
    if args.episodes.is_some() {
        return Err(anyhow!(
            "{}: `--episodes` is for a teaching graph (one with a `[teach]` section)",
            args.graph.display()
        ));
    }
    let result = enact_cosim::run(&graph, &options)
        .with_context(|| format!("running {} over {}", args.graph.display(), args.transport))?;
    let execution = &result.execution;
    if let Some(path) = &args.save {
        files::write_atomic(path, &(serde_json::to_string_pretty(execution)? + "\n"))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(execution)?);
        return Ok(());
    }
    match result.label {
        Some(label) => println!("{} (teacher: {label})", execution.outcome),
        None => println!("{}", execution.outcome),
    }
    Ok(())
}

/// `enact run` of a teaching graph: the verb taught episode after episode, into the lexicon.
fn teach_graph(args: &RunArgs, graph: &Graph, options: &RunOptions) -> Result<()> {
    if args.save.is_some() || args.json {
        return Err(anyhow!(
            "{}: a teaching graph saves its episodes in the lexicon (`--lexicon`); `--save` and \
             `--json` are for a run of one execution",
            args.graph.display()
        ));
    }
    let lexicon = enact_teach::Lexicon::open(&args.lexicon)?;
    let result = enact_cosim::teaching::teach(graph, options, &lexicon, args.episodes)
        .with_context(|| {
            format!(
                "teaching with {} over {}",
                args.graph.display(),
                args.transport
            )
        })?;
    let successes = result
        .entry
        .episodes
        .iter()
        .rev()
        .take(result.taught as usize)
        .filter(|e| e.label == enact_vfsm::Label::Success)
        .count();
    let verb = result.entry.name()?;
    println!(
        "taught `{verb}` for {} episodes ({successes} successful this run); the lexicon is in {}",
        result.taught,
        lexicon.dir().display()
    );
    Ok(())
}

/// `enact node`: one node of a graph in this process, joining a run started by `enact run`.
#[derive(Args)]
pub struct NodeArgs {
    /// The graph file (TOML).
    pub graph: PathBuf,
    /// The node to run.
    #[arg(long)]
    pub name: String,
    /// The run's id (printed by the coordinator).
    #[arg(long)]
    pub run: String,
    /// `iceoryx2` or `zenoh`.
    #[arg(long)]
    pub transport: TransportKind,
    /// zenoh: the coordinator's endpoint.
    #[arg(long, value_name = "tcp/HOST:PORT")]
    pub connect: Option<String>,
    /// zenoh: join as a peer, linked directly to the run's other peers (the coordinator tells
    /// each about the others), not only through the coordinator. `enact run` starts its own
    /// nodes so unless the run has `--users` or TLS.
    #[arg(long)]
    pub peer: bool,
    /// zenoh, with `--peer`: the endpoint the other peers reach this node on (a free loopback
    /// port by default, which suits nodes on the coordinator's host only).
    #[arg(long, value_name = "tcp/HOST:PORT", requires = "peer")]
    pub listen: Option<String>,
    /// zenoh, with `--peer`: how many peers the run has, this one included; the node joins the
    /// run once linked to all the others (at most the graph's startup timeout), so that no
    /// message changes route while the run goes.
    #[arg(long, value_name = "N", requires = "peer")]
    pub peers: Option<usize>,
    #[command(flatten)]
    pub credentials: CredentialArgs,
    #[command(flatten)]
    pub tls: TlsArgs,
    /// Replace the graph's seed (must match the coordinator's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Exit when stdin closes (set by `enact run` for the nodes it starts).
    #[arg(long, hide = true)]
    pub watch_stdin: bool,
}

/// zenoh's TLS transport (`tls/HOST:PORT` endpoints): the files, in PEM.
#[derive(Args, Clone, Default)]
pub struct TlsArgs {
    /// zenoh over TLS: the certificate authority to trust (a coordinator also hands it to the
    /// nodes or workers it starts).
    #[arg(long, value_name = "FILE.pem")]
    pub tls_ca: Option<PathBuf>,
    /// zenoh over TLS, a coordinator: its certificate (signed by `--tls-ca`; its names must
    /// include the host the others connect to).
    #[arg(long, value_name = "FILE.pem", requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// zenoh over TLS, a coordinator: its private key.
    #[arg(long, value_name = "FILE.pem", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
}

impl TlsArgs {
    /// Each file given must be a regular file this process can read, checked before zenoh
    /// sees it (zenoh's own error names neither the option nor the file).
    fn checked(path: &std::path::Path, option: &str) -> Result<PathBuf> {
        enact_host::files::read_bounded(path, 1 << 20)
            .map(|_| path.to_path_buf())
            .map_err(|e| anyhow!("--{option} {}: {e}", path.display()))
    }

    /// Refuses TLS files with an endpoint that is not `tls/` (the traffic would go in clear)
    /// and a `tls/` endpoint without them.
    pub fn fits(&self, endpoint: Option<&str>, option: &str) -> Result<()> {
        let Some(endpoint) = endpoint else {
            return Ok(());
        };
        match (self.tls_ca.is_some(), endpoint.starts_with("tls/")) {
            (true, false) => Err(anyhow!(
                "--{option} {endpoint}: with --tls-ca the endpoint must be tls/HOST:PORT"
            )),
            (false, true) => Err(anyhow!(
                "--{option} {endpoint}: a tls/ endpoint needs --tls-ca"
            )),
            _ => Ok(()),
        }
    }

    /// A coordinator's TLS: the authority, certificate and key together, or none.
    pub fn router(&self) -> Result<Option<enact_cosim::Tls>> {
        match (&self.tls_ca, &self.tls_cert, &self.tls_key) {
            (None, None, None) => Ok(None),
            (Some(ca), Some(cert), Some(key)) => Ok(Some(enact_cosim::Tls {
                ca: Self::checked(ca, "tls-ca")?,
                certificate: Some(Self::checked(cert, "tls-cert")?),
                key: Some(Self::checked(key, "tls-key")?),
            })),
            _ => Err(anyhow!(
                "a coordinator over TLS needs --tls-ca, --tls-cert and --tls-key together"
            )),
        }
    }

    /// A node's or worker's TLS: the authority it trusts.
    pub fn client(&self) -> Result<Option<enact_cosim::Tls>> {
        if self.tls_cert.is_some() || self.tls_key.is_some() {
            return Err(anyhow!(
                "--tls-cert and --tls-key are for the coordinator; a node or worker needs only --tls-ca"
            ));
        }
        self.tls_ca
            .as_deref()
            .map(|ca| {
                Ok(enact_cosim::Tls {
                    ca: Self::checked(ca, "tls-ca")?,
                    ..Default::default()
                })
            })
            .transpose()
    }
}

/// zenoh credentials, when the coordinator asks for them.
#[derive(Args)]
pub struct CredentialArgs {
    /// zenoh: user name, when the coordinator asks for credentials.
    #[arg(long)]
    pub user: Option<String>,
    /// zenoh: password (or `ENACT_ZENOH_PASSWORD`).
    #[arg(long, env = "ENACT_ZENOH_PASSWORD", hide_env_values = true)]
    pub password: Option<String>,
}

impl CredentialArgs {
    /// The user and password, when a user is given.
    pub fn pair(&self) -> Option<(String, String)> {
        self.user
            .clone()
            .map(|u| (u, self.password.clone().unwrap_or_default()))
    }
}

/// `enact worker`: joins a distributed experiment and runs its learning trajectories until it
/// is done.
#[derive(Args)]
pub struct WorkerArgs {
    /// The coordinator's endpoint.
    #[arg(long, value_name = "tcp/HOST:PORT")]
    pub connect: String,
    #[command(flatten)]
    pub credentials: CredentialArgs,
    #[command(flatten)]
    pub tls: TlsArgs,
    /// Exit when stdin closes (set by the coordinator for the workers it starts).
    #[arg(long, hide = true)]
    pub watch_stdin: bool,
}

/// `enact worker`.
pub fn worker(args: &WorkerArgs) -> Result<()> {
    if args.watch_stdin {
        watch_stdin();
    }
    args.tls.fits(Some(&args.connect), "connect")?;
    Ok(enact_cosim::distributed::work(&ZenohSettings {
        connect: vec![args.connect.clone()],
        credentials: args.credentials.pair(),
        tls: args.tls.client()?,
        ..ZenohSettings::default()
    })?)
}

/// `enact node`.
pub fn node(args: &NodeArgs) -> Result<()> {
    let mut graph = Graph::load(&args.graph)?;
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
                &args.run,
                &format!("{}-{}", args.run, args.name),
                !args.watch_stdin,
            )?;
            enact_cosim::nodes::run_node(&graph, &args.name, &mut bus).with_context(context)
        }
        TransportKind::Zenoh => {
            let connect = args.connect.clone().ok_or_else(|| {
                anyhow!("zenoh needs `--connect tcp/HOST:PORT` (the coordinator)")
            })?;
            args.tls.fits(Some(&connect), "connect")?;
            if args.peer && (args.credentials.pair().is_some() || args.tls.tls_ca.is_some()) {
                return Err(anyhow!(
                    "--peer works without --user and TLS only: a peer's direct links would carry \
                     no credentials and no certificate"
                ));
            }
            let session = ZenohSettings {
                peer: args.peer,
                listen: args.listen.iter().cloned().collect(),
                connect: vec![connect],
                credentials: args.credentials.pair(),
                tls: args.tls.client()?,
                ..ZenohSettings::default()
            }
            .open()?;
            if let Some(peers) = args.peers {
                let limit = std::time::Duration::from_secs_f64(graph.run.startup_timeout_s);
                ZenohBus::await_peer_links(&session, peers.saturating_sub(1), limit);
            }
            let mut bus = ZenohBus::new(&args.run, session);
            enact_cosim::nodes::run_node(&graph, &args.name, &mut bus).with_context(context)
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
