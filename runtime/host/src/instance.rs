//! The engine, loaded components, and sandboxed instances with guarded calls.

use crate::bindings::enact::plugin::types::PluginError;
use crate::bindings::enact::plugin::{combined_model, log, simulator};
use crate::bindings::exports::enact::plugin::{
    fluent_extractor, planner, policy_learner, verb_learner, world_model,
};
use crate::cache::{content_hash, ContentHash, DiskCache, Origin};
use crate::error::HostError;
use crate::host_state::HostState;
use crate::kind::Kind;
use crate::sandbox::Sandbox;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use wasmtime::component::{Component, HasSelf, Instance as WasmInstance, InstancePre, Linker};
use wasmtime::{Config, Engine, Store, Trap};

/// How often the epoch advances. At every tick a running plugin's store compares the wall clock
/// with its call's deadline ([`HostState::deadline`]), so a deadline holds in real time however
/// late the ticking thread is scheduled on a loaded machine.
const TICK: Duration = Duration::from_millis(2);

/// The instant `d` from now (a century from now for a deadline too large to represent).
pub(crate) fn deadline_after(d: Duration) -> std::time::Instant {
    let now = std::time::Instant::now();
    now.checked_add(d)
        .or_else(|| now.checked_add(Duration::from_secs(100 * 365 * 24 * 3600)))
        .unwrap_or(now)
}

/// Arms a store for one call: its wall-clock deadline, checked at the next tick.
fn arm(store: &mut Store<HostState>, deadline: Duration) {
    store.data_mut().deadline = deadline_after(deadline);
    store.set_epoch_deadline(1);
}

/// The thread that advances the engine's epoch. Deadlines fire only while it runs, so the
/// runtime, every component it loaded and every instance made from them share it: it stops
/// when the last of them is gone, never while an instance can still be called.
struct EpochTicker {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl EpochTicker {
    fn start(engine: &Engine) -> Result<Arc<EpochTicker>, HostError> {
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (engine, stop) = (engine.clone(), stop.clone());
            std::thread::Builder::new()
                .name("enact-epoch".into())
                .spawn(move || {
                    while !stop.load(Ordering::Relaxed) {
                        std::thread::sleep(TICK);
                        engine.increment_epoch();
                    }
                })
                .map_err(engine_error)?
        };
        Ok(Arc::new(EpochTicker {
            stop,
            thread: Some(thread),
        }))
    }
}

