//! The coordinator of a run: starts the graph's nodes (threads in-process, `enact node`
//! processes otherwise), says go once all are ready, collects every topic into the trace, and
//! stops the run when it ends or when a node fails or disappears.

use crate::context::RunContext;
use crate::graph::{Graph, NodeKind, Port};
use crate::message::{Body, Control, Envelope, EpisodeSpec};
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
    /// A teaching run's nodes are started (or awaited, if external).
    Teaching {
        /// The run's id (`enact node --run`).
        run_id: &'a str,
        /// zenoh: the endpoint nodes connect to (`enact node --connect`).
        endpoint: Option<&'a str>,
        /// The nodes to be started by hand.
        external: &'a [String],
        /// The verb taught.
        verb: String,
        /// Episodes it had before this run.
        from: u32,
        /// Episodes it will have after it.
        until: u32,
    },
    /// A teaching episode, learned and saved.
    Episode(&'a enact_teach::Episode),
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
    /// A node that ended before the run did, and how: `Err` with a node thread's own error.
    fn dead(&mut self) -> Option<(String, Result<String, String>)> {
        let mut ended_thread = None;
        for (name, worker) in self.workers.iter_mut() {
            match worker {
                Worker::Process(child) => {
                    if let Ok(Some(status)) = child.try_wait() {
                        return Some((name.clone(), Ok(describe_exit(status))));
                    }
                }
                Worker::Thread(handle) if handle.is_finished() => {
                    ended_thread = Some(name.clone());
                    break;
                }
                _ => {}
            }
        }
        // A thread's own error says what stopped it (a plugin past its deadline, say): the
        // message it also published may not have arrived yet.
        let name = ended_thread?;
        let Some(Worker::Thread(handle)) = self.workers.remove(&name) else {
            return None;
        };
        let how = match handle.join() {
            Ok(Err(e)) => Err(e.to_string()),
            Ok(Ok(())) => Ok("its thread ended".into()),
            Err(_) => Ok("its thread panicked".into()),
        };
        Some((name, how))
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
    if graph.teach.is_some() {
        return Err(CosimError::Graph {
            path: graph.path.clone(),
            message: "this is a teaching graph (`[teach]`): it runs with `enact run` as a \
                      teaching run (enact_cosim::teaching::teach)"
                .into(),
        });
    }
    let context = RunContext::load(graph)?;
    let mut coordinator = Coordinator::start(graph, options)?;
    if let Some(Progress(progress)) = &options.progress {
        progress(RunEvent::Started {
            run_id: &coordinator.run_id,
            endpoint: coordinator.endpoint.as_deref(),
            external: &options.external,
            verb: context.verb.signature().to_string(),
            binding: context.binding.display(context.verb.signature()),
        });
    }
    coordinator.await_ready()?;
    let recording = match &options.rerun {
        Some(sink) => Some(LiveView::open(sink, &context)?),
        None => None,
    };
    let outcome = coordinator.execute(&context, graph.run.seed, 0, recording, true)?;
    coordinator.finish()?;
    Ok(RunResult {
        run_id: coordinator.run_id.clone(),
        execution: outcome.execution,
        label: outcome.label,
    })
}

/// What one execution through the graph gave.
pub(crate) struct Outcome {
    /// The execution, as `enact execute` records it.
    pub(crate) execution: Execution,
    /// The teacher's label, when the graph has a teacher.
    pub(crate) label: Option<Label>,
    /// A teaching episode's lesson (the teacher's) and model (the learner's).
    pub(crate) lesson: Option<Body>,
    pub(crate) model: Option<Body>,
}

/// The coordinator's side of a run: the bus, the nodes it started, and what it has heard.
pub(crate) struct Coordinator<'g> {
    graph: &'g Graph,
    options: &'g RunOptions,
    pub(crate) run_id: String,
    /// zenoh: the endpoint nodes connect to.
    pub(crate) endpoint: Option<String>,
    mailbox: Box<dyn crate::transport::Mailbox>,
    departures: Option<enact_bus::Departures>,
    control: ControlOutlet,
    nodes: Nodes,
    /// The mailbox's topics: the control topic, then each published port's.
    topics: Vec<String>,
    ports: Vec<(Port, String)>,
    /// Data that came before it was awaited.
    early: Vec<(usize, Vec<u8>)>,
    /// `Go` has been sent.
    gone: bool,
    /// The episode `Start` was last sent for.
    started_episode: Option<u32>,
    // Kept open for the run: the bus (the inproc nodes share it) and, off-process, the lock
    // that refuses a second run under this id on this host.
    _bus: Box<dyn Bus>,
    _run_lock: Option<crate::transport::RunLock>,
}

