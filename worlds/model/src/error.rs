//! The typed errors of the worlds.

use thiserror::Error;

/// What can go wrong in a world.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    /// A scenario that does not parse or does not make sense (TOML errors carry line and column).
    #[error("{0}")]
    Scenario(String),
    /// A state of the wrong length or with values that are not finite.
    #[error("invalid state: {0}")]
    State(String),
    /// An action index outside the world's actions.
    #[error("action {action} is not one of the world's {count} actions")]
    Action {
        /// The index given.
        action: u32,
        /// How many there are.
        count: usize,
    },
}