impl Drop for EpochTicker {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The wasm engine, the host's imports, and the clock that enforces deadlines. Components
/// loaded from it, and their instances, keep that clock running after the runtime is dropped.
pub struct Runtime {
    /// Where the plugins a user brings run: their code checks its call's deadline.
    plugins: Backend,
    /// Where the built-in components run: their code has no deadline checks (see
    /// [`Runtime::load_builtin`]).
    builtins: Backend,
    /// Compiled components by engine (built-in or not) and content hash: compiling is the slow
    /// part of loading, and one engine's code cannot run on the other.
    compiled: std::sync::Mutex<std::collections::HashMap<(bool, ContentHash), (Component, Origin)>>,
    /// Compiled components on disk, shared by every process of this user.
    disk: Option<DiskCache>,
    ticker: Arc<EpochTicker>,
}

/// The WASI monotonic-clock version `wasmtime-wasi` links (components importing any 0.2.x
/// reach it by semver).
const MONOTONIC_CLOCK: &str = "wasi:clocks/monotonic-clock@0.2.12";

/// Replaces WASI's timers so that no sleep outlives its call's deadline. A sleep waits in host
/// code, where epoch interruption cannot reach: without this, a plugin sleeping an hour in
/// `init` held every command for an hour. Without the clock grant time is frozen, so a sleep
/// ends at once (a loop of sleeps is then a loop, and the deadline stops it); with the grant it
/// ends at the latest at the deadline, where the next tick stops the plugin.
fn bounded_timers(linker: &mut Linker<HostState>) -> wasmtime::Result<()> {
    use wasmtime::component::Resource;
    use wasmtime_wasi::clocks::WasiClocksView as _;
    use wasmtime_wasi::p2::bindings::clocks::monotonic_clock::Host as _;
    use wasmtime_wasi::p2::DynPollable;
    fn bounded(state: &HostState, nanos: u64) -> u64 {
        if !state.clock_granted {
            return 0;
        }
        let left = state
            .deadline
            .saturating_duration_since(std::time::Instant::now());
        nanos.min(u64::try_from(left.as_nanos()).unwrap_or(u64::MAX))
    }
    linker.allow_shadowing(true);
    let mut clock = linker.instance(MONOTONIC_CLOCK)?;
    clock.func_wrap(
        "subscribe-duration",
        |mut store: wasmtime::StoreContextMut<'_, HostState>,
         (nanos,): (u64,)|
         -> wasmtime::Result<(Resource<DynPollable>,)> {
            let nanos = bounded(store.data(), nanos);
            Ok((store.data_mut().clocks().subscribe_duration(nanos)?,))
        },
    )?;
    clock.func_wrap(
        "subscribe-instant",
        |mut store: wasmtime::StoreContextMut<'_, HostState>,
         (when,): (u64,)|
         -> wasmtime::Result<(Resource<DynPollable>,)> {
            let now = store.data_mut().clocks().now()?;
            let nanos = bounded(store.data(), when.saturating_sub(now));
            Ok((store.data_mut().clocks().subscribe_duration(nanos)?,))
        },
    )?;
    linker.allow_shadowing(false);
    Ok(())
}

fn engine_error(e: impl std::fmt::Display) -> HostError {
    HostError::Engine(e.to_string())
}

/// An engine and the linker of the host's imports on it.
struct Backend {
    engine: Engine,
    linker: Linker<HostState>,
}

/// An engine (component model; epoch interruption where `deadline_checks`) and a linker with
/// the host's imports: WASI 0.2 (sandboxed per instance), logging, the combined model for
/// planners and the simulator for policy learners.
fn backend(deadline_checks: bool) -> Result<Backend, HostError> {
    let mut config = Config::new();
    config
        .wasm_component_model(true)
        .epoch_interruption(deadline_checks);
    // `perf record` can name the plugins' functions once wasmtime writes /tmp/perf-PID.map.
    if std::env::var_os("ENACT_WASM_PERFMAP").is_some() {
        config.profiler(wasmtime::ProfilingStrategy::PerfMap);
    }
    let engine = Engine::new(&config).map_err(engine_error)?;
    let mut linker: Linker<HostState> = Linker::new(&engine);
    wasmtime_wasi::p2::add_to_linker_sync(&mut linker).map_err(engine_error)?;
    bounded_timers(&mut linker).map_err(engine_error)?;
    log::add_to_linker::<HostState, HasSelf<HostState>>(&mut linker, |s| s)
        .map_err(engine_error)?;
    combined_model::add_to_linker::<HostState, HasSelf<HostState>>(&mut linker, |s| s)
        .map_err(engine_error)?;
    simulator::add_to_linker::<HostState, HasSelf<HostState>>(&mut linker, |s| s)
        .map_err(engine_error)?;
    Ok(Backend { engine, linker })
}

impl Runtime {
    /// Sets up the two engines (component model; epoch interruption for the plugins users bring,
    /// none for the built-in components) and the host's imports: WASI 0.2 (sandboxed per
    /// instance), logging, the combined model for planners and the simulator for policy
    /// learners.
    pub fn new() -> Result<Runtime, HostError> {
        Runtime::with_cache(DiskCache::from_env())
    }

    /// [`Runtime::new`] with compiled components kept in `disk` (none: compiled in memory by
    /// every process).
    pub fn with_cache(disk: Option<DiskCache>) -> Result<Runtime, HostError> {
        let plugins = backend(true)?;
        let builtins = backend(false)?;
        let ticker = EpochTicker::start(&plugins.engine)?;
        Ok(Runtime {
            plugins,
            builtins,
            compiled: Default::default(),
            disk,
            ticker,
        })
    }

