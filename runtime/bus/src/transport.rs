//! Transports behind one interface: in-process channels, iceoryx2 shared memory (processes on
//! one host), zenoh (processes on any hosts).
//!
//! A [`Bus`] opens publishers and mailboxes on topics. Topics are namespaced by the run's id, so
//! runs on one host or one zenoh network do not see each other. Delivery is reliable and, per
//! publisher, in order on every transport; nodes rely on that for lockstep.

use crate::BusError;
use std::collections::HashMap;
use std::str::FromStr;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Which transport a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransportKind {
    /// Threads of one process.
    Inproc,
    /// Processes on one host, zero-copy shared memory.
    Iceoryx2,
    /// Processes on any hosts.
    Zenoh,
}

impl FromStr for TransportKind {
    type Err = BusError;
    fn from_str(s: &str) -> Result<Self, BusError> {
        match s {
            "inproc" => Ok(TransportKind::Inproc),
            "iceoryx2" => Ok(TransportKind::Iceoryx2),
            "zenoh" => Ok(TransportKind::Zenoh),
            other => Err(BusError::UnknownTransport(other.to_string())),
        }
    }
}

impl std::fmt::Display for TransportKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TransportKind::Inproc => "inproc",
            TransportKind::Iceoryx2 => "iceoryx2",
            TransportKind::Zenoh => "zenoh",
        })
    }
}

/// Sends on one topic.
pub trait Outlet {
    /// Publishes one message; blocks rather than drop it when a reader is behind.
    fn send(&mut self, bytes: &[u8]) -> Result<(), BusError>;
}

/// Receives from several topics in arrival order.
pub trait Mailbox {
    /// The next message and the index of its topic, or `None` after `timeout`.
    fn recv(&mut self, timeout: Duration) -> Result<Option<(usize, Vec<u8>)>, BusError>;
}

/// Opens ports on one transport.
pub trait Bus {
    /// A publisher on `topic`.
    fn publisher(&mut self, topic: &str) -> Result<Box<dyn Outlet>, BusError>;
    /// One mailbox reading all of `topics`.
    fn mailbox(&mut self, topics: &[String]) -> Result<Box<dyn Mailbox>, BusError>;
    /// Announces this process as node `name` of the run for as long as the returned guard
    /// lives, where the transport can tell others when it goes (zenoh: a liveliness token,
    /// withdrawn by the router when the process or its link dies). `None`: this transport has
    /// no such announcement; its coordinator watches its processes instead.
    fn announce(&mut self, name: &str) -> Result<Option<Presence>, BusError> {
        let _ = name;
        Ok(None)
    }
    /// Watches the nodes announced in this run: [`Departures::gone`] names each one that goes.
    /// `None` where the transport has no announcements.
    fn departures(&mut self) -> Result<Option<Departures>, BusError> {
        Ok(None)
    }
}

/// A node's announcement; dropping it withdraws it.
pub struct Presence {
    _token: Box<dyn std::any::Any + Send>,
}

/// The names of announced nodes that have gone, as they go.
pub struct Departures {
    rx: Receiver<String>,
    _watch: Box<dyn std::any::Any + Send>,
}

impl Departures {
    /// A node that has gone since the last call, if any (never blocks).
    pub fn gone(&mut self) -> Option<String> {
        self.rx.try_recv().ok()
    }
}

/// The key of node `name`'s announcement in a run.
pub fn presence_key(run: &str, name: &str) -> String {
    key(run, &format!("alive/{name}"))
}

/// The full key of a topic in a run.
pub fn key(run: &str, topic: &str) -> String {
    format!("enact/{run}/{topic}")
}

// ---------------------------------------------------------------------------------------------
// In-process

type Subscribers = HashMap<String, Vec<(usize, Sender<(usize, Vec<u8>)>)>>;

/// Channels between threads of one process. Clone it into each node's thread.
#[derive(Clone, Default)]
pub struct InprocBus {
    run: String,
    subscribers: Arc<Mutex<Subscribers>>,
}

