//! The typed errors of the plugin host. Every one names the plugin.

use crate::kind::Kind;
use std::path::PathBuf;
use std::time::Duration;
use thiserror::Error;

/// What can go wrong loading or calling a plugin.
#[derive(Debug, Error)]
pub enum HostError {
    /// The wasm engine could not be set up.
    #[error("cannot set up the WebAssembly engine: {0}")]
    Engine(String),
    /// A plugin file could not be read.
    #[error("cannot read plugin {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// No built-in plugin has this name.
    #[error("no built-in plugin is called `{0}` (see `enact plugins list`)")]
    UnknownBuiltin(String),
    /// A built-in component was asked for by a process that registered none
    /// ([`crate::builtin::register`]).
    #[error("built-in plugin `{0}` was asked for, but this process registered no built-in components (a program using Enact's libraries calls `enact_builtin_plugins::register()` first)")]
    NoBuiltins(String),
    /// The bytes are not WebAssembly.
    #[error("plugin `{plugin}` is not a WebAssembly file: {reason}")]
    NotWasm {
        /// The plugin.
        plugin: String,
        /// What was found instead.
        reason: String,
    },
    /// A core module, not a component.
    #[error("plugin `{plugin}` is a core WebAssembly module, not a component; build it for the wasm32-wasip2 target (see docs/plugins.md)")]
    NotComponent {
        /// The plugin.
        plugin: String,
    },
    /// The component does not compile (malformed or unsupported).
    #[error("plugin `{plugin}` cannot be compiled: {reason}")]
    Compile {
        /// The plugin.
        plugin: String,
        /// The engine's message.
        reason: String,
    },
    /// The component imports something the host does not provide (or not with that type).
    #[error("plugin `{plugin}` imports what the host does not provide: {reason}")]
    Imports {
        /// The plugin.
        plugin: String,
        /// The linker's message, naming the import.
        reason: String,
    },
    /// The component does not implement the kind it was loaded as.
    #[error("plugin `{plugin}` is not a {expected} plugin: {reason}")]
    WrongKind {
        /// The plugin.
        plugin: String,
        /// The kind it was loaded as.
        expected: Kind,
        /// What is missing or mistyped.
        reason: String,
    },
    /// The component implements no plugin kind.
    #[error("plugin `{plugin}` implements no plugin kind:\n{}", reasons.iter().map(|(k, r)| format!("  - not a {k} plugin: {r}")).collect::<Vec<_>>().join("\n"))]
    NoKind {
        /// The plugin.
        plugin: String,
        /// Why it is not each kind.
        reasons: Vec<(Kind, String)>,
    },
    /// The plugin trapped (a panic, an out-of-bounds access, `unreachable`).
    #[error("plugin `{plugin}` trapped in `{call}`: {message}")]
    Trap {
        /// The plugin.
        plugin: String,
        /// The call.
        call: String,
        /// The trap, with the plugin's last words on stderr if any.
        message: String,
    },
    /// The plugin did not return within its deadline.
    #[error("plugin `{plugin}` did not return from `{call}` within its deadline of {limit:?}; it was stopped")]
    Deadline {
        /// The plugin.
        plugin: String,
        /// The call.
        call: String,
        /// The deadline.
        limit: Duration,
    },
    /// The plugin asked for more memory than its limit.
    #[error("plugin `{plugin}` ran out of memory in `{call}`: it asked for more than its limit of {limit_mib} MiB and was stopped")]
    OutOfMemory {
        /// The plugin.
        plugin: String,
        /// The call.
        call: String,
        /// The limit.
        limit_mib: usize,
    },
    /// The plugin reported an error itself.
    #[error("plugin `{plugin}` refused `{call}`: {message}")]
    Plugin {
        /// The plugin.
        plugin: String,
        /// The call.
        call: String,
        /// Its message.
        message: String,
    },
    /// A grant could not be set up (a folder that does not exist, say).
    #[error("cannot grant plugin `{plugin}` {what}: {reason}")]
    Grant {
        /// The plugin.
        plugin: String,
        /// The grant.
        what: String,
        /// Why.
        reason: String,
    },
}

impl HostError {
    /// The plugin the error is about, if any.
    pub fn plugin(&self) -> Option<&str> {
        match self {
            HostError::NotWasm { plugin, .. }
            | HostError::NotComponent { plugin }
            | HostError::Compile { plugin, .. }
            | HostError::Imports { plugin, .. }
            | HostError::WrongKind { plugin, .. }
            | HostError::NoKind { plugin, .. }
            | HostError::Trap { plugin, .. }
            | HostError::Deadline { plugin, .. }
            | HostError::OutOfMemory { plugin, .. }
            | HostError::Plugin { plugin, .. }
            | HostError::Grant { plugin, .. } => Some(plugin),
            HostError::UnknownBuiltin(plugin) | HostError::NoBuiltins(plugin) => Some(plugin),
            _ => None,
        }
    }
}
