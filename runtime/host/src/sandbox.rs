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

/// Most core instances, memories and tables one plugin may create. Our components have one
/// memory and a handful of instances; a component of twelve memories was one attacker's way
/// past a limit counted per memory.
pub const MAX_INSTANCES: usize = 64;
/// Most linear memories per plugin instance (see [`MAX_INSTANCES`]).
pub const MAX_MEMORIES: usize = 4;
/// Most tables per plugin instance.
pub const MAX_TABLES: usize = 64;
/// Most table elements, over all of a plugin's tables (function references; a million is far
/// beyond any honest plugin).
pub const MAX_TABLE_ELEMENTS: usize = 1_000_000;

/// Holds a plugin to its limits, counted over every memory and table of all its core instances
/// (a component may have several), and records whether it was refused memory, so a trap that
/// follows can be reported as exhaustion rather than as a bare `unreachable`.
pub(crate) struct Limiter {
    pub(crate) memory_limit: usize,
    pub(crate) refused: bool,
    /// Bytes of linear memory over all the plugin's memories.
    pub(crate) memory_total: usize,
    /// Elements over all its tables.
    pub(crate) table_total: usize,
}

impl Limiter {
    /// A limiter for a plugin of at most `memory_limit` bytes of linear memory in all.
    pub(crate) fn new(memory_limit: usize) -> Limiter {
        Limiter {
            memory_limit,
            refused: false,
            memory_total: 0,
            table_total: 0,
        }
    }
}

impl ResourceLimiter for Limiter {
    fn memory_growing(
        &mut self,
        current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        let total = (self.memory_total - current.min(self.memory_total)).saturating_add(desired);
        let allowed = total <= self.memory_limit;
        self.refused |= !allowed;
        if allowed {
            self.memory_total = total;
        }
        Ok(allowed)
    }

    fn table_growing(
        &mut self,
        current: usize,
        desired: usize,
        _maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        let total = (self.table_total - current.min(self.table_total)).saturating_add(desired);
        let allowed = total <= MAX_TABLE_ELEMENTS;
        if allowed {
            self.table_total = total;
        }
        Ok(allowed)
    }

    fn instances(&self) -> usize {
        MAX_INSTANCES
    }

    fn memories(&self) -> usize {
        MAX_MEMORIES
    }

    fn tables(&self) -> usize {
        MAX_TABLES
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

#[cfg(test)]
mod tests {
    use super::*;
    use wasmtime::{Engine, Module, Store};

    /// A core module with one memory of `pages` 64 KiB pages.
    fn module_with_memory(pages: u64) -> Vec<u8> {
        let mut m = wasm_encoder::Module::new();
        let mut memories = wasm_encoder::MemorySection::new();
        memories.memory(wasm_encoder::MemoryType {
            minimum: pages,
            maximum: None,
            memory64: false,
            shared: false,
            page_size_log2: None,
        });
        m.section(&memories);
        m.finish()
    }

    #[test]
    fn memory_is_limited_over_all_of_a_plugins_instances_not_per_memory() {
        // Three instances of 200 MiB each, in one store, as a component's core instances are:
        // counted per memory each would pass a 512 MiB limit; counted together the third fails.
        let engine = Engine::default();
        let module = Module::new(&engine, module_with_memory(3200)).unwrap();
        let mut store = Store::new(&engine, Limiter::new(512 << 20));
        store.limiter(|l| l);
        for _ in 0..2 {
            wasmtime::Instance::new(&mut store, &module, &[]).unwrap();
        }
        assert!(wasmtime::Instance::new(&mut store, &module, &[]).is_err());
        assert!(store.data().refused);
        assert_eq!(store.data().memory_total, 2 * 3200 * 65536);
    }

    #[test]
    fn a_plugin_may_have_only_so_many_memories() {
        let engine = Engine::default();
        let module = Module::new(&engine, module_with_memory(1)).unwrap();
        let mut store = Store::new(&engine, Limiter::new(512 << 20));
        store.limiter(|l| l);
        for _ in 0..MAX_MEMORIES {
            wasmtime::Instance::new(&mut store, &module, &[]).unwrap();
        }
        let err = wasmtime::Instance::new(&mut store, &module, &[]).unwrap_err();
        assert!(format!("{err:#}").contains("memor"), "{err:#}");
    }
}