impl<'g> Coordinator<'g> {
    /// Opens the bus and starts (or awaits, if external) every node.
    pub(crate) fn start(
        graph: &'g Graph,
        options: &'g RunOptions,
    ) -> Result<Coordinator<'g>, CosimError> {
        let run_id = options
            .run_id
            .clone()
            .unwrap_or_else(crate::transport::fresh_run_id);
        // Held until the run ends: another run under this id on this host is refused.
        let run_lock = match options.transport {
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
                    message: "--users is for zenoh runs: inproc and iceoryx2 never leave this \
                              host"
                        .into(),
                })
            }
            (None, _) => None,
        };
        if options.tls.is_some() && options.transport != TransportKind::Zenoh {
            return Err(CosimError::Graph {
                path: graph.path.clone(),
                message: "--tls-* is for zenoh runs: inproc and iceoryx2 never leave this host"
                    .into(),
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
        let mailbox = bus.mailbox(&topics)?;
        let departures = bus.departures()?;
        let control = ControlOutlet::open(bus.as_mut())?;

        let mut nodes = Nodes {
            workers: BTreeMap::new(),
        };
        // The nodes this process starts; over zenoh they link to one another as peers.
        let local_nodes = graph
            .nodes
            .keys()
            .filter(|n| !options.external.contains(*n))
            .count();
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
                    // The nodes started here share this host: as zenoh peers they link to one
                    // another on loopback and a message crosses one link, not two through the
                    // router (README, the co-simulation figures). With credentials or TLS
                    // they stay clients: peer links would need every node to check the
                    // others' credentials and show a certificate of its own.
                    if credentials.is_none() && options.tls.is_none() {
                        command
                            .arg("--peer")
                            .arg("--peers")
                            .arg(local_nodes.to_string());
                    }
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
        Ok(Coordinator {
            graph,
            options,
            run_id,
            endpoint: zenoh_endpoint,
            mailbox,
            departures,
            control,
            nodes,
            topics,
            ports,
            early: Vec::new(),
            gone: false,
            started_episode: None,
            _bus: bus,
            _run_lock: run_lock,
        })
    }

    /// Stops the run's nodes and returns `error`.
    fn abort(&mut self, error: CosimError) -> CosimError {
        let _ = self.control.send(&Control::Stop);
        error
    }

    /// A node that died or left, as the error that stops the run.
    fn casualty(&mut self, step: Option<u32>) -> Option<CosimError> {
        let (node, how) = self.nodes.dead().or_else(|| {
            self.nodes
                .departed(&mut self.departures)
                .map(|(node, how)| (node, Ok(how)))
        })?;
        Some(self.abort(match how {
            Ok(how) => CosimError::NodeDied { node, how, step },
            Err(error) => CosimError::NodeFailed { node, error },
        }))
    }

    /// A control message the waiting loop did not ask for: a node of the graph that failed
    /// stops the run; a late announcement is answered again (below); the rest is ignored.
    fn unasked(&mut self, message: &Control) -> Option<CosimError> {
        match message {
            // `Go` and `Start` are sent once, and a node whose subscription had not yet reached
            // the router missed one (seen once over TLS: the node waited for `Go` while the
            // run waited for it). It announces until answered, so it is answered again; a node
            // past that point ignores the repeat.
            Control::Ready { node } if self.gone && self.graph.nodes.contains_key(node) => {
                tracing::debug!(%node, "answered a late `ready` with `go` again");
                let _ = self.control.send(&Control::Go);
                None
            }
            Control::Prepared { node, episode }
                if self.started_episode == Some(*episode)
                    && self.graph.nodes.contains_key(node) =>
            {
                tracing::debug!(%node, episode, "answered a late `prepared` with `start` again");
                let _ = self.control.send(&Control::Start { episode: *episode });
                None
            }
            Control::Failed { node, error } if self.graph.nodes.contains_key(node) => {
                Some(self.abort(CosimError::NodeFailed {
                    node: node.clone(),
                    error: error.clone(),
                }))
            }
            Control::Failed { node, .. } => {
                tracing::warn!(%node, "ignored a failure report from a node not in the graph");
                None
            }
            _ => None,
        }
    }

    /// Waits until every node is ready, then says go.
    pub(crate) fn await_ready(&mut self) -> Result<(), CosimError> {
        let mut ready = BTreeSet::new();
        let started = Instant::now();
        let startup = Duration::from_secs_f64(self.graph.run.startup_timeout_s);
        while ready.len() < self.graph.nodes.len() {
            match self.mailbox.recv(Duration::from_millis(100))? {
                Some((0, bytes)) => match crate::wire::accept::<Control>(&bytes, CONTROL) {
                    Some(Control::Ready { node }) if self.graph.nodes.contains_key(&node) => {
                        ready.insert(node);
                    }
                    Some(other) => {
                        if let Some(e) = self.unasked(&other) {
                            return Err(e);
                        }
                    }
                    None => {}
                },
                Some(other) => self.early.push(other),
                None => {}
            }
            if let Some(e) = self.casualty(None) {
                return Err(e);
            }
            if started.elapsed() > startup {
                let missing = self.missing(&ready);
                return Err(self.abort(CosimError::Protocol(format!(
                    "nodes never became ready: {missing}"
                ))));
            }
        }
        self.control.send(&Control::Go)?;
        self.gone = true;
        tracing::info!(run = %self.run_id, transport = %self.options.transport, nodes = self.graph.nodes.len(), "run started");
        Ok(())
    }

    fn missing(&self, ready: &BTreeSet<String>) -> String {
        self.graph
            .nodes
            .keys()
            .filter(|n| !ready.contains(*n))
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// A teaching graph: hands every node the next episode (repeated until all have it) and
    /// starts it once all are prepared.
    pub(crate) fn prepare(&mut self, episode: &EpisodeSpec) -> Result<(), CosimError> {
        let mut prepared = BTreeSet::new();
        let started = Instant::now();
        let startup = Duration::from_secs_f64(self.graph.run.startup_timeout_s);
        let mut last_sent: Option<Instant> = None;
        while prepared.len() < self.graph.nodes.len() {
            if last_sent.is_none_or(|t| t.elapsed() > Duration::from_millis(250)) {
                self.control.send(&Control::Episode(episode.clone()))?;
                last_sent = Some(Instant::now());
            }
            // What the previous episode left on the bus is of no use now.
            if let Some((0, bytes)) = self.mailbox.recv(Duration::from_millis(50))? {
                match crate::wire::accept::<Control>(&bytes, CONTROL) {
                    Some(Control::Prepared { node, episode: k })
                        if k == episode.episode && self.graph.nodes.contains_key(&node) =>
                    {
                        prepared.insert(node);
                    }
                    Some(other) => {
                        if let Some(e) = self.unasked(&other) {
                            return Err(e);
                        }
                    }
                    None => {}
                }
            }
            if let Some(e) = self.casualty(None) {
                return Err(e);
            }
            if started.elapsed() > startup {
                let missing = self.missing(&prepared);
                return Err(self.abort(CosimError::Protocol(format!(
                    "episode {}: nodes never became ready for it: {missing}",
                    episode.episode
                ))));
            }
        }
        self.control.send(&Control::Start {
            episode: episode.episode,
        })?;
        self.started_episode = Some(episode.episode);
        Ok(())
    }

    /// Collects one execution (episode `episode`; 0 in a run of one) until it has ended, the
    /// teacher has labelled it and, teaching, the learner has learned from it. Steps are
    /// reported when `report_steps`.
    pub(crate) fn execute(
        &mut self,
        context: &RunContext,
        seed: u64,
        episode: u32,
        mut recording: Option<LiveView>,
        report_steps: bool,
    ) -> Result<Outcome, CosimError> {
        let graph = self.graph;
        let mut trace = TraceBuilder::new(context, seed);
        let has_teacher = graph.node_of(NodeKind::Teacher).is_some();
        let teaching = graph.teach.is_some();
        let awaits = EpisodeAwaits {
            has_teacher,
            teaching,
        };
        let step_timeout = Duration::from_secs_f64(graph.run.step_timeout_s);
        let mut last_progress = Instant::now();
        let (mut lesson, mut model) = (None, None);
        // A teaching episode's lesson and model are not part of the trace.
        fn take(
            trace: &mut TraceBuilder,
            lesson: &mut Option<Body>,
            model: &mut Option<Body>,
            port: Port,
            envelope: Envelope,
        ) -> Result<(), CosimError> {
            match port {
                Port::Lesson => *lesson = Some(envelope.body),
                Port::Model => *model = Some(envelope.body),
                port => trace.push(port, envelope)?,
            }
            Ok(())
        }
        for (i, bytes) in std::mem::take(&mut self.early) {
            if let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &self.topics[i]) {
                if envelope.episode == episode {
                    take(
                        &mut trace,
                        &mut lesson,
                        &mut model,
                        self.ports[i - 1].0,
                        envelope,
                    )?;
                }
            }
        }
        let mut reported = 0;
        let execution = loop {
            if let (Some(Progress(progress)), true) = (&self.options.progress, report_steps) {
                while reported < trace.complete_steps() {
                    reported += 1;
                    if let Some(step) = trace.so_far(reported).and_then(|e| e.steps.last().cloned())
                    {
                        progress(RunEvent::Step(&step));
                    }
                }
            }
            if let Some(execution) = trace.execution() {
                if awaits.all_in(trace.label().is_some(), lesson.is_some(), model.is_some()) {
                    break execution;
                }
            }
            match self.mailbox.recv(Duration::from_millis(50))? {
                Some((0, bytes)) => {
                    if let Some(message) = crate::wire::accept::<Control>(&bytes, CONTROL) {
                        if let Some(e) = self.unasked(&message) {
                            return Err(e);
                        }
                    }
                }
                Some((i, bytes)) => {
                    let Some(envelope) = crate::wire::accept::<Envelope>(&bytes, &self.topics[i])
                    else {
                        continue;
                    };
                    if envelope.episode != episode {
                        continue;
                    }
                    take(
                        &mut trace,
                        &mut lesson,
                        &mut model,
                        self.ports[i - 1].0,
                        envelope,
                    )?;
                    last_progress = Instant::now();
                    if let Some(r) = recording.as_mut() {
                        r.update(&trace);
                    }
                }
                None => {}
            }
            if let Some(e) = self.casualty(Some(trace.complete_steps())) {
                return Err(e);
            }
            if last_progress.elapsed() > step_timeout {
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
                    None if teaching => {
                        let (port, kind) = match lesson {
                            None => (Port::Lesson, NodeKind::Teacher),
                            Some(_) => (Port::Model, NodeKind::Learner),
                        };
                        format!(
                            "node `{}` has not sent its {} for episode {episode}",
                            graph.node_of(kind).unwrap_or("?"),
                            port.name()
                        )
                    }
                    None => "every message is in".to_string(),
                };
                return Err(self.abort(CosimError::Protocol(format!(
                    "no message for {:.0} s: {waiting}; the run stopped",
                    step_timeout.as_secs_f64()
                ))));
            }
        };
        if let Some(mut r) = recording {
            r.update(&trace);
            r.finish()?;
        }
        Ok(Outcome {
            execution,
            label: trace.label(),
            lesson,
            model,
        })
    }

    /// Ends the run: every node is told to stop and given time to.
    pub(crate) fn finish(&mut self) -> Result<(), CosimError> {
        self.control.send(&Control::Stop)?;
        self.nodes.stop(Duration::from_secs(10));
        Ok(())
    }
}

