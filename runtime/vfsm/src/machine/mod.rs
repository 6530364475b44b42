//! The verb finite state machine: building from core paths, minimisation, tracking and the
//! heuristic Φ.
//!
//! # Shape
//!
//! A machine is a set of states with labelled edges; a label is a relational state and an edge
//! *matches* an observation `F` when its label is a subset of `F`. States are grouped in
//! *tracks*: track 0 is the verb itself; further tracks are constraints added by `while` /
//! `avoid` composition, whose only effect is that their violation states count. Each track has a
//! start state, which is always active, so a match can begin at any step.
//!
//! Within a track, states carry a *phase*: a learned machine has one phase; concatenation
//! `M1 then M2` puts M2 one phase after M1. The state where M1 accepted and M2 starts is an
//! *entry* state: once active it stays active, as a start does. When an entry of a later phase
//! becomes active, the tracker *commits* to it: the track's states that cannot be reached from it
//! (M1's unfinished runs, M1's start) drop out, so M1's violations are watched only until M1 is
//! done (otherwise `go-via = go(W) then go(T)` would count leaving the waypoint as a violation of
//! `go(W)`). Violation and accepting states are absorbing and never drop out.
//!
//! # Tracking semantics
//!
//! The default, [`MatchMode::AllMatching`], is the paper's: each active state follows every
//! matching edge, self-loops included. [`MatchMode::MostSpecific`] is the original
//! implementation's: each state follows only its matching edges with the largest label.

mod build;
mod compact;
mod edge_scan;
mod heuristic;
mod minimise;
mod step;
#[cfg(test)]
mod tests;
mod tracker;

pub use build::MachineBuilder;
pub use tracker::Tracker;

use crate::bitset::{word_below, words_below, BitSet};
use compact::*;
use edge_scan::*;
use std::collections::VecDeque;
use step::*;
use wide::bytemuck::cast;
use wide::{i16x8, i8x16, u64x2};

/// A hash map for the minimisation's interned labels: one lookup per edge, so the hash's speed
/// shows in learning a long trace.
type FastMap<K, V> = HashMap<K, V, rustc_hash::FxBuildHasher>;
use serde::{Deserialize, Serialize};
use smallvec::SmallVec;
use std::collections::HashMap;

/// A state's index in its machine.
pub type StateId = u32;

/// The active states of a machine, sorted and without repeats. Small, hashable and cheap to
/// clone, so planners can keep it in their search nodes.
pub type ActiveSet = SmallVec<[StateId; 8]>;

/// The role a state plays in its machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum StateKind {
    /// A track's start state: always active.
    Start,
    /// An intermediate stage of the verb.
    Stage,
    /// A positive accepting state (`A_p`): absorbing.
    Accepting,
    /// A violation state (`A_n`): absorbing.
    Violation,
}

/// Everything the tracker needs to know of one state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct StateInfo {
    /// The state's role.
    pub kind: StateKind,
    /// 0 for the verb, higher for constraint tracks.
    pub track: u16,
    /// The concatenation phase within the track.
    pub phase: u16,
    /// Stays active once reached (starts and concatenation junctions).
    pub entry: bool,
}

/// How an active state chooses among its matching edges.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MatchMode {
    /// Follow every matching edge (the paper's definition; the default).
    #[default]
    AllMatching,
    /// Follow only the matching edges with the largest label (the original implementation).
    MostSpecific,
}

/// The outcome of a trace so far: the same three values as the teacher's [`Label`] of a whole
/// trace. [`Outcome::Success`]: an accepting state of the verb is active and no violation state
/// is; [`Outcome::Violation`]: a violation state is active (violation wins a tie);
/// [`Outcome::Incomplete`]: neither.
pub type Outcome = crate::trace::Label;

/// The value of the heuristic Φ.
pub type Heuristic = Option<u32>;

/// A verb finite state machine. Build one with [`MachineBuilder`] or [`Machine::from_core_paths`].
#[derive(Clone, Debug)]
pub struct Machine {
    states: Vec<StateInfo>,
    edges: Vec<Vec<(BitSet, StateId)>>,
    starts: Vec<StateId>,
    /// Edges from each state to the verb's acceptance avoiding violation; `u32::MAX` if none.
    distance: Vec<u32>,
    /// For each entry state of a phase above 0: the states reachable from it.
    commit_scope: HashMap<StateId, BitSet>,
    /// The same edges laid out for tracking.
    scan: EdgeScan,
    /// The small machines' layout, when it applies.
    compact: Option<Compact>,
}

/// Whether a state stays active whatever is observed: entries and absorbing states.
fn stays(info: &StateInfo) -> bool {
    info.entry || matches!(info.kind, StateKind::Accepting | StateKind::Violation)
}

impl Machine {
    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.states.len()
    }

    /// Number of edges, self-loops included.
    pub fn edge_count(&self) -> usize {
        self.edges.iter().map(Vec::len).sum()
    }

    /// The states' descriptions.
    pub fn states(&self) -> &[StateInfo] {
        &self.states
    }

    /// The outgoing edges of a state as `(label, target)`.
    pub fn edges_from(&self, state: StateId) -> &[(BitSet, StateId)] {
        &self.edges[state as usize]
    }

    /// The start state of each track; `starts()[0]` is the verb's own.
    pub fn starts(&self) -> &[StateId] {
        &self.starts
    }

    /// Number of tracks (1 for a verb without constraints).
    pub fn track_count(&self) -> usize {
        self.starts.len()
    }

    /// The active set before any observation: every track's start.
    pub fn initial(&self) -> ActiveSet {
        let mut a: ActiveSet = self.starts.iter().copied().collect();
        a.sort_unstable();
        a
    }
}
