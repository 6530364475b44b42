//! The coordinator of a run: starts the graph's nodes (threads in-process, `enact node`
//! processes otherwise), says go once all are ready, collects every topic into the trace, and
//! stops the run when it ends or when a node fails or disappears.

use crate::context::RunContext;
use crate::graph::{Graph, NodeKind, Port};
use crate::message::{Control, Envelope};
use crate::nodes::{run_node, ControlOutlet, CONTROL};
use crate::trace::{LiveView, TraceBuilder};
use crate::transport::{Bus, Iceoryx2Bus, InprocBus, TransportKind, ZenohBus, ZenohSettings};
use crate::CosimError;
use enact_exec::Execution;
use enact_vfsm::Label;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How to run a graph.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The transport between nodes.
    pub transport: TransportKind,
    /// The program whose `node` subcommand runs one node (the `enact` binary).
    pub program: PathBuf,
    /// The run's id (namespaces its topics); a fresh one when `None`.
    pub run_id: Option<String>,
    /// zenoh: the endpoint the coordinator listens on (`tcp/127.0.0.1:PORT`); a free loopback
    /// port when `None`.
    pub zenoh_listen: Option<String>,
    /// zenoh: accept only nodes with these credentials (`user:password` lines); the nodes the
    /// run starts itself get a secret of their own. `None` accepts any peer that can reach
    /// the endpoint.
    pub users: Option<PathBuf>,
    /// Nodes not to spawn: they are started by hand (`enact node`) and join the run.
    pub external: Vec<String>,
    /// Also stream the run to Rerun.
    pub rerun: Option<enact_viewer::Sink>,
    /// zenoh: TLS (the coordinator's certificate and key, and the authority the nodes it
    /// starts trust); the default endpoint is then `tls/127.0.0.1:PORT`.
    pub tls: Option<crate::Tls>,
    /// Told of the run as it happens: its start (with what a node started by hand needs), then
    /// each step as soon as all its messages are in.
    pub progress: Option<Progress>,
}

/// A callback of [`RunOptions::progress`].
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(RunEvent<'_>) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress(..)")
    }
}

/// What [`RunOptions::progress`] is told.
#[derive(Clone, Debug)]
pub enum RunEvent<'a> {
    /// The nodes are started (or awaited, if external) and the coordinator listens.
    Started {
        /// The run's id (`enact node --run`).
        run_id: &'a str,
        /// zenoh: the endpoint nodes connect to (`enact node --connect`).
        endpoint: Option<&'a str>,
        /// The nodes to be started by hand.
        external: &'a [String],
        /// The verb and its binding, as `enact execute` prints them.
        verb: String,
        /// The objects bound to its roles.
        binding: String,
    },
    /// A step, complete.
    Step(&'a enact_exec::StepRecord),
}

/// What a run gives.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The run's id.
    pub run_id: String,
    /// The execution, as `enact execute` records it.
    pub execution: Execution,
    /// The teacher's label, when the graph has a teacher.
    pub label: Option<Label>,
}

/// A free TCP port on loopback (for the coordinator's zenoh endpoint).
pub fn free_loopback_port() -> Result<u16, CosimError> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").map_err(|source| CosimError::Io {
        what: "no free loopback port".into(),
        source,
    })?;
    listener
        .local_addr()
        .map(|a| a.port())
        .map_err(|source| CosimError::Io {
            what: "no free loopback port".into(),
            source,
        })
}

enum Worker {
    Thread(JoinHandle<Result<(), CosimError>>),
    Process(Child),
    External,
}

/// Stops whatever is still running when the coordinator returns, however it returns.
struct Nodes {
    workers: BTreeMap<String, Worker>,
}

impl Nodes {
    /// A node that ended before the run did, and how.
    fn dead(&mut self) -> Option<(String, String)> {
        for (name, worker) in self.workers.iter_mut() {
            match worker {
                Worker::Process(child) => {
                    if let Ok(Some(status)) = child.try_wait() {
                        return Some((name.clone(), describe_exit(status)));
                    }
                }
                Worker::Thread(handle) if handle.is_finished() => {
                    return Some((name.clone(), "its thread ended".into()));
                }
                _ => {}
            }
        }
        None
    }

    /// A node started by hand whose announcement was withdrawn (over zenoh: its process or
    /// its link died). The nodes this coordinator started are watched as processes instead,
    /// which says how they ended.
    fn departed(
        &mut self,
        departures: &mut Option<enact_bus::Departures>,
    ) -> Option<(String, String)> {
        let departures = departures.as_mut()?;
        while let Some(name) = departures.gone() {
            if matches!(self.workers.get(&name), Some(Worker::External)) {
                return Some((
                    name,
                    "left the run: its zenoh liveliness token was withdrawn (the process or its \
                     link died)"
                        .into(),
                ));
            }
        }
        None
    }