/// What an episode waits for once its execution is complete. Each port is its own topic, and
/// a mailbox that polls its topics in turn (iceoryx2, zenoh) may hand over the learner's model
/// before the teacher's lesson the model was learned from: the episode is over only when both
/// are in.
#[derive(Clone, Copy, Debug)]
struct EpisodeAwaits {
    has_teacher: bool,
    teaching: bool,
}

impl EpisodeAwaits {
    fn all_in(self, labelled: bool, lesson: bool, model: bool) -> bool {
        (!self.has_teacher || labelled) && (!self.teaching || (lesson && model))
    }
}

#[cfg(test)]
mod tests {
    use super::EpisodeAwaits;

    #[test]
    fn a_teaching_episode_is_not_over_when_the_model_overtakes_the_lesson() {
        let teaching = EpisodeAwaits {
            has_teacher: true,
            teaching: true,
        };
        // Labelled, the model in, the lesson still on its way: the lesson must be awaited.
        assert!(!teaching.all_in(true, false, true));
        assert!(!teaching.all_in(true, true, false));
        assert!(!teaching.all_in(false, true, true));
        assert!(teaching.all_in(true, true, true));
    }

    #[test]
    fn a_run_without_teaching_waits_only_for_what_its_graph_has() {
        let labelled_run = EpisodeAwaits {
            has_teacher: true,
            teaching: false,
        };
        assert!(!labelled_run.all_in(false, false, false));
        assert!(labelled_run.all_in(true, false, false));
        let plain_run = EpisodeAwaits {
            has_teacher: false,
            teaching: false,
        };
        assert!(plain_run.all_in(false, false, false));
    }
}
