//! What a plugin may touch: nothing, unless the run grants it.
//!
//! Every plugin instance gets WASI 0.2 (Rust's std needs it) with no preopened folders, no
//! network, no environment, no arguments, a frozen clock and stdin closed; its stderr is kept
//! (bounded) so a panic message can be reported with the trap. Memory is capped per instance and
//! every call has a wall-clock deadline enforced by epoch interruption.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use wasmtime::ResourceLimiter;
use wasmtime_wasi::p2::pipe::MemoryOutputPipe;
use wasmtime_wasi::sockets::SocketAddrUse;
use wasmtime_wasi::{FsPerms, ResourceTable, WasiCtx, WasiCtxBuilder, WasiCtxView, WasiView};

use crate::error::HostError;

/// A folder a plugin may see.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DirGrant {
    /// The folder on the host.
    pub host: PathBuf,
    /// Where the plugin sees it (for example `/data`).
    pub guest: String,
    /// Whether the plugin may write.
    pub writable: bool,
}

/// Which sockets a plugin may open.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NetworkGrant {
    /// None (the default).
    #[default]
    Denied,
    /// TCP to and from loopback addresses only.
    Loopback,
    /// TCP to and from any address.
    Any,
}

/// What a run grants a plugin beyond computing.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Grants {
    /// Folders it may see.
    pub dirs: Vec<DirGrant>,
    /// Sockets it may open.
    pub network: NetworkGrant,
    /// Whether it may read the real clocks (otherwise they are frozen at zero).
    pub clock: bool,
    /// Environment variables it may see.
    pub env: Vec<(String, String)>,
}

/// The limits and grants of one plugin instance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sandbox {
    /// Most linear memory the instance may have, in bytes.
    pub memory_limit: usize,
    /// Longest a single call (or instantiation) may run.
    pub call_deadline: Duration,
    /// What it may touch.
    pub grants: Grants,
}

impl Default for Sandbox {
    fn default() -> Self {
        Sandbox {
            memory_limit: 512 << 20,
            call_deadline: Duration::from_secs(30),
            grants: Grants::default(),
        }
    }
}

/// Most of a plugin's stderr kept for error messages.
const STDERR_CAPACITY: usize = 64 << 10;

/// Records whether the instance was refused memory, so a trap that follows can be reported as
/// exhaustion rather than as a bare `unreachable`.
pub(crate) struct Limiter {
    memory_limit: usize,
    pub(crate) refused: bool,
}

impl ResourceLimiter for Limiter {
    fn memory_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        let allowed = desired <= self.memory_limit;
        self.refused |= !allowed;
        Ok(allowed)
    }

    fn table_growing(
        &mut self,
        _current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        // Tables hold function references; a million is far beyond any honest plugin.
        Ok(desired <= 1_000_000)
    }
}

/// A clock stuck at zero, for plugins not granted the real one: their results cannot depend
/// on when they run.
struct FrozenClock;

impl wasmtime_wasi::HostWallClock for FrozenClock {
    fn resolution(&self) -> Duration {
        Duration::from_secs(1)
    }
    fn now(&self) -> Duration {
        Duration::ZERO
    }
}

impl wasmtime_wasi::HostMonotonicClock for FrozenClock {
    fn resolution(&self) -> u64 {
        1_000_000_000
    }
    fn now(&self) -> u64 {
        0
    }
}

/// The host-side state of one plugin instance.
pub struct HostState {
    pub(crate) plugin: String,
    wasi: WasiCtx,
    table: ResourceTable,
    pub(crate) limiter: Limiter,
    pub(crate) stderr: MemoryOutputPipe,
    pub(crate) combined: Option<Box<dyn crate::combined::CombinedModel>>,
    pub(crate) simulator: Option<Box<dyn crate::simulator::Simulate>>,
}

impl WasiView for HostState {
    fn ctx(&mut self) -> WasiCtxView<'_> {
        WasiCtxView {
            ctx: &mut self.wasi,
            table: &mut self.table,
        }
    }
}

impl HostState {
    /// A fresh state for one instance of `plugin` under `sandbox`.
    pub(crate) fn new(plugin: &str, sandbox: &Sandbox) -> Result<HostState, HostError> {
        let stderr = MemoryOutputPipe::new(STDERR_CAPACITY);
        let mut b = WasiCtxBuilder::new();
        b.stderr(stderr.clone());
        for (k, v) in &sandbox.grants.env {
            b.env(k, v);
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
            limiter: Limiter {
                memory_limit: sandbox.memory_limit,
                refused: false,
            },
            stderr,
            combined: None,
            simulator: None,
        })
    }

    /// The last lines the plugin wrote to stderr.
    pub(crate) fn stderr_tail(&self) -> String {
        let bytes = self.stderr.contents();
        let text = String::from_utf8_lossy(&bytes);
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        lines[lines.len().saturating_sub(5)..].join(" | ")
    }
}
