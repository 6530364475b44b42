//! The state of one plugin instance's store, and the host imports it serves: WASI under the
//! sandbox's grants, the `combined-model` a planner searches and the `simulator` a policy
//! learner rolls out in. The sandbox ([`crate::sandbox`]) says what is allowed; the traits in
//! [`crate::combined`] and [`crate::simulator`] say what a run provides; this module joins them.

use crate::bindings::enact::plugin::combined_model::{self, Node, Transition};
use crate::bindings::enact::plugin::simulator::{self, Moment};
use crate::combined::CombinedModel;
use crate::error::HostError;
use crate::sandbox::{FrozenClock, Limiter, NetworkGrant, Sandbox, STDERR_CAPACITY};
use crate::simulator::Simulate;
use std::net::SocketAddr;
use wasmtime_wasi::sockets::SocketAddrUse;
use wasmtime_wasi::{FsPerms, ResourceTable, WasiCtx, WasiCtxBuilder, WasiCtxView, WasiView};

/// The host-side state of one plugin instance.
pub struct HostState {
    pub(crate) plugin: String,
    wasi: WasiCtx,
    table: ResourceTable,
    pub(crate) limiter: Limiter,
    pub(crate) stderr: StderrTail,
    pub(crate) combined: Option<Box<dyn CombinedModel>>,
    pub(crate) simulator: Option<Box<dyn Simulate>>,
    /// When the call in progress must end (wall-clock time); see [`crate::instance`].
    pub(crate) deadline: std::time::Instant,
    /// Whether the plugin may read the real clocks (and so really sleep, until its deadline).
    pub(crate) clock_granted: bool,
}

impl WasiView for HostState {
    fn ctx(&mut self) -> WasiCtxView<'_> {
        WasiCtxView {
            ctx: &mut self.wasi,
            table: &mut self.table,
        }
    }
}

/// Keeps the `insecure` WASI generator's draws apart from the `random` one's.
const INSECURE_SALT: u64 = 0x1A5E_C0DE;

impl HostState {
    /// A fresh state for one instance of `plugin` under `sandbox`.
    pub(crate) fn new(plugin: &str, sandbox: &Sandbox) -> Result<HostState, HostError> {
        let stderr = StderrTail::default();
        let mut b = WasiCtxBuilder::new();
        b.stderr(stderr.clone());
        for (k, v) in &sandbox.grants.env {
            b.env(k, v);
        }
        if !sandbox.grants.entropy {
            use rand::SeedableRng;
            let seed = sandbox.random_seed;
            b.secure_random(rand::rngs::StdRng::seed_from_u64(seed))
                .insecure_random(rand::rngs::StdRng::seed_from_u64(seed ^ INSECURE_SALT))
                .insecure_random_seed(u128::from(seed) << 64 | u128::from(seed ^ INSECURE_SALT));
        }
        if !sandbox.grants.clock {
            b.wall_clock(FrozenClock).monotonic_clock(FrozenClock);
        }
        for d in &sandbox.grants.dirs {
            let perms = if d.writable {
                FsPerms::ReadWrite
            } else {
                FsPerms::ReadOnly
            };
            b.preopened_dir(&d.host, &d.guest, perms)
                .map_err(|e| HostError::Grant {
                    plugin: plugin.to_string(),
                    what: format!("folder {}", d.host.display()),
                    reason: e.to_string(),
                })?;
        }
        match sandbox.grants.network {
            NetworkGrant::Denied => {}
            NetworkGrant::Loopback => {
                b.allow_tcp(true)
                    .socket_addr_check(|addr: SocketAddr, usage| {
                        // A connect binds implicitly to the wildcard address first; the peer is
                        // checked separately and must be loopback.
                        let implicit_bind =
                            matches!(usage, SocketAddrUse::TcpBind) && addr.ip().is_unspecified();
                        Box::pin(async move { implicit_bind || addr.ip().is_loopback() })
                    });
            }
            NetworkGrant::Any => {
                b.allow_tcp(true).inherit_network();
            }
        }
        Ok(HostState {
            plugin: plugin.to_string(),
            wasi: b.build(),
            table: ResourceTable::new(),
            limiter: Limiter::new(sandbox.memory_limit),
            stderr,
            combined: None,
            simulator: None,
            deadline: crate::instance::deadline_after(sandbox.call_deadline),
            clock_granted: sandbox.grants.clock,
        })
    }

    /// The last lines the plugin wrote to stderr.
    pub(crate) fn stderr_tail(&self) -> String {
        let bytes = self.stderr.contents();
        let text = String::from_utf8_lossy(&bytes);
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        crate::text::printable(&lines[lines.len().saturating_sub(5)..].join(" | ")).into_owned()
    }
}

fn missing() -> wasmtime::Error {
    wasmtime::Error::msg("this run provides no combined model to plan in")
}

impl HostState {
    fn combined(&mut self) -> wasmtime::Result<&mut Box<dyn CombinedModel>> {
        self.combined.as_mut().ok_or_else(missing)
    }
}