impl InprocBus {
    /// A fresh hub for one run.
    pub fn new(run: &str) -> InprocBus {
        InprocBus {
            run: run.to_string(),
            subscribers: Arc::default(),
        }
    }
}

struct InprocOutlet {
    key: String,
    subscribers: Arc<Mutex<Subscribers>>,
}

impl Outlet for InprocOutlet {
    fn send(&mut self, bytes: &[u8]) -> Result<(), BusError> {
        let subs = self.subscribers.lock().unwrap_or_else(|p| p.into_inner());
        for (index, tx) in subs.get(&self.key).map_or(&[][..], Vec::as_slice) {
            // A reader that has gone away is not this publisher's failure.
            let _ = tx.send((*index, bytes.to_vec()));
        }
        Ok(())
    }
}

/// How often a mailbox looks for a message, yielding in between, before it sleeps (a channel
/// mailbox on its channel, an iceoryx2 one in short naps).
const SPIN_ROUNDS: u32 = 200;

/// How often an iceoryx2 mailbox polls its subscribers back to back before it starts yielding
/// (a few microseconds: a poll reads shared memory, no system call).
const BUSY_POLLS: u32 = 256;

struct ChannelMailbox {
    rx: Receiver<(usize, Vec<u8>)>,
    // Zenoh's subscribers stop delivering when dropped; the mailbox keeps them.
    _keep: Vec<Box<dyn std::any::Any + Send>>,
}

