//! The plugin components built from `plugins/` for `wasm32-wasip2` by this crate's build script.
//!
//! [`BUILTIN`] lists the ones that ship inside the `enact` binary; [`COMPONENT_DIR`] holds every
//! built component as a file, examples and test fixtures included. Both come from one table,
//! `components.toml`, through the build script.

/// A plugin that ships inside the binary.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// The name users give it (`--plugin verb-learner`).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// The component.
    pub wasm: &'static [u8],
}

/// A built-in plugin by name.
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTIN.iter().find(|b| b.name == name)
}

/// The path of a built component file in [`COMPONENT_DIR`], by file stem (`near_extractor`).
pub fn component_path(stem: &str) -> std::path::PathBuf {
    std::path::Path::new(COMPONENT_DIR).join(format!("{stem}.wasm"))
}

include!(concat!(env!("OUT_DIR"), "/components.rs"));