impl combined_model::Host for HostState {
    fn root(&mut self) -> wasmtime::Result<Node> {
        Ok(self.combined()?.root())
    }
    fn action_count(&mut self) -> wasmtime::Result<u32> {
        Ok(self.combined()?.action_count())
    }
    fn step(&mut self, origin: Node, action: u32, seed: u64) -> wasmtime::Result<Transition> {
        self.combined()?
            .step(origin, action, seed)
            .map_err(wasmtime::Error::msg)
    }
    fn heuristic(&mut self, target: Node) -> wasmtime::Result<Option<u32>> {
        self.combined()?
            .heuristic(target)
            .map_err(wasmtime::Error::msg)
    }
    fn fingerprint(&mut self, target: Node) -> wasmtime::Result<u64> {
        self.combined()?
            .fingerprint(target)
            .map_err(wasmtime::Error::msg)
    }
    fn release(&mut self, nodes: Vec<Node>) -> wasmtime::Result<()> {
        self.combined()?.release(nodes);
        Ok(())
    }
}

impl HostState {
    fn simulator(&mut self) -> wasmtime::Result<&mut Box<dyn Simulate>> {
        self.simulator
            .as_mut()
            .ok_or_else(|| wasmtime::Error::msg("this run provides no simulator"))
    }
}

impl simulator::Host for HostState {
    fn action_count(&mut self, task: u32) -> wasmtime::Result<u32> {
        self.simulator()?
            .action_count(task)
            .map_err(wasmtime::Error::msg)
    }
    fn idle_action(&mut self, task: u32) -> wasmtime::Result<u32> {
        self.simulator()?
            .idle_action(task)
            .map_err(wasmtime::Error::msg)
    }
    fn reset(&mut self, task: u32, seed: u64) -> wasmtime::Result<Moment> {
        self.simulator()?
            .reset(task, seed)
            .map_err(wasmtime::Error::msg)
    }
    fn step(&mut self, origin: Moment, action: u32, seed: u64) -> wasmtime::Result<Moment> {
        self.simulator()?
            .step(origin, action, seed)
            .map_err(wasmtime::Error::msg)
    }
    fn relations(&mut self, at: Moment) -> wasmtime::Result<Vec<u32>> {
        self.simulator()?
            .relations(at)
            .map_err(wasmtime::Error::msg)
    }
    fn fingerprint(&mut self, at: Moment) -> wasmtime::Result<u64> {
        self.simulator()?
            .fingerprint(at)
            .map_err(wasmtime::Error::msg)
    }
    fn release(&mut self, moments: Vec<Moment>) -> wasmtime::Result<()> {
        self.simulator()?.release(moments);
        Ok(())
    }
}

/// A plugin's stderr: the last [`STDERR_CAPACITY`] bytes, however much it writes. A plugin that
/// writes more is never stopped for it (a full pipe would trap it); the oldest bytes go.
#[derive(Clone, Default)]
pub(crate) struct StderrTail(std::sync::Arc<std::sync::Mutex<std::collections::VecDeque<u8>>>);

impl StderrTail {
    fn push(&self, bytes: &[u8]) {
        let mut kept = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let skip = bytes.len().saturating_sub(STDERR_CAPACITY);
        kept.extend(&bytes[skip..]);
        let excess = kept.len().saturating_sub(STDERR_CAPACITY);
        kept.drain(..excess);
    }

    /// What is kept, oldest first.
    pub(crate) fn contents(&self) -> Vec<u8> {
        let kept = self.0.lock().unwrap_or_else(|p| p.into_inner());
        kept.iter().copied().collect()
    }
}

impl wasmtime_wasi::cli::IsTerminal for StderrTail {
    fn is_terminal(&self) -> bool {
        false
    }
}

impl wasmtime_wasi::cli::StdoutStream for StderrTail {
    fn p2_stream(&self) -> Box<dyn wasmtime_wasi::p2::OutputStream> {
        Box::new(self.clone())
    }
    fn async_stream(&self) -> Box<dyn tokio::io::AsyncWrite + Send + Sync> {
        Box::new(self.clone())
    }
}

#[async_trait::async_trait]
impl wasmtime_wasi::p2::Pollable for StderrTail {
    async fn ready(&mut self) {}
}

impl wasmtime_wasi::p2::OutputStream for StderrTail {
    fn write(&mut self, bytes: bytes::Bytes) -> wasmtime_wasi::p2::StreamResult<()> {
        self.push(&bytes);
        Ok(())
    }
    fn flush(&mut self) -> wasmtime_wasi::p2::StreamResult<()> {
        Ok(())
    }
    fn check_write(&mut self) -> wasmtime_wasi::p2::StreamResult<usize> {
        // Always room: whatever is written, the tail is kept.
        Ok(STDERR_CAPACITY)
    }
}

impl tokio::io::AsyncWrite for StderrTail {
    fn poll_write(
        self: std::pin::Pin<&mut Self>,
        _: &mut std::task::Context<'_>,
        buf: &[u8],
    ) -> std::task::Poll<std::io::Result<usize>> {
        self.push(buf);
        std::task::Poll::Ready(Ok(buf.len()))
    }
    fn poll_flush(
        self: std::pin::Pin<&mut Self>,
        _: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::task::Poll::Ready(Ok(()))
    }
    fn poll_shutdown(
        self: std::pin::Pin<&mut Self>,
        _: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::task::Poll::Ready(Ok(()))
    }
}