    /// The engine of the plugins users bring ([`Runtime::load_bytes`]).
    pub fn engine(&self) -> &Engine {
        &self.plugins.engine
    }

    /// The engine of the built-in components ([`Runtime::load_builtin`]).
    pub fn builtin_engine(&self) -> &Engine {
        &self.builtins.engine
    }

    /// Compiles a component from bytes and finds the plugin kinds it implements. Its code checks
    /// its call's deadline ([`Sandbox::call_deadline`]): this is how every plugin a user brings
    /// is loaded.
    pub fn load_bytes(&self, name: &str, bytes: &[u8]) -> Result<Loaded, HostError> {
        self.load_on(false, name, bytes)
    }

    /// Loads one of the components built into this binary (`enact-builtin-plugins`), compiled
    /// without deadline checks. They are the binary's own code, built from this repository, as
    /// trusted as the same crates linked natively (`--engine native`, which no deadline bounds
    /// either), and the checks cost their executions 7–16%: every function entry and loop
    /// iteration tests the epoch, and the test's slow path, a call, makes Cranelift keep a
    /// loop's values on the stack. Everything else of the sandbox holds: their memory limit,
    /// WASI without files, network or real clock, and a trap stays the plugin's error. Bytes
    /// that did not come from the binary go through [`Runtime::load_bytes`], even when they
    /// are a copy of a built-in's.
    pub fn load_builtin(&self, name: &str, bytes: &[u8]) -> Result<Loaded, HostError> {
        self.load_on(true, name, bytes)
    }

    /// Loads a registered built-in component by name ([`crate::builtin`]), as
    /// [`Runtime::load_builtin`] does.
    pub fn load_registered(&self, name: &str) -> Result<Loaded, HostError> {
        if crate::builtin::registered().is_empty() {
            return Err(HostError::NoBuiltins(name.to_string()));
        }
        let builtin = crate::builtin::find(name)
            .ok_or_else(|| HostError::UnknownBuiltin(name.to_string()))?;
        self.load_builtin(builtin.name, builtin.wasm)
    }

    fn backend(&self, builtin: bool) -> &Backend {
        if builtin {
            &self.builtins
        } else {
            &self.plugins
        }
    }

    fn load_on(&self, builtin: bool, name: &str, bytes: &[u8]) -> Result<Loaded, HostError> {
        let plugin = name.to_string();
        if !bytes.starts_with(b"\0asm") {
            // Its content is not shown: a path to a private file would print its first bytes.
            return Err(HostError::NotWasm {
                plugin,
                reason: "it does not start with the wasm magic number `\\0asm`".into(),
            });
        }
        // Bytes 4..8 are the version and layer: 1.0 for a core module, 0x0d.1 for a component.
        if bytes.get(4..8) == Some(&[1, 0, 0, 0]) {
            return Err(HostError::NotComponent { plugin });
        }
        let (component, origin) = self.compile(builtin, &plugin, bytes)?;
        let pre = self
            .backend(builtin)
            .linker
            .instantiate_pre(&component)
            .map_err(|e| HostError::Imports {
                plugin: plugin.clone(),
                reason: format!("{e:#}"),
            })?;
        let mut kinds = Vec::new();
        let mut mismatches = Vec::new();
        for kind in Kind::ALL {
            match check_kind(kind, &pre) {
                Ok(()) => kinds.push(kind),
                Err(reason) => mismatches.push((kind, reason)),
            }
        }
        Ok(Loaded {
            name: plugin,
            pre,
            kinds,
            mismatches,
            origin,
            ticker: Arc::clone(&self.ticker),
        })
    }

