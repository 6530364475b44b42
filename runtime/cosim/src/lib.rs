//! # enact-cosim: co-simulation over pub/sub
//!
//! Every run is a [`graph`] of nodes (environment, fluent extractor, verb tracker, planner,
//! teacher, viewer), each a plugin with its configuration, connected by topics. The nodes step
//! in lockstep ([`nodes`]): each message carries its step, and a node acts on step `k` only
//! with all of its inputs for `k`. The same graph runs on any [`transport`] (threads of one
//! process, iceoryx2 shared memory between processes, zenoh between hosts) and gives the same
//! trace ([`trace`]). The transports and messages are `enact-bus`'s, re-exported here. The
//! coordinator of a run is in [`run`]; a teaching graph's, which teaches a verb episode after
//! episode, in [`teaching`]; distributed learning experiments are in [`distributed`].

pub mod context;
pub mod credentials;
pub mod distributed;
pub mod graph;
pub mod nodes;
pub mod run;
pub mod teaching;
pub mod trace;
pub mod wire;

pub use enact_bus::{message, transport, BusError, Tls, TransportKind, ZenohSettings};
pub use graph::{Graph, NodeKind, Port};
pub use run::{run, Progress, RunEvent, RunOptions, RunResult};

use std::path::PathBuf;
use thiserror::Error;

/// What can go wrong in a co-simulated run.
#[derive(Debug, Error)]
pub enum CosimError {
    /// The graph file is wrong.
    #[error("{}: {message}", path.display())]
    Graph {
        /// The graph file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// A file, a process or a socket of the run could not be used.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Why it failed.
        #[source]
        source: std::io::Error,
    },
    /// A distributed experiment's message could not be encoded or decoded.
    #[error("{what}: {source}")]
    Json {
        /// Which message.
        what: String,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// The nodes disagree on the protocol.
    #[error("{0}")]
    Protocol(String),
    /// A plugin or its configuration is wrong.
    #[error("{0}")]
    Plugin(String),
    /// A node reported a failure.
    #[error("node `{node}` failed: {error}")]
    NodeFailed {
        /// The node.
        node: String,
        /// Its error.
        error: String,
    },
    /// A node's process or thread ended before the run did.
    #[error("node `{node}` stopped{}: {how}", step.map_or(String::new(), |s| format!(" after step {s}")))]
    NodeDied {
        /// The node.
        node: String,
        /// How it ended.
        how: String,
        /// The last complete step, when the run had started.
        step: Option<u32>,
    },
    /// Executing failed.
    #[error(transparent)]
    Exec(#[from] enact_exec::ExecError),
    /// A plugin failed in the host.
    #[error(transparent)]
    Host(#[from] enact_host::HostError),
    /// The teacher failed.
    #[error(transparent)]
    Teach(#[from] enact_teach::TeachError),
}
