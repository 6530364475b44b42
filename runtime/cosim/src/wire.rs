//! Reading the bus defensively: a message that cannot be decoded (garbage from a peer, a
//! message of another version) is counted and dropped with a log line, never the end of a run.

use crate::message::decode;
use serde::Deserialize;
use std::sync::atomic::{AtomicU64, Ordering};

/// Messages dropped by this process because they could not be decoded.
static DROPPED: AtomicU64 = AtomicU64::new(0);

/// The message, or `None` (logged and counted) when the bytes do not decode.
pub fn accept<'a, T: Deserialize<'a>>(bytes: &'a [u8], topic: &str) -> Option<T> {
    match decode(bytes, topic) {
        Ok(m) => Some(m),
        Err(e) => {
            let n = DROPPED.fetch_add(1, Ordering::Relaxed) + 1;
            // The first few, then at powers of two: a flood of garbage must not become a
            // flood of log lines (nor fill a pipe someone reads only at the end).
            if n <= 8 || n.is_power_of_two() {
                tracing::warn!(
                    topic,
                    bytes = bytes.len(),
                    dropped = n,
                    "dropped a malformed message: {e}"
                );
            }
            None
        }
    }
}

/// How many messages this process has dropped.
pub fn dropped() -> u64 {
    DROPPED.load(Ordering::Relaxed)
}