impl Mailbox for ChannelMailbox {
    fn recv(&mut self, timeout: Duration) -> Result<Option<(usize, Vec<u8>)>, BusError> {
        // A lockstep node's input usually comes within microseconds of asking: look a few
        // hundred times, yielding, before sleeping on the channel. Waking a sleeping thread
        // costs tens of microseconds on a virtual machine, once per message and hop.
        let start = Instant::now();
        for _ in 0..SPIN_ROUNDS {
            match self.rx.try_recv() {
                Ok(m) => return Ok(Some(m)),
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    return Err(BusError::Disconnected)
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            std::thread::yield_now();
        }
        match self
            .rx
            .recv_timeout(timeout.saturating_sub(start.elapsed()))
        {
            Ok(m) => Ok(Some(m)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(BusError::Disconnected),
        }
    }
}

impl Bus for InprocBus {
    fn publisher(&mut self, topic: &str) -> Result<Box<dyn Outlet>, BusError> {
        Ok(Box::new(InprocOutlet {
            key: key(&self.run, topic),
            subscribers: self.subscribers.clone(),
        }))
    }
    fn mailbox(&mut self, topics: &[String]) -> Result<Box<dyn Mailbox>, BusError> {
        let (tx, rx) = channel();
        let mut subs = self.subscribers.lock().unwrap_or_else(|p| p.into_inner());
        for (i, t) in topics.iter().enumerate() {
            subs.entry(key(&self.run, t))
                .or_default()
                .push((i, tx.clone()));
        }
        Ok(Box::new(ChannelMailbox {
            rx,
            _keep: Vec::new(),
        }))
    }
}

// ---------------------------------------------------------------------------------------------
// iceoryx2

/// Most processes on one topic (publisher and subscribers); a graph has at most a handful.
const ICEORYX_MAX_PORTS: usize = 16;
/// Messages a subscriber holds before its publisher waits; lockstep needs one or two.
const ICEORYX_BUFFER: usize = 32;
/// First slice size; larger messages grow the publisher's segment by powers of two.
const ICEORYX_INITIAL_SLICE: usize = 4096;

type IceService = iceoryx2::service::ipc::Service;

/// iceoryx2 publish/subscribe over shared memory: one iceoryx2 node per process.
pub struct Iceoryx2Bus {
    run: String,
    node: iceoryx2::node::Node<IceService>,
    // One open service per topic, kept for the life of the bus.
    services: HashMap<String, IcePortFactory>,
}

type IcePortFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<IceService, [u8], ()>;

impl Iceoryx2Bus {
    /// Opens this process's iceoryx2 node; with `cleanup`, first removes what crashed processes
    /// left behind. Only one process of a run cleans up, before the run's services exist: a
    /// cleaner racing another process's service creation would take the half-made service for
    /// a corrupted one and remove it.
    pub fn open(run: &str, name: &str, cleanup: bool) -> Result<Iceoryx2Bus, BusError> {
        use iceoryx2::prelude::*;
        set_log_level_from_env_or(LogLevel::Error);
        let err = |what: &str, e: &dyn std::fmt::Debug| BusError::iceoryx2(what, e);
        let node_name = NodeName::new(name).map_err(|e| err("node name", &e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .create::<IceService>()
            .map_err(|e| err("cannot create the node", &e))?;
        let cleaned = if cleanup {
            node.try_cleanup_dead_nodes()
        } else {
            iceoryx2::node::CleanupState {
                cleanups: 0,
                failed_cleanups: 0,
            }
        };
        if cleaned.cleanups > 0 || cleaned.failed_cleanups > 0 {
            tracing::info!(
                cleaned = cleaned.cleanups,
                failed = cleaned.failed_cleanups,
                "iceoryx2: removed the resources of dead processes"
            );
        }
        Ok(Iceoryx2Bus {
            run: run.to_string(),
            node,
            services: HashMap::new(),
        })
    }

    fn service(&mut self, topic: &str) -> Result<&IcePortFactory, BusError> {
        use iceoryx2::prelude::*;
        if self.services.contains_key(topic) {
            return Ok(&self.services[topic]);
        }
        let name = key(&self.run, topic);
        let service_name = ServiceName::new(&name)
            .map_err(|e| BusError::iceoryx2(format!("service `{name}`"), &e))?;
        let service = self
            .node
            .service_builder(&service_name)
            .publish_subscribe::<[u8]>()
            .enable_safe_overflow(false)
            .subscriber_max_buffer_size(ICEORYX_BUFFER)
            .max_publishers(ICEORYX_MAX_PORTS)
            .max_subscribers(ICEORYX_MAX_PORTS)
            .max_nodes(ICEORYX_MAX_PORTS * 2)
            .open_or_create()
            .map_err(|e| BusError::iceoryx2(format!("service `{name}`"), &e))?;
        Ok(self.services.entry(topic.to_string()).or_insert(service))
    }
}

struct IceOutlet {
    publisher: iceoryx2::port::publisher::Publisher<IceService, [u8], ()>,
    topic: String,
}

impl Outlet for IceOutlet {
    fn send(&mut self, bytes: &[u8]) -> Result<(), BusError> {
        let err = |e: &dyn std::fmt::Debug| {
            BusError::iceoryx2(format!("sending on `{}`", self.topic), &e)
        };
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| err(&e))?;
        let sample = sample.write_from_slice(bytes);
        let delivered = sample.send().map_err(|e| err(&e))?;
        tracing::trace!(topic = %self.topic, delivered, "iceoryx2 sent");
        Ok(())
    }
}

struct IceMailbox {
    subscribers: Vec<iceoryx2::port::subscriber::Subscriber<IceService, [u8], ()>>,
    topics: Vec<String>,
    next: usize,
}

impl Mailbox for IceMailbox {
    fn recv(&mut self, timeout: Duration) -> Result<Option<(usize, Vec<u8>)>, BusError> {
        // Polling with a backoff: a few hundred yields keep a step's latency in microseconds,
        // then short sleeps keep an idle node off the CPU.
        let start = Instant::now();
        let mut idle_rounds = 0u32;
        loop {
            let n = self.subscribers.len();
            for offset in 0..n {
                // Round-robin, so one busy topic cannot starve the others.
                let i = (self.next + offset) % n;
                let received = self.subscribers[i].receive().map_err(|e| {
                    BusError::iceoryx2(format!("receiving on `{}`", self.topics[i]), &e)
                })?;
                if let Some(sample) = received {
                    self.next = (i + 1) % n;
                    return Ok(Some((i, sample.payload().to_vec())));
                }
            }
            idle_rounds += 1;
            if idle_rounds < BUSY_POLLS {
                // A message from a peer on another core usually lands within a microsecond or
                // two: poll shared memory without a system call first.
                std::hint::spin_loop();
                continue;
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            if idle_rounds < BUSY_POLLS + SPIN_ROUNDS {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(if idle_rounds < BUSY_POLLS + 2000 {
                    20
                } else {
                    200
                }));
            }
        }
    }
}

impl Bus for Iceoryx2Bus {
    fn publisher(&mut self, topic: &str) -> Result<Box<dyn Outlet>, BusError> {
        use iceoryx2::prelude::*;
        let publisher = self
            .service(topic)?
            .publisher_builder()
            .initial_max_slice_len(ICEORYX_INITIAL_SLICE)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            // Data waits for a slow reader (lockstep cannot lose a message); control messages
            // repeat until answered, so a full control buffer may drop them.
            .backpressure_strategy(if topic == "control" {
                BackpressureStrategy::DiscardData
            } else {
                BackpressureStrategy::RetryUntilDelivered
            })
            .create()
            .map_err(|e| BusError::iceoryx2(format!("publisher on `{topic}`"), &e))?;
        Ok(Box::new(IceOutlet {
            publisher,
            topic: topic.to_string(),
        }))
    }
    fn mailbox(&mut self, topics: &[String]) -> Result<Box<dyn Mailbox>, BusError> {
        let mut subscribers = Vec::new();
        for t in topics {
            subscribers.push(
                self.service(t)?
                    .subscriber_builder()
                    .create()
                    .map_err(|e| BusError::iceoryx2(format!("subscriber on `{t}`"), &e))?,
            );
        }
        Ok(Box::new(IceMailbox {
            subscribers,
            topics: topics.to_vec(),
            next: 0,
        }))
    }
}

// ---------------------------------------------------------------------------------------------
// zenoh

/// How a process joins a zenoh network. The defaults suit a closed network: no multicast
/// scouting, explicit endpoints only, listening on loopback.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ZenohSettings {
    /// `router` for the process others join (a run's coordinator), `client` for joiners.
    pub router: bool,
    /// A joiner in zenoh's `peer` mode: it learns the other peers from the router (gossip) and
    /// links to each directly, so a message between two peers crosses one link instead of two
    /// through the router. It listens on `listen` (a free loopback port when empty), which
    /// the other peers must be able to reach.
    pub peer: bool,
    /// Endpoints to listen on (`tcp/127.0.0.1:7447`).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// This process's credentials (user, password).
    pub credentials: Option<(String, String)>,
    /// A router's accepted credentials: a file of `user:password` lines.
    pub dictionary: Option<std::path::PathBuf>,
    /// Turn multicast scouting on (off by default: a closed network names its endpoints).
    pub multicast_scouting: bool,
    /// TLS on `tls/HOST:PORT` endpoints: the certificates this process trusts and shows.
    pub tls: Option<Tls>,
}

/// The files of zenoh's TLS transport (PEM). A client needs the authority that signed the
/// router's certificate; a router (the run's or the experiment's coordinator) also its own
/// certificate and private key. Clients check the router's name against its certificate.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tls {
    /// The certificate authority whose certificates are trusted.
    pub ca: std::path::PathBuf,
    /// A router's certificate (signed by `ca`).
    pub certificate: Option<std::path::PathBuf>,
    /// A router's private key.
    pub key: Option<std::path::PathBuf>,
}

impl Tls {
    /// zenoh's `transport.link.tls` table.
    fn config(&self) -> serde_json::Value {
        let path = |p: &std::path::Path| serde_json::Value::from(p.display().to_string());
        let mut tls = serde_json::Map::new();
        tls.insert("root_ca_certificate".into(), path(&self.ca));
        if let Some(c) = &self.certificate {
            tls.insert("listen_certificate".into(), path(c));
        }
        if let Some(k) = &self.key {
            tls.insert("listen_private_key".into(), path(k));
        }
        serde_json::Value::Object(tls)
    }
}

/// zenoh's thread layout for a co-simulation process, unless `ZENOH_RUNTIME` names another:
/// reading the links, accepting and the session's own tasks on one worker thread, writing the
/// links on a second. zenoh's default is six threads in five runtimes, and a lockstep hop woke
/// two or three of them on each side; so laid out, a round trip between two nodes (peers, 32 B,
/// loopback, release build) measured 64–98 µs against 116–134 µs (README, "Co-simulation"). The
/// writer keeps a thread of its own: a task that forwards a message waits, blocking its thread,
/// until the writer has room, so on one shared thread a flood of messages stalled the router
/// until zenoh closed the link, and a refused client never finished opening its session.
pub const ZENOH_THREADS: &str = "(app: (worker_threads: 1), rx: (handover: app), \
     acc: (handover: app), net: (handover: app))";

/// Asks zenoh for [`ZENOH_THREADS`] unless the environment already names a layout in
/// `ZENOH_RUNTIME` (the user's choice stands). zenoh reads that variable once, when it starts its
/// first task, so this must run first thing in `main`, before any other thread exists: setting
/// the environment races with threads that read it.
pub fn prefer_two_zenoh_threads() {
    if std::env::var_os("ZENOH_RUNTIME").is_none() {
        std::env::set_var("ZENOH_RUNTIME", ZENOH_THREADS);
    }
}

/// One runtime's settings in `ZENOH_RUNTIME`, as zenoh-runtime 1.10.2 reads them.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RuntimeParam {
    worker_threads: Option<usize>,
    max_blocking_threads: Option<usize>,
    #[allow(dead_code)] // Read for its validity only.
    handover: Option<RuntimeName>,
}