    fn compile(
        &self,
        builtin: bool,
        plugin: &str,
        bytes: &[u8],
    ) -> Result<(Component, Origin), HostError> {
        let engine = &self.backend(builtin).engine;
        // One hash serves the map below and the disk cache's file name (which also names the
        // engine's configuration, so the two engines' code never meet there either).
        let hash = content_hash(bytes);
        let key = (builtin, hash);
        // A poisoned lock only means another thread panicked mid-insert; the map is still valid.
        let mut cache = self.compiled.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(c) = cache.get(&key) {
            return Ok(c.clone());
        }
        let compiled = match &self.disk {
            Some(disk) => disk.load_or_compile(engine, plugin, bytes, &hash),
            None => Component::new(engine, bytes).map(|c| (c, Origin::Compiled)),
        }
        .map_err(|e| HostError::Compile {
            plugin: plugin.to_string(),
            reason: format!("{e:#}"),
        })?;
        cache.insert(key, compiled.clone());
        Ok(compiled)
    }

    /// Reads and compiles a component file.
    pub fn load_file(&self, path: &Path) -> Result<Loaded, HostError> {
        let bytes =
            crate::files::read_bounded(path, crate::files::MAX_PLUGIN_BYTES).map_err(|source| {
                HostError::Read {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        self.load_bytes(&name, &bytes)
    }
}

fn check_kind(kind: Kind, pre: &InstancePre<HostState>) -> Result<(), String> {
    let result = match kind {
        Kind::WorldModel => world_model::GuestIndices::new(pre).map(drop),
        Kind::FluentExtractor => fluent_extractor::GuestIndices::new(pre).map(drop),
        Kind::VerbLearner => verb_learner::GuestIndices::new(pre).map(drop),
        Kind::Planner => planner::GuestIndices::new(pre).map(drop),
        Kind::PolicyLearner => policy_learner::GuestIndices::new(pre).map(drop),
    };
    result.map_err(|e| format!("{e:#}"))
}

/// A compiled component and the plugin kinds it implements.
#[derive(Clone)]
pub struct Loaded {
    name: String,
    pre: InstancePre<HostState>,
    kinds: Vec<Kind>,
    mismatches: Vec<(Kind, String)>,
    /// Whether it was compiled now or mapped from the disk cache.
    origin: Origin,
    /// The deadline clock, kept running while this component can be instantiated.
    ticker: Arc<EpochTicker>,
}

impl Loaded {
    /// The plugin's name (its file name, or its built-in name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The kinds it implements (usually one).
    pub fn kinds(&self) -> &[Kind] {
        &self.kinds
    }

    /// Whether it was compiled by this load or mapped from the disk cache.
    pub fn origin(&self) -> Origin {
        self.origin
    }

    /// Why it is not each of the other kinds.
    pub fn mismatches(&self) -> &[(Kind, String)] {
        &self.mismatches
    }

    /// Refuses a component that does not implement `kind`, saying what is missing.
    pub fn expect(&self, kind: Kind) -> Result<(), HostError> {
        if self.kinds.contains(&kind) {
            return Ok(());
        }
        let reason = self
            .mismatches
            .iter()
            .find(|(k, _)| *k == kind)
            .map(|(_, r)| r.clone())
            .unwrap_or_default();
        Err(HostError::WrongKind {
            plugin: self.name.clone(),
            expected: kind,
            reason,
        })
    }

    /// The error for a component that implements no kind at all.
    pub fn no_kind_error(&self) -> HostError {
        HostError::NoKind {
            plugin: self.name.clone(),
            reasons: self.mismatches.clone(),
        }
    }
}

/// The exports of one plugin kind, loaded from an instance.
pub trait Exports: Sized {
    /// The kind.
    const KIND: Kind;
    /// Looks the exports up in a fresh instance.
    fn load(
        pre: &InstancePre<HostState>,
        store: &mut Store<HostState>,
        instance: &WasmInstance,
    ) -> wasmtime::Result<Self>;
    /// Calls the kind's `init` with the plugin's settings.
    fn init(
        &self,
        store: &mut Store<HostState>,
        config: &[(String, String)],
    ) -> wasmtime::Result<Result<(), PluginError>>;
}

macro_rules! exports_of {
    ($module:ident, $kind:expr) => {
        impl Exports for $module::Guest {
            const KIND: Kind = $kind;
            fn load(
                pre: &InstancePre<HostState>,
                store: &mut Store<HostState>,
                instance: &WasmInstance,
            ) -> wasmtime::Result<Self> {
                $module::GuestIndices::new(pre)?.load(store, instance)
            }
            fn init(
                &self,
                store: &mut Store<HostState>,
                config: &[(String, String)],
            ) -> wasmtime::Result<Result<(), PluginError>> {
                self.call_init(store, &config.to_vec())
            }
        }
    };
}

exports_of!(world_model, Kind::WorldModel);
exports_of!(fluent_extractor, Kind::FluentExtractor);
exports_of!(verb_learner, Kind::VerbLearner);
exports_of!(planner, Kind::Planner);
exports_of!(policy_learner, Kind::PolicyLearner);

/// A running, sandboxed instance of a plugin of one kind.
///
/// Every call is guarded: a deadline, the memory limit, and errors that name the plugin. After
/// a call fails with a trap, the instance is discarded and the next call runs on a fresh one
/// (initialised with the same settings); [`generation`](Self::generation) counts the restarts,
/// so handles into the old instance's state can be recognised as gone.
pub struct Instance<E: Exports> {
    name: String,
    pre: InstancePre<HostState>,
    sandbox: Sandbox,
    config: Vec<(String, String)>,
    store: Store<HostState>,
    exports: E,
    broken: bool,
    generation: u64,
    /// The deadline clock, kept running while this instance can be called.
    _ticker: Arc<EpochTicker>,
}

impl<E: Exports> Instance<E> {
    /// Instantiates `loaded` as a plugin of `E`'s kind and calls its `init` with `config`.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
    ) -> Result<Self, HostError> {
        loaded.expect(E::KIND)?;
        let (store, exports) = Self::start(&loaded.name, &loaded.pre, &sandbox, &config)?;
        Ok(Instance {
            name: loaded.name.clone(),
            pre: loaded.pre.clone(),
            sandbox,
            config,
            store,
            exports,
            broken: false,
            generation: 0,
            _ticker: Arc::clone(&loaded.ticker),
        })
    }

    fn start(
        name: &str,
        pre: &InstancePre<HostState>,
        sandbox: &Sandbox,
        config: &[(String, String)],
    ) -> Result<(Store<HostState>, E), HostError> {
        let state = HostState::new(name, sandbox)?;
        let mut store = Store::new(pre.engine(), state);
        store.limiter(|s| &mut s.limiter);
        store.epoch_deadline_callback(|ctx| {
            if std::time::Instant::now() >= ctx.data().deadline {
                Err(Trap::Interrupt.into())
            } else {
                Ok(wasmtime::UpdateDeadline::Continue(1))
            }
        });
        arm(&mut store, sandbox.call_deadline);
        let started = pre
            .instantiate(&mut store)
            .and_then(|instance| E::load(pre, &mut store, &instance));
        let exports = match started {
            Ok(e) => e,
            Err(e) => return Err(classify(name, "instantiate", sandbox, &store, e)),
        };
        arm(&mut store, sandbox.call_deadline);
        match exports.init(&mut store, config) {
            Ok(Ok(())) => Ok((store, exports)),
            Ok(Err(e)) => Err(refused(name, "init", e)),
            Err(e) => Err(classify(name, "init", sandbox, &store, e)),
        }
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How many times the instance was replaced after a failure.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Installs the combined model that a planner's `combined-model` imports reach.
    pub fn set_combined_model(&mut self, model: Box<dyn crate::combined::CombinedModel>) {
        self.store.data_mut().combined = Some(model);
    }

    /// Installs the simulator that a policy learner's `simulator` imports reach.
    pub fn set_simulator(&mut self, simulator: Box<dyn crate::simulator::Simulate>) {
        self.store.data_mut().simulator = Some(simulator);
    }

    /// Runs one call into the plugin under its deadline and memory limit.
    pub fn call<R>(
        &mut self,
        call: &str,
        f: impl FnOnce(&E, &mut Store<HostState>) -> wasmtime::Result<R>,
    ) -> Result<R, HostError> {
        if self.broken {
            let (mut store, exports) =
                Self::start(&self.name, &self.pre, &self.sandbox, &self.config)?;
            store.data_mut().combined = self.store.data_mut().combined.take();
            store.data_mut().simulator = self.store.data_mut().simulator.take();
            self.store = store;
            self.exports = exports;
            self.broken = false;
            self.generation += 1;
            tracing::info!(plugin = %self.name, generation = self.generation, "plugin restarted after a failure");
        }
        self.store.data_mut().limiter.refused = false;
        arm(&mut self.store, self.sandbox.call_deadline);
        match f(&self.exports, &mut self.store) {
            Ok(r) => Ok(r),
            Err(e) => {
                // A trapped instance may not be entered again.
                self.broken = true;
                Err(classify(&self.name, call, &self.sandbox, &self.store, e))
            }
        }
    }

    /// Runs a call whose result is the plugin's own `result<T, plugin-error>`.
    pub fn call_fallible<R>(
        &mut self,
        call: &str,
        f: impl FnOnce(&E, &mut Store<HostState>) -> wasmtime::Result<Result<R, PluginError>>,
    ) -> Result<R, HostError> {
        let answer = self.call(call, f)?;
        answer.map_err(|e| refused(&self.name, call, e))
    }
}

/// A plugin's own error as a host error.
pub(crate) fn refused(plugin: &str, call: &str, e: PluginError) -> HostError {
    let message = match e {
        PluginError::InvalidConfig(m) => format!("invalid configuration: {m}"),
        PluginError::InvalidInput(m) => format!("invalid input: {m}"),
        PluginError::Failed(m) => m,
    };
    HostError::Plugin {
        plugin: plugin.to_string(),
        call: call.to_string(),
        message: crate::text::printable(&message).into_owned(),
    }
}

fn classify(
    plugin: &str,
    call: &str,
    sandbox: &Sandbox,
    store: &Store<HostState>,
    e: wasmtime::Error,
) -> HostError {
    let (plugin, call) = (plugin.to_string(), call.to_string());
    if matches!(e.downcast_ref::<Trap>(), Some(Trap::Interrupt)) {
        return HostError::Deadline {
            plugin,
            call,
            limit: sandbox.call_deadline,
        };
    }
    if store.data().limiter.refused {
        return HostError::OutOfMemory {
            plugin,
            call,
            limit_mib: sandbox.memory_limit >> 20,
        };
    }
    let mut message = match e.downcast_ref::<Trap>() {
        Some(trap) => trap.to_string(),
        None => crate::text::printable(&format!("{e:#}")).into_owned(),
    };
    let stderr = store.data().stderr_tail();
    if !stderr.is_empty() {
        message.push_str(&format!(" (plugin stderr: {stderr})"));
    }
    HostError::Trap {
        plugin,
        call,
        message,
    }
}

impl log::Host for HostState {
    fn log(&mut self, level: log::Level, message: String) {
        let plugin = self.plugin.as_str();
        let message = crate::text::printable(&message);
        match level {
            log::Level::Trace => tracing::trace!(plugin, "{message}"),
            log::Level::Debug => tracing::debug!(plugin, "{message}"),
            log::Level::Info => tracing::info!(plugin, "{message}"),
            log::Level::Warn => tracing::warn!(plugin, "{message}"),
            log::Level::Error => tracing::error!(plugin, "{message}"),
        }
    }
}

impl crate::bindings::enact::plugin::types::Host for HostState {}