    fn stop(&mut self, grace: Duration) {
        let until = Instant::now() + grace;
        for (_, worker) in std::mem::take(&mut self.workers) {
            match worker {
                Worker::Process(mut child) => stop_child(&mut child, until),
                Worker::Thread(handle) => {
                    // Threads stop on `Stop`, or at their own patience limit.
                    while Instant::now() < until && !handle.is_finished() {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    if handle.is_finished() {
                        let _ = handle.join();
                    }
                }
                Worker::External => {}
            }
        }
    }
}

impl Drop for Nodes {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(2));
    }
}

/// Waits for a child process to exit until `until`, then kills it.
pub(crate) fn stop_child(child: &mut Child, until: Instant) {
    while Instant::now() < until {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if let Ok(None) = child.try_wait() {
        let _ = child.kill();
    }
    let _ = child.wait();
}

fn describe_exit(status: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(signal) = status.signal() {
            return format!("it was killed by signal {signal}");
        }
    }
    match status.code() {
        Some(code) => format!("it exited with status {code}"),
        None => "it exited".into(),
    }
}

/// Runs a graph once.
pub fn run(graph: &Graph, options: &RunOptions) -> Result<RunResult, CosimError> {
    let context = RunContext::load(graph)?;
    let run_id = options
        .run_id
        .clone()
        .unwrap_or_else(crate::transport::fresh_run_id);
    // Held until the run ends: another run under this id on this host is refused.
    let _run_lock = match options.transport {
        TransportKind::Inproc => None,
        _ => Some(crate::transport::RunLock::acquire(&run_id)?),
    };
    let credentials = match (&options.users, options.transport) {
        (Some(users), TransportKind::Zenoh) => {
            Some(crate::credentials::Credentials::with_local(users)?)
        }
        (Some(_), _) => {
            return Err(CosimError::Graph {
                path: graph.path.clone(),
                message: "--users is for zenoh runs: inproc and iceoryx2 never leave this host"
                    .into(),
            })
        }
        (None, _) => None,
    };
    if options.tls.is_some() && options.transport != TransportKind::Zenoh {
        return Err(CosimError::Graph {
            path: graph.path.clone(),
            message: "--tls-* is for zenoh runs: inproc and iceoryx2 never leave this host".into(),
        });
    }
    let mut inproc = None;
    let mut zenoh_endpoint = None;
    let mut bus: Box<dyn Bus> = match options.transport {
        TransportKind::Inproc => {
            let b = InprocBus::new(&run_id);
            inproc = Some(b.clone());
            Box::new(b)
        }
        TransportKind::Iceoryx2 => {
            Box::new(Iceoryx2Bus::open(&run_id, &format!("{run_id}-run"), true)?)
        }
        TransportKind::Zenoh => {
            let endpoint = match &options.zenoh_listen {
                Some(e) => e.clone(),
                None => {
                    let scheme = if options.tls.is_some() { "tls" } else { "tcp" };
                    format!("{scheme}/127.0.0.1:{}", free_loopback_port()?)
                }
            };
            let session = ZenohSettings {
                router: true,
                listen: vec![endpoint.clone()],
                dictionary: credentials.as_ref().map(|c| c.dictionary().to_path_buf()),
                tls: options.tls.clone(),
                ..ZenohSettings::default()
            }
            .open()?;
            zenoh_endpoint = Some(endpoint);
            Box::new(ZenohBus::new(&run_id, session))
        }
    };

    // Subscribe before anything can be sent.
    let ports: Vec<(Port, String)> = Port::ALL
        .iter()
        .filter_map(|&p| graph.published_topic(p).map(|t| (p, t)))
        .collect();
    let mut topics = vec![CONTROL.to_string()];
    topics.extend(ports.iter().map(|(_, t)| t.clone()));
    let mut mailbox = bus.mailbox(&topics)?;
    let mut departures = bus.departures()?;
    let mut control = ControlOutlet::open(bus.as_mut())?;

    let mut nodes = Nodes {
        workers: BTreeMap::new(),
    };
    for name in graph.nodes.keys() {
        let worker = if options.external.contains(name) {
            Worker::External
        } else if let Some(b) = &inproc {
            let (graph, name, mut b) = (graph.clone(), name.clone(), b.clone());
            Worker::Thread(std::thread::spawn(move || run_node(&graph, &name, &mut b)))
        } else {
            let mut command = Command::new(&options.program);
            command
                .arg("node")
                .arg(&graph.path)
                .args(["--name", name, "--run", &run_id])
                .args(["--transport", &options.transport.to_string()])
                // The node exits when this pipe closes: a coordinator that dies takes its
                // nodes with it.
                .arg("--watch-stdin")
                .stdin(Stdio::piped())
                .stdout(Stdio::null());
            if let Some(e) = &zenoh_endpoint {
                command.args(["--connect", e]);
            }
            if let Some(tls) = &options.tls {
                command.arg("--tls-ca").arg(&tls.ca);
            }
            if let Some(c) = &credentials {
                c.hand_to(&mut command);
            }
            let child = command.spawn().map_err(|e| CosimError::Io {
                what: format!("cannot start node `{name}` ({})", options.program.display()),
                source: e,
            })?;
            Worker::Process(child)
        };
        nodes.workers.insert(name.clone(), worker);
    }
    if let Some(e) = &zenoh_endpoint {
        tracing::info!(endpoint = %e, run = %run_id, "coordinator listening");
    }
    if let Some(Progress(progress)) = &options.progress {
        progress(RunEvent::Started {
            run_id: &run_id,
            endpoint: zenoh_endpoint.as_deref(),
            external: &options.external,
            verb: context.verb.signature().to_string(),
            binding: context.binding.display(context.verb.signature()),
        });
    }

    // Everyone ready, then go.
    let mut ready = BTreeSet::new();
    let started = Instant::now();
    let startup = Duration::from_secs_f64(graph.run.startup_timeout_s);
    let mut early: Vec<(usize, Vec<u8>)> = Vec::new();
    while ready.len() < graph.nodes.len() {
        match mailbox.recv(Duration::from_millis(100))? {
            Some((0, bytes)) => match crate::wire::accept::<Control>(&bytes, CONTROL) {
                Some(Control::Ready { node }) if graph.nodes.contains_key(&node) => {
                    ready.insert(node);
                }
                Some(Control::Failed { node, error }) if graph.nodes.contains_key(&node) => {
                    let _ = control.send(&Control::Stop);
                    return Err(CosimError::NodeFailed { node, error });
                }
                _ => {}
            },
            Some(other) => early.push(other),
            None => {}
        }
        if let Some((node, how)) = nodes.dead().or_else(|| nodes.departed(&mut departures)) {
            let _ = control.send(&Control::Stop);
            return Err(CosimError::NodeDied {
                node,
                how,
                step: None,
            });
        }
        if started.elapsed() > startup {
            let missing: Vec<&String> =
                graph.nodes.keys().filter(|n| !ready.contains(*n)).collect();
            let _ = control.send(&Control::Stop);
            return Err(CosimError::Protocol(format!(
                "nodes never became ready: {}",
                missing
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    control.send(&Control::Go)?;
    tracing::info!(run = %run_id, transport = %options.transport, nodes = graph.nodes.len(), "run started");

    let mut trace = TraceBuilder::new(&context, graph.run.seed);
    let mut recording = match &options.rerun {
        Some(sink) => Some(LiveView::open(sink, &context)?),
        None => None,
    };
    let has_teacher = graph.node_of(NodeKind::Teacher).is_some();
    let step_timeout = Duration::from_secs_f64(graph.run.step_timeout_s);
    let mut last_progress = Instant::now();
    for (i, bytes) in early {
        if let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &topics[i]) {
            trace.push(ports[i - 1].0, envelope)?;
        }
    }
    let mut reported = 0;
    let execution = loop {
        if let Some(Progress(progress)) = &options.progress {
            while reported < trace.complete_steps() {
                reported += 1;
                if let Some(step) = trace.so_far(reported).and_then(|e| e.steps.last().cloned()) {
                    progress(RunEvent::Step(&step));
                }
            }
        }
        if let Some(execution) = trace.execution() {
            if !has_teacher || trace.label().is_some() {
                break execution;
            }
        }
        match mailbox.recv(Duration::from_millis(50))? {
            Some((0, bytes)) => {
                if let Some(Control::Failed { node, error }) =
                    crate::wire::accept::<Control>(&bytes, CONTROL)
                {
                    if graph.nodes.contains_key(&node) {
                        let _ = control.send(&Control::Stop);
                        return Err(CosimError::NodeFailed { node, error });
                    }
                    tracing::warn!(%node, "ignored a failure report from a node not in the graph");
                }
            }
            Some((i, bytes)) => {
                let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &topics[i]) else {
                    continue;
                };
                trace.push(ports[i - 1].0, envelope)?;
                last_progress = Instant::now();
                if let Some(r) = recording.as_mut() {
                    r.update(&trace);
                }
            }
            None => {}
        }
        if let Some((node, how)) = nodes.dead().or_else(|| nodes.departed(&mut departures)) {
            let _ = control.send(&Control::Stop);
            return Err(CosimError::NodeDied {
                node,
                how,
                step: Some(trace.complete_steps()),
            });
        }
        if last_progress.elapsed() > step_timeout {
            let _ = control.send(&Control::Stop);
            let waiting = match trace.awaited(has_teacher) {
                Some((step, port)) => {
                    let node = graph
                        .nodes
                        .iter()
                        .find(|(_, n)| n.kind.outputs().contains(&port))
                        .map_or("?", |(name, _)| name.as_str());
                    format!(
                        "node `{node}` has not sent its {} for step {step}",
                        port.name()
                    )
                }
                None => "every message is in".to_string(),
            };
            return Err(CosimError::Protocol(format!(
                "no message for {:.0} s: {waiting}; the run stopped",
                step_timeout.as_secs_f64()
            )));
        }
    };
    control.send(&Control::Stop)?;
    nodes.stop(Duration::from_secs(10));
    if let Some(mut r) = recording {
        r.update(&trace);
        r.finish()?;
    }
    Ok(RunResult {
        run_id,
        execution,
        label: trace.label(),
    })
}