/// A runtime's name in `ZENOH_RUNTIME`.
#[derive(serde::Deserialize)]
#[serde(rename_all = "lowercase")]
enum RuntimeName {
    App,
    Acc,
    Tx,
    Rx,
    Net,
}

/// `ZENOH_RUNTIME` as zenoh-runtime 1.10.2 parses it (the name is its struct's: RON checks a
/// struct's name where the text gives one).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct AbstractRuntimeParam {
    app: Option<RuntimeParam>,
    acc: Option<RuntimeParam>,
    tx: Option<RuntimeParam>,
    rx: Option<RuntimeParam>,
    net: Option<RuntimeParam>,
}

/// A `ZENOH_RUNTIME` value checked as zenoh-runtime parses it (RON, every runtime and setting
/// optional, no other key) and as tokio needs it (at least one thread of each kind). zenoh
/// panics at its first task on a value it cannot use; a session is not opened on one, and the
/// error says why.
pub fn check_zenoh_runtime(layout: &str) -> Result<(), BusError> {
    let parsed: AbstractRuntimeParam = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(layout)
        .map_err(|e| BusError::ZenohRuntime(e.to_string()))?;
    let runtimes = [parsed.app, parsed.acc, parsed.tx, parsed.rx, parsed.net];
    if runtimes
        .iter()
        .flatten()
        .any(|p| p.worker_threads == Some(0) || p.max_blocking_threads == Some(0))
    {
        return Err(BusError::ZenohRuntime("a runtime with no threads".into()));
    }
    Ok(())
}

