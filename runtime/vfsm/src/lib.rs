//! # enact-vfsm: the verb finite state machine
//!
//! The verb model of *Teaching and Executing Verb Phrases* (Hewlett, Walsh, Cohen), as specified
//! in `shared/spec/vfsm.md`: learning from labelled traces (Algorithm 1), the machine built from
//! core paths, tracking with sets of states, the reward and heuristic Φ that guide planners,
//! composition of verbs from verbs, recognition, saving and rendering.
//!
//! The crate does no I/O, so the runtime links it natively and the verb-learner plugin compiles
//! it to WebAssembly.
//!
//! ```
//! use enact_vfsm::{Label, Outcome, Signature, VerbModel};
//!
//! let mut go = VerbModel::new(Signature::parse("go(Robot,Target)")?);
//! go.learn(&[vec!["Far(Robot,Target)"], vec!["Near(Robot,Target)"], vec!["At(Robot,Target)"]],
//!          Label::Success)?;
//! let trace = go.observe_trace(&[vec!["Near(Robot,Target)"], vec!["At(Robot,Target)"]])?;
//! assert_eq!(go.outcome(&trace), Outcome::Incomplete); // the Far stage is missing
//! # Ok::<(), enact_vfsm::VfsmError>(())
//! ```

pub mod bitset;
pub mod compose;
pub mod dot;
pub mod error;
pub mod learn;
pub mod machine;
pub mod model;
pub mod recognize;
pub mod signature;
pub mod trace;
pub mod vocab;

pub use bitset::BitSet;
pub use compose::{compose, Definition, Expr};
pub use error::VfsmError;
pub use learn::{ExampleSets, Learner, UpdateEffect};
pub use machine::{
    ActiveSet, Heuristic, Machine, MachineBuilder, MatchMode, Outcome, StateId, StateInfo,
    StateKind, Tracker,
};
pub use model::VerbModel;
pub use recognize::{recognize, Recognition};
pub use trace::{parse_jsonl, Binding, Label, Trace, TraceRecord};
pub use vocab::{Atom, Proposition, PropositionTable, Signature};

/// The reward of a combined state (Section V-B): 0 at success, -1 otherwise.
pub fn reward(outcome: Outcome) -> f64 {
    if outcome == Outcome::Success {
        0.0
    } else {
        -1.0
    }
}

/// The potential-shaped step cost used by UCT: `γ·Φ(s') − Φ(s) + 1`. Returns `None` if either
/// potential is infinite (a violation), which planners treat as a dead end.
pub fn shaped_cost(gamma: f64, phi_before: Heuristic, phi_after: Heuristic) -> Option<f64> {
    Some(gamma * f64::from(phi_after?) - f64::from(phi_before?) + 1.0)
}
