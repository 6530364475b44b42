//! # enact-bus: the message bus of a co-simulation
//!
//! What the nodes of a run say to each other ([`message`]) and the transports that carry it
//! ([`transport`]): threads of one process, iceoryx2 shared memory between the processes of one
//! host, zenoh between hosts. The bus knows nothing of what the nodes do; `enact-cosim` builds
//! the node behaviours and the lockstep on top of it.

pub mod message;
pub mod transport;

pub use transport::{
    fresh_run_id, prefer_two_zenoh_threads, presence_key, Bus, Departures, Mailbox, Outlet,
    Presence, RunLock, Tls, TransportKind, ZenohSettings,
};

use thiserror::Error;

/// A process id read from a lock file, shown only if it is one (the file is anyone's to write).
fn printable_pid(text: &str) -> String {
    let t = text.trim();
    if !t.is_empty() && t.len() <= 10 && t.chars().all(|c| c.is_ascii_digit()) {
        t.to_string()
    } else {
        "unknown".to_string()
    }
}

/// What can go wrong on the bus.
#[derive(Debug, Error)]
pub enum BusError {
    /// A transport name that is not one of ours.
    #[error("unknown transport `{0}` (inproc, iceoryx2 or zenoh)")]
    UnknownTransport(String),
    /// Every publisher feeding a mailbox has gone.
    #[error("the mailbox's publishers are gone")]
    Disconnected,
    /// iceoryx2 refused an operation.
    #[error("iceoryx2: {what}: {detail}")]
    Iceoryx2 {
        /// The operation, with the topic or service it was on.
        what: String,
        /// iceoryx2's own account (its errors are plain enums, shown with `Debug`).
        detail: String,
    },
    /// zenoh refused an operation.
    #[error("zenoh: {what}: {source}")]
    Zenoh {
        /// The operation, with the topic it was on.
        what: String,
        /// zenoh's error.
        #[source]
        source: zenoh::Error,
    },
    /// Another run on this host already uses the run id.
    #[error(
        "run `{run}` is already live on this host (process {holder}); give another --run-id, or \
         none for a fresh one"
    )]
    RunLive {
        /// The run id.
        run: String,
        /// The process holding it, as its lock file says.
        holder: String,
    },
    /// A run's lock file could not be made.
    #[error("cannot hold run `{run}` ({path}): {source}")]
    RunLock {
        /// The run id.
        run: String,
        /// The lock file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// `ZENOH_RUNTIME` holds no layout zenoh can use (zenoh itself would panic on it).
    #[error(
        "ZENOH_RUNTIME is not a zenoh runtime layout ({0}); it reads like \
         `(rx: (worker_threads: 2), tx: (handover: app))`, runtimes app, acc, tx, rx and net, each \
         with worker_threads and max_blocking_threads of at least 1 and perhaps a handover; \
         unset it for enact's own"
    )]
    ZenohRuntime(String),
    /// A router was reached and refused this peer (credentials missing or not accepted).
    #[error("cannot open a session: {0}")]
    Refused(String),
    /// An endpoint to listen on is taken.
    #[error("{0} is in use: another run or experiment listens there (give another with --listen)")]
    PortInUse(String),
    /// A message could not be encoded.
    #[error("encoding a message: {0}")]
    Encode(#[source] serde_json::Error),
    /// A message could not be decoded.
    #[error("a message on `{topic}` cannot be decoded: {source}")]
    Decode {
        /// The topic it came on.
        topic: String,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

impl BusError {
    /// A zenoh error, with what was being done.
    pub fn zenoh(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> BusError {
        let what = what.into();
        move |source| BusError::Zenoh { what, source }
    }

    /// An iceoryx2 error, with what was being done.
    pub fn iceoryx2(what: impl Into<String>, detail: &dyn std::fmt::Debug) -> BusError {
        BusError::Iceoryx2 {
            what: what.into(),
            detail: format!("{detail:?}"),
        }
    }
}
