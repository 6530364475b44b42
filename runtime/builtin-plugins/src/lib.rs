//! The plugin components built from `plugins/` for `wasm32-wasip2` by this crate's build script.
//!
//! [`BUILTIN`] lists the ones that ship inside the `enact` binary; [`COMPONENT_DIR`] holds every
//! built component as a file, examples and test fixtures included. Both come from one table,
//! `components.toml`, through the build script.

pub use enact_host::Builtin;

/// Registers [`BUILTIN`] with the host ([`enact_host::builtin`]), where the libraries that load a
/// built-in component by name find it. The `enact` binary does this first thing; so must any
/// other program or test that teaches or co-simulates through built-in components.
pub fn register() {
    enact_host::builtin::register(BUILTIN);
}

/// A built-in plugin by name ([`register`]ing the list first, so that whatever the caller goes
/// on to call finds it too).
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    register();
    enact_host::builtin::find(name)
}

/// The path of a built component file in [`COMPONENT_DIR`], by file stem (`near_extractor`).
pub fn component_path(stem: &str) -> std::path::PathBuf {
    std::path::Path::new(COMPONENT_DIR).join(format!("{stem}.wasm"))
}

include!(concat!(env!("OUT_DIR"), "/components.rs"));