#[cfg(test)]
mod zenoh_runtime_tests {
    use super::{check_zenoh_runtime, ZENOH_THREADS};

    #[test]
    fn enact_s_layout_and_zenoh_s_documented_examples_pass() {
        for layout in [
            ZENOH_THREADS,
            "()",
            "(rx: (worker_threads: 2))",
            "(rx: (handover: app), acc: (handover: app), app: (worker_threads: 2), \
             tx: (max_blocking_threads: 1))",
            "AbstractRuntimeParam(net: (worker_threads: 3, handover: app))",
        ] {
            assert!(check_zenoh_runtime(layout).is_ok(), "{layout}");
        }
    }

    #[test]
    fn layouts_zenoh_would_panic_on_are_refused_with_a_reason() {
        for (layout, reason) in [
            ("garbage(", "garbage"),
            ("(rx: (threads: 2))", "threads"),
            ("(gpu: (worker_threads: 1))", "gpu"),
            ("(rx: (handover: disk))", "disk"),
            ("(app: (worker_threads: 0))", "no threads"),
            ("(rx: (worker_threads: -1))", "1:24"),
        ] {
            let e = check_zenoh_runtime(layout).expect_err(layout);
            let crate::BusError::ZenohRuntime(detail) = &e else {
                panic!("{layout}: {e}")
            };
            assert!(detail.contains(reason), "{layout}: {detail}");
            assert!(e.to_string().starts_with("ZENOH_RUNTIME is not"), "{e}");
        }
    }
}

