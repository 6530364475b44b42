//! Distributed experiments (zenoh).
