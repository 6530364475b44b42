//! What a plugin may touch: nothing, unless the run grants it.
//!
//! Every plugin instance gets WASI 0.2 (Rust's std needs it) with no preopened folders, no
//! network, no environment, no arguments, a frozen clock, randomness drawn from a seed and stdin
//! closed; its stderr is kept (bounded) so a panic message can be reported with the trap. Memory is capped per instance and
//! every call has a wall-clock deadline enforced by epoch interruption.

use std::path::PathBuf;
use std::time::Duration;
use wasmtime::ResourceLimiter;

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
    /// Whether its randomness (WASI `random`) is the host's entropy; otherwise it is drawn
    /// from [`Sandbox::random_seed`], so a run is reproducible from its seed.
    pub entropy: bool,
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
    /// The seed of the instance's randomness, unless [`Grants::entropy`].
    pub random_seed: u64,
}

impl Default for Sandbox {
    fn default() -> Self {
        Sandbox {
            memory_limit: 512 << 20,
            call_deadline: Duration::from_secs(30),
            grants: Grants::default(),
            random_seed: 0,
        }
    }
}

/// Most of a plugin's stderr kept for error messages.
pub(crate) const STDERR_CAPACITY: usize = 64 << 10;

/// Records whether the instance was refused memory, so a trap that follows can be reported as
/// exhaustion rather than as a bare `unreachable`.
pub(crate) struct Limiter {
    pub(crate) memory_limit: usize,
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
pub(crate) struct FrozenClock;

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