impl ZenohSettings {
    /// The zenoh configuration.
    pub fn config(&self) -> Result<zenoh::Config, BusError> {
        let mut auth = serde_json::Map::new();
        if let Some((user, password)) = &self.credentials {
            auth.insert("user".into(), user.clone().into());
            auth.insert("password".into(), password.clone().into());
        }
        if let Some(d) = &self.dictionary {
            auth.insert("dictionary_file".into(), d.display().to_string().into());
        }
        let mode = match (self.router, self.peer) {
            (true, _) => "router",
            (false, true) => "peer",
            (false, false) => "client",
        };
        let listen = if self.peer && self.listen.is_empty() {
            vec!["tcp/127.0.0.1:0".to_string()]
        } else {
            self.listen.clone()
        };
        let mut config = serde_json::json!({
            "mode": mode,
            "listen": { "endpoints": listen },
            "connect": { "endpoints": self.connect },
            "scouting": {
                "multicast": { "enabled": self.multicast_scouting },
                // The router tells peers about each other (clients take no part in gossip).
                "gossip": { "enabled": self.router || self.peer },
            },
            "transport": { "auth": { "usrpwd": auth } },
            // No admin space and no plugins: this process exposes nothing but its topics.
            "adminspace": { "enabled": false },
        });
        if let Some(tls) = &self.tls {
            config["transport"]["link"] = serde_json::json!({ "tls": tls.config() });
        }
        zenoh::Config::from_json5(&config.to_string()).map_err(BusError::zenoh("configuration"))
    }

    /// Opens a session. A client that cannot reach or authenticate with its router fails here.
    pub fn open(&self) -> Result<zenoh::Session, BusError> {
        use zenoh::Wait;
        let what = if self.connect.is_empty() {
            "cannot open a session".to_string()
        } else {
            format!("cannot open a session to {}", self.connect.join(", "))
        };
        // A port already taken is said in one line, not in zenoh's words.
        for endpoint in &self.listen {
            let Some(address) = endpoint
                .strip_prefix("tcp/")
                .or_else(|| endpoint.strip_prefix("tls/"))
            else {
                continue;
            };
            if let Err(e) = std::net::TcpListener::bind(address) {
                if e.kind() == std::io::ErrorKind::AddrInUse {
                    return Err(BusError::PortInUse(endpoint.clone()));
                }
            }
        }
        if let Some(layout) = std::env::var_os("ZENOH_RUNTIME") {
            check_zenoh_runtime(&layout.to_string_lossy())?;
        }
        zenoh::open(self.config()?).wait().map_err(|e| {
            // zenoh says "Unable to connect" both when nothing listens and when the router
            // refuses the peer; a plain TCP connect tells the two apart.
            let listening: Vec<&String> = self
                .connect
                .iter()
                .filter(|endpoint| {
                    endpoint
                        .strip_prefix("tcp/")
                        .or_else(|| endpoint.strip_prefix("tls/"))
                        .and_then(|a| std::net::ToSocketAddrs::to_socket_addrs(a).ok())
                        .and_then(|mut addrs| addrs.next())
                        .is_some_and(|addr| {
                            std::net::TcpStream::connect_timeout(
                                &addr,
                                std::time::Duration::from_secs(2),
                            )
                            .is_ok()
                        })
                })
                .collect();
            match (listening.first(), &self.credentials) {
                (Some(endpoint), _) if endpoint.starts_with("tls/") => BusError::Refused(format!(
                    "{endpoint} refused this peer: the TLS handshake or the credentials failed \
                     (--tls-ca must name the authority that signed the coordinator's \
                     certificate, whose names must include the host connected to) ({e})"
                )),
                (Some(endpoint), Some((user, _))) => BusError::Refused(format!(
                    "{endpoint} refused this peer: it does not accept user `{user}` with this \
                     password ({e})"
                )),
                (Some(endpoint), None) => BusError::Refused(format!(
                    "{endpoint} refused this peer: it asks for credentials (give --user, and the \
                     password in ENACT_ZENOH_PASSWORD), or it speaks TLS (connect to tls/... \
                     with --tls-ca) ({e})"
                )),
                (None, _) => BusError::zenoh(what)(e),
            }
        })
    }
}

