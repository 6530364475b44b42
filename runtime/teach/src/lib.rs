//! # enact-teach: teaching verbs
//!
//! Section II's protocol and Section VI's experiments:
//! - [`teacher`]: the automatic teacher, which labels any trace with a verb's ground truth and
//!   demonstrates in the same scenario by planning against it;
//! - [`lexicon`]: the robot's verbs on disk (signature, every labelled trace, the learned model,
//!   the definition of a composed verb, the teaching progress), written so that a crash at any
//!   moment loses no completed step;
//! - [`method`]: a way of learning and executing a verb: the VFSM, or the [`baselines`];
//! - [`protocol`]: the episode records, seeds and scenario order of the teaching protocol;
//! - [`session`]: one loop for every teacher (the automatic one, a person, a graph's teacher
//!   node): execute, judge, learn, demonstrate, learn, save;
//! - [`experiment`]: Figure 2's learning curves, written as CSV, JSON and a figure.

pub mod baselines;
pub mod experiment;
pub mod figure;
pub mod lexicon;
pub mod method;
mod parallel;
pub mod protocol;
pub mod rollout;
pub mod scenarios;
pub mod script;
pub mod session;
pub mod teacher;

pub use enact_exec::Engine;
pub use lexicon::{Lexicon, LexiconEntry};
pub use method::{Method, MethodKind};
pub use protocol::{Demonstrations, Episode, EpisodeSource};
pub use scenarios::Task;
pub use session::{Judge, Person, Prompter, TeachingSession};
pub use teacher::Teacher;

use thiserror::Error;

/// What can go wrong while teaching.
#[derive(Debug, Error)]
pub enum TeachError {
    /// Executing a verb failed.
    #[error(transparent)]
    Exec(#[from] enact_exec::ExecError),
    /// The verb model refused an update or a definition.
    #[error(transparent)]
    Vfsm(#[from] enact_vfsm::VfsmError),
    /// A world or a scenario is broken.
    #[error(transparent)]
    World(#[from] enact_worlds::WorldError),
    /// A lexicon file cannot be read or written.
    #[error("lexicon {path}: {reason}")]
    Lexicon {
        /// The file or folder.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A scenario set is missing or empty.
    #[error("{0}")]
    Scenarios(String),
    /// Writing results or the figure failed.
    #[error("{path}: {reason}")]
    Output {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// An experiment file that cannot be run.
    #[error("experiment {path}: {reason}")]
    Experiment {
        /// The file.
        path: String,
        /// What is wrong, and what is allowed.
        reason: String,
    },
    /// An experiment's curve that does not exist.
    #[error("unknown curve `{id}`; the curves are: {}", known.join(", "))]
    UnknownCurve {
        /// The id asked for.
        id: String,
        /// Every curve's id.
        known: Vec<String>,
    },
    /// The plugin runtime could not start (shared by every use in the process).
    #[error("cannot start the plugin runtime: {0}")]
    Runtime(#[source] std::sync::Arc<enact_host::HostError>),
    /// A world name that is not one of ours.
    #[error("unknown world `{0}` (2d or 3d)")]
    UnknownWorld(String),
    /// A teaching method that is not one of ours.
    #[error("unknown method `{0}` (vfsm, vfsm-signature, ml, irl or irl-unpadded)")]
    UnknownMethod(String),
    /// A demonstration names an action the world does not have.
    #[error("unknown action `{action}`; the actions are: {}", known.join(", "))]
    UnknownAction {
        /// The action named.
        action: String,
        /// The world's actions.
        known: Vec<String>,
    },
    /// A learner chose an action the world does not have.
    #[error("the {learner} learner chose action {action}, which does not exist")]
    NoSuchAction {
        /// The learner.
        learner: String,
        /// The action chosen.
        action: u32,
    },
    /// The request does not make sense (an unknown method, a verb in the wrong world).
    #[error("{0}")]
    Invalid(String),
}