/// zenoh publish/subscribe over one session.
pub struct ZenohBus {
    run: String,
    session: zenoh::Session,
}

impl ZenohBus {
    /// Waits, at most `limit`, until a peer's session is linked directly to `others` other
    /// peers, so that its messages do not change route once a run has started; whether it is.
    pub fn await_peer_links(session: &zenoh::Session, others: usize, limit: Duration) -> bool {
        use zenoh::Wait;
        let start = Instant::now();
        loop {
            let linked = session.info().peers_zid().wait().count();
            if linked >= others {
                return true;
            }
            if start.elapsed() >= limit {
                tracing::warn!(
                    linked,
                    others,
                    "not linked to every other peer of the run; the rest goes through the router"
                );
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// A bus over an open session.
    pub fn new(run: &str, session: zenoh::Session) -> ZenohBus {
        ZenohBus {
            run: run.to_string(),
            session,
        }
    }
}

struct ZenohOutlet {
    publisher: zenoh::pubsub::Publisher<'static>,
    topic: String,
}

impl Outlet for ZenohOutlet {
    fn send(&mut self, bytes: &[u8]) -> Result<(), BusError> {
        use zenoh::Wait;
        self.publisher
            .put(bytes.to_vec())
            .wait()
            .map_err(BusError::zenoh(format!("sending on `{}`", self.topic)))
    }
}

impl Bus for ZenohBus {
    fn publisher(&mut self, topic: &str) -> Result<Box<dyn Outlet>, BusError> {
        use zenoh::Wait;
        let publisher = self
            .session
            .declare_publisher(key(&self.run, topic))
            // Lockstep cannot lose a message: wait for room rather than drop.
            .congestion_control(zenoh::qos::CongestionControl::Block)
            // One message per step: send it now, do not batch.
            .express(true)
            // Every message is JSON (`message.rs`); say so to other zenoh clients.
            .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
            .wait()
            .map_err(BusError::zenoh(format!("publisher on `{topic}`")))?;
        Ok(Box::new(ZenohOutlet {
            publisher,
            topic: topic.to_string(),
        }))
    }
    fn mailbox(&mut self, topics: &[String]) -> Result<Box<dyn Mailbox>, BusError> {
        use zenoh::Wait;
        let (tx, rx) = channel();
        let mut keep: Vec<Box<dyn std::any::Any + Send>> = Vec::new();
        for (i, t) in topics.iter().enumerate() {
            let tx = tx.clone();
            let subscriber = self
                .session
                .declare_subscriber(key(&self.run, t))
                .callback(move |sample| {
                    let _ = tx.send((i, sample.payload().to_bytes().to_vec()));
                })
                .wait()
                .map_err(BusError::zenoh(format!("subscriber on `{t}`")))?;
            keep.push(Box::new(subscriber));
        }
        Ok(Box::new(ChannelMailbox { rx, _keep: keep }))
    }
    fn announce(&mut self, name: &str) -> Result<Option<Presence>, BusError> {
        use zenoh::Wait;
        let token = self
            .session
            .liveliness()
            .declare_token(presence_key(&self.run, name))
            .wait()
            .map_err(BusError::zenoh(format!("announcing node `{name}`")))?;
        Ok(Some(Presence {
            _token: Box::new(token),
        }))
    }
    fn departures(&mut self) -> Result<Option<Departures>, BusError> {
        use zenoh::Wait;
        let (tx, rx) = channel();
        let prefix = presence_key(&self.run, "");
        let watch = self
            .session
            .liveliness()
            .declare_subscriber(presence_key(&self.run, "*"))
            .callback(move |sample| {
                if sample.kind() == zenoh::sample::SampleKind::Delete {
                    let key = sample.key_expr().as_str();
                    let name = key.strip_prefix(&prefix).unwrap_or(key);
                    let _ = tx.send(name.to_string());
                }
            })
            .wait()
            .map_err(BusError::zenoh("watching the nodes' announcements"))?;
        Ok(Some(Departures {
            rx,
            _watch: Box::new(watch),
        }))
    }
}

/// A run id held for the life of a run on this host: two runs under one id would read each
/// other's messages (iceoryx2's services are named after it), so the second is refused, naming
/// the first. An advisory lock on a file in the temporary folder, released by the system when
/// the process ends, however it ends.
pub struct RunLock {
    _file: std::fs::File,
}

impl RunLock {
    /// Holds `run_id`, or says which process holds it.
    pub fn acquire(run_id: &str) -> Result<RunLock, BusError> {
        use std::io::{Read, Seek, Write};
        let dir = std::env::temp_dir().join("enact-runs");
        let name: String = run_id
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let path = dir.join(format!("{name}.lock"));
        let failed = |source: std::io::Error| BusError::RunLock {
            run: run_id.to_string(),
            path: path.display().to_string(),
            source,
        };
        std::fs::create_dir_all(&dir).map_err(failed)?;
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(failed)?;
        match file.try_lock() {
            Ok(()) => {
                file.set_len(0)
                    .and_then(|_| file.rewind())
                    .and_then(|_| write!(file, "{}", std::process::id()))
                    .map_err(failed)?;
                Ok(RunLock { _file: file })
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.take(64).read_to_string(&mut holder);
                Err(BusError::RunLive {
                    run: run_id.to_string(),
                    holder: crate::printable_pid(&holder),
                })
            }
            Err(std::fs::TryLockError::Error(e)) => Err(failed(e)),
        }
    }
}

/// A fresh run id: unique on this host, and short enough for shared-memory names.
pub fn fresh_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!("r{}x{:x}", std::process::id(), nanos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every subscriber of a topic gets every message, whichever port was created first.
    fn fan_out(make: &mut dyn FnMut(&str) -> Box<dyn Bus>) {
        let mut a = make("a");
        let mut b = make("b");
        let mut c = make("c");
        let mut early = a.mailbox(&["x".to_string(), "t".to_string()]).unwrap();
        let mut publisher = c.publisher("t").unwrap();
        let mut late = b.mailbox(&["y".to_string(), "t".to_string()]).unwrap();
        for i in 0..3u8 {
            publisher.send(&[i; 5]).unwrap();
        }
        for mailbox in [&mut early, &mut late] {
            for i in 0..3u8 {
                let got = mailbox.recv(Duration::from_secs(5)).unwrap();
                assert_eq!(got, Some((1, vec![i; 5])));
            }
        }
    }

    #[test]
    fn inproc_fans_out() {
        let hub = InprocBus::new("t1");
        fan_out(&mut |_| Box::new(hub.clone()));
    }

    #[test]
    fn iceoryx2_fans_out() {
        let run = fresh_run_id();
        fan_out(&mut |n| Box::new(Iceoryx2Bus::open(&run, &format!("{run}{n}"), false).unwrap()));
    }
}
