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

use crate::bitset::{word_below, words_below, BitSet};
use serde::{Deserialize, Serialize};
use smallvec::SmallVec;
use std::collections::{HashMap, VecDeque};

/// A hash map for the minimisation's interned labels: one lookup per edge, so the hash's speed
/// shows in learning a long trace.
type FastMap<K, V> = HashMap<K, V, rustc_hash::FxBuildHasher>;
use wide::bytemuck::cast;
use wide::{i16x8, i8x16, u64x2};

/// A state's index in its machine.
pub type StateId = u32;

/// The active states of a machine, sorted and without repeats. Small, hashable and cheap to
/// clone, so planners can keep it in their search nodes.
pub type ActiveSet = SmallVec<[StateId; 8]>;

/// Where a step puts the states it reaches.
trait Successors {
    fn put(&mut self, state: StateId);
}

impl Successors for ActiveSet {
    #[inline(always)]
    fn put(&mut self, state: StateId) {
        self.push(state);
    }
}

/// Slots reserved before a step for every state it can reach, filled from the front.
///
/// A push that may grow its buffer is a call inside the step's loops, and compiled to wasm, a
/// call there makes Cranelift keep the loop's vector constants and counters on the stack. Here
/// the only call is the panic of an index out of bounds, which never returns (so nothing needs
/// saving across it), and which the reservation rules out.
struct Room<'a> {
    slots: &'a mut [StateId],
    filled: usize,
}

impl Successors for Room<'_> {
    #[inline(always)]
    fn put(&mut self, state: StateId) {
        self.slots[self.filled] = state;
        self.filled += 1;
    }
}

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

/// The outcome of a trace so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// An accepting state of the verb is active and no violation state is.
    Success,
    /// Neither accepted nor violated.
    Incomplete,
    /// A violation state is active (violation wins a tie).
    Violation,
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Outcome::Success => "success",
            Outcome::Incomplete => "incomplete",
            Outcome::Violation => "violation",
        })
    }
}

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

/// A small machine laid out for tracking with its active set as a bitmask: at most 64 states
/// and 64 edges, labels of one word, no concatenation (whose commit needs the general path).
/// The verbs the experiments learn are this size (the demo's `go`: 6 states, 12 edges, 8
/// propositions).
///
/// A step is then a few word operations: the edges leaving active states are one mask, the
/// edges whose label the observation holds are another (one vector test per 16 edges), and the
/// next active set is the states that stay plus the targets of the edges in both. The active set
/// comes out sorted and without repeats, so there is nothing to sort.
#[derive(Clone, Debug)]
struct Compact {
    /// Bit `s`: state `s` stays active whatever is observed.
    stays: u64,
    /// For each group of 8 states (`8g..8g + 8`) and each subset of them (a byte, bit `i` for
    /// state `8g + i`), bit `e`: edge `e` leaves a state of the subset. A step looks the edges
    /// leaving the active states up a byte at a time, not state by state.
    leaving: Vec<[u64; 256]>,
    /// One word per edge, padded to a multiple of 16 with filler edges, which leave no state.
    labels: Vec<u64>,
    /// The target of each edge (0 for the filler).
    targets: Vec<u8>,
}

/// Edges per block of the compact layout's test.
const COMPACT_BLOCK: usize = 16;

impl Compact {
    fn new(machine: &Machine) -> Option<Compact> {
        let edges = machine.edges.iter().map(Vec::len).sum::<usize>();
        if machine.states.len() > 64
            || edges > 64
            || machine.scan.width != 1
            || !machine.commit_scope.is_empty()
        {
            return None;
        }
        let mut leaving = vec![0u64; machine.states.len()];
        let mut compact = Compact {
            stays: 0,
            leaving: Vec::new(),
            labels: Vec::with_capacity(edges.next_multiple_of(COMPACT_BLOCK)),
            targets: Vec::with_capacity(edges.next_multiple_of(COMPACT_BLOCK)),
        };
        for (s, out) in machine.edges.iter().enumerate() {
            if stays(&machine.states[s]) {
                compact.stays |= 1 << s;
            }
            for (label, to) in out {
                leaving[s] |= 1 << compact.targets.len();
                compact
                    .labels
                    .push(label.words().first().copied().unwrap_or(0));
                compact.targets.push(*to as u8);
            }
        }
        compact.leaving = subset_unions(&leaving);
        // At least one block: the step tests the first without a check.
        let padded = edges.max(1).next_multiple_of(COMPACT_BLOCK);
        compact.labels.resize(padded, u64::MAX);
        compact.targets.resize(padded, 0);
        Some(compact)
    }

    /// The active set after observing `seen` (the observation's first word: labels have one).
    #[inline(always)]
    fn step(&self, active: u64, seen: u64) -> u64 {
        if self.tiny() {
            self.step_sized::<true>(active, seen)
        } else {
            self.step_sized::<false>(active, seen)
        }
    }

    /// Whether the machine has at most 8 states and 16 edges (most learned verbs): one group
    /// of states, one block of edges.
    fn tiny(&self) -> bool {
        self.leaving.len() == 1 && self.labels.len() == COMPACT_BLOCK
    }

    /// [`step`](Self::step), for a machine that is [`tiny`](Self::tiny) or not: compiled for
    /// a tiny one, the step has no loop and no lengths to keep (inside wasm, a loop's deadline
    /// check makes the code around it keep its values on the stack).
    #[inline(always)]
    fn step_sized<const TINY: bool>(&self, active: u64, seen: u64) -> u64 {
        // The first group straight (a machine has at least one state, and most verbs at most
        // 8): no loop, so no deadline check inside wasm.
        let (first, rest) = self
            .leaving
            .split_first()
            .map_or((&[0; 256], &[][..]), |x| x);
        let mut live = first[usize::from(active as u8)];
        if !TINY {
            for (g, subsets) in rest.iter().enumerate() {
                live |= subsets[usize::from((active >> (8 * (g + 1))) as u8)];
            }
        }
        // The first block straight, the others (most machines have none) out of line.
        let (first, rest) = self.labels.split_at(COMPACT_BLOCK);
        let mut matching = u64::from(block_hits::<1, COMPACT_BLOCK>(first, &[seen]));
        if !TINY && !rest.is_empty() {
            matching |= Self::later_blocks(rest, live, seen);
        }
        // Edge by edge: few fire. (Looked up 8 edges at a time, as for the leaving edges, the
        // step was slower natively: the lookup waits for the test, where a branch predicts.)
        let mut fired = live & matching;
        let block: &[u8; COMPACT_BLOCK] = self.targets.first_chunk().unwrap_or(&[0; COMPACT_BLOCK]);
        let reach = |fired: u64| {
            let edge = fired.trailing_zeros() as usize;
            let to = if TINY {
                Some(block[edge % COMPACT_BLOCK])
            } else {
                self.targets.get(edge).copied()
            };
            1 << to.unwrap_or(0)
        };
        // The first two before the loop: mostly at most two fire (the demo's `go`: none on a
        // third of the steps, one on 42%, two on the rest), and then there is no loop, nor
        // its deadline check inside wasm.
        let mut next = active & self.stays;
        if fired != 0 {
            next |= reach(fired);
            fired &= fired - 1;
            if fired != 0 {
                next |= reach(fired);
                fired &= fired - 1;
                while fired != 0 {
                    next |= reach(fired);
                    fired &= fired - 1;
                }
            }
        }
        next
    }

    /// The matching edges among the blocks after the first (`labels`), the blocks with no
    /// live edge skipped.
    #[inline(never)]
    fn later_blocks(labels: &[u64], live: u64, seen: u64) -> u64 {
        let mut matching = 0;
        for (k, block) in labels.chunks_exact(COMPACT_BLOCK).enumerate() {
            let shift = (k + 1) * COMPACT_BLOCK;
            if (live >> shift) as u16 != 0 {
                matching |= u64::from(block_hits::<1, COMPACT_BLOCK>(block, &[seen])) << shift;
            }
        }
        matching
    }
}

/// For each group of 8 masks and each subset of the group (a byte, bit `i` for mask `8g + i`),
/// the union of the subset's masks: a union over a set of up to 64 members is then one lookup
/// per group.
fn subset_unions(masks: &[u64]) -> Vec<[u64; 256]> {
    masks
        .chunks(8)
        .map(|group| {
            std::array::from_fn(|subset| {
                let members = group
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| subset >> i & 1 == 1);
                members.fold(0, |union, (_, mask)| union | mask)
            })
        })
        .collect()
}

/// The states of `active` below 64 as a bitmask (a compact machine has no others).
fn to_bits(active: &[StateId]) -> u64 {
    active
        .iter()
        .filter(|&&s| s < 64)
        .fold(0, |bits, &s| bits | 1 << s)
}

/// The states of a bitmask, in order.
fn from_bits(mut bits: u64, into: &mut ActiveSet) {
    while bits != 0 {
        into.push(bits.trailing_zeros());
        bits &= bits - 1;
    }
}

/// The edges laid out for the tracking loop: one flat array of fixed-width labels per machine.
///
/// Tracking spends most of its time testing edge labels against the observation. With each label
/// a `SmallVec` behind a `Vec` per state, every test branches on inline-or-heap and chases a
/// pointer; compiled to wasm by Cranelift, that loop ran 2.5× slower than native. Fixed-width
/// labels in one array are tested a block at a time with vector operations.
#[derive(Clone, Debug, Default)]
struct EdgeScan {
    /// The edges of state `s` are `start[s]..start[s + 1]`.
    start: Vec<u32>,
    /// Words per label: 1, 2, 4, or the longest label's width beyond that (then the arrays are
    /// empty).
    width: usize,
    /// `width` words per edge, zero-padded.
    labels: Vec<u64>,
    /// The target of each edge; [`PADDING`] for the filler edges.
    targets: Vec<StateId>,
    /// How many states one step can put at most, from one active state (it stays, and follows
    /// each of its edges) and from all of them.
    most_per_state: usize,
    most_in_all: usize,
}

/// The target of the filler edges that round each state's edge list up to a whole number of
/// blocks of 4: never pushed. Their labels are all ones, so they rarely even match (only an
/// observation holding every proposition of the label's words), and a match is dropped when its
/// target is pushed. A few dead edges cost less than the scalar loop over the last 1–3 edges
/// that they replace: inside wasm every loop iteration pays a deadline check.
const PADDING: StateId = StateId::MAX;

impl EdgeScan {
    fn new(edges: &[Vec<(BitSet, StateId)>]) -> EdgeScan {
        let widest = edges
            .iter()
            .flatten()
            .map(|(label, _)| label.words().len())
            .max()
            .unwrap_or(0);
        let most_per_state = 1 + edges.iter().map(Vec::len).max().unwrap_or(0);
        let most_in_all = edges.len() + edges.iter().map(Vec::len).sum::<usize>();
        let width = match widest {
            0 | 1 => 1,
            2 => 2,
            3 | 4 => 4,
            n => n,
        };
        if width > 4 {
            // Wider labels take the general path, which reads the machine's own edges.
            return EdgeScan {
                width,
                most_per_state,
                most_in_all,
                ..EdgeScan::default()
            };
        }
        let count = edges.iter().map(Vec::len).sum::<usize>();
        let mut scan = EdgeScan {
            start: Vec::with_capacity(edges.len() + 1),
            width,
            labels: Vec::with_capacity(count * width),
            targets: Vec::with_capacity(count),
            most_per_state,
            most_in_all,
        };
        scan.start.push(0);
        for out in edges {
            for (label, to) in out {
                let words = label.words();
                scan.labels.extend_from_slice(words);
                scan.labels
                    .extend(std::iter::repeat_n(0, width - words.len()));
                scan.targets.push(*to);
            }
            let filler = out.len().next_multiple_of(4) - out.len();
            scan.labels
                .extend(std::iter::repeat_n(u64::MAX, filler * width));
            scan.targets.extend(std::iter::repeat_n(PADDING, filler));
            scan.start.push(scan.targets.len() as u32);
        }
        scan
    }

    /// The labels (`N` words each, `N` being the scan's width) and targets of the edges of
    /// `state`, with the filler edges: a multiple of 4.
    #[inline(always)]
    fn edges<const N: usize>(&self, state: StateId) -> (&[u64], &[StateId]) {
        // Indexed, not `get`: the active states and the ranges are the machine's own, and the
        // checks compile to one comparison each, where `get` adds selects.
        let s = state as usize;
        let (lo, hi) = (self.start[s] as usize, self.start[s + 1] as usize);
        (&self.labels[lo * N..hi * N], &self.targets[lo..hi])
    }
}

/// The targets of the matching edges with the largest label ([`MatchMode::MostSpecific`]).
#[inline(never)]
fn push_most_specific(out: &[(BitSet, StateId)], observed: &[u64], next: &mut impl Successors) {
    let best = out
        .iter()
        .filter(|(l, _)| contained(l, observed))
        .map(|(l, _)| l.len())
        .max();
    if let Some(best) = best {
        for (label, to) in out {
            if label.len() == best && contained(label, observed) {
                next.put(*to);
            }
        }
    }
}

/// Calls `hit(j, target)` for every edge `j` whose label (exactly `N` words: 1, 2 or 4) lies
/// inside `seen`, in order; the edges come in whole blocks of 4 (with filler, see [`PADDING`]).
///
/// Edges are tested a block at a time without a branch, two words per 128-bit operation (SSE2
/// natively, simd128 in wasm), giving a bitmask of matches; only the (rare) matches branch. The
/// per-iteration overhead a wasm engine adds to each loop (the deadline check, the address
/// arithmetic) is then paid per block, not per edge. Blocks of 16 or 8 cover long edge lists
/// (a start state may have hundreds), then one block of 8 and one of 4 the rest.
#[inline(always)]
fn for_each_hit<const N: usize>(
    labels: &[u64],
    targets: &[StateId],
    seen: &[u64; N],
    mut hit: impl FnMut(usize, StateId),
) {
    // Most states have a few edges (a trie's inner states one or two, accepting states none):
    // the loop over blocks is set up only when there are some. One-word labels go 16 at a
    // time (8 vectors, which fit the registers with room to spare), wider ones 8.
    let mut done = 0;
    if N == 1 && targets.len() >= 16 {
        done = scan_blocks::<N, 16>(labels, targets, seen, &mut hit);
    } else if N > 1 && targets.len() >= 8 {
        done = scan_blocks::<N, 8>(labels, targets, seen, &mut hit);
    }
    if N == 1 && targets.len() >= done + 8 {
        scan_block::<N, 8>(labels, targets, done, seen, &mut hit);
        done += 8;
    }
    if targets.len() >= done + 4 {
        scan_block::<N, 4>(labels, targets, done, seen, &mut hit);
    }
}

/// Tests the block of `B` edges from edge `from`.
#[inline(always)]
fn scan_block<const N: usize, const B: usize>(
    labels: &[u64],
    targets: &[StateId],
    from: usize,
    seen: &[u64; N],
    hit: &mut impl FnMut(usize, StateId),
) {
    if let (Some(block), Some(Ok(to))) = (
        labels.get(from * N..(from + B) * N),
        targets.get(from..from + B).map(<&[StateId; B]>::try_from),
    ) {
        report_hits(block_hits::<N, B>(block, seen), from, to, hit);
    }
}

/// Tests the edges in whole blocks of `B`; returns the first edge not tested.
#[inline(always)]
fn scan_blocks<const N: usize, const B: usize>(
    labels: &[u64],
    targets: &[StateId],
    seen: &[u64; N],
    hit: &mut impl FnMut(usize, StateId),
) -> usize {
    let blocks = labels.chunks_exact(N * B).zip(targets.chunks_exact(B));
    let mut tested = 0;
    for (labels, targets) in blocks {
        if let Ok(targets) = <&[StateId; B]>::try_from(targets) {
            report_hits(block_hits::<N, B>(labels, seen), tested, targets, hit);
        }
        tested += B;
    }
    tested
}

/// Calls `hit(from + j, targets[j])` for every bit `j` of `hits` (`B` bits at most), except
/// for the filler.
#[inline(always)]
fn report_hits<const B: usize>(
    mut hits: u32,
    from: usize,
    targets: &[StateId; B],
    hit: &mut impl FnMut(usize, StateId),
) {
    while hits != 0 {
        let j = hits.trailing_zeros() as usize % B;
        if targets[j] != PADDING {
            hit(from + j, targets[j]);
        }
        hits &= hits - 1;
    }
}

/// Whether `label` lies inside the set of the words `observed` (trailing zero words allowed).
#[inline(always)]
fn contained(label: &BitSet, observed: &[u64]) -> bool {
    // A label has no trailing zero words, so a longer label has a member beyond `observed`.
    label.words().len() <= observed.len() && inside(label.words(), observed)
}

/// Whether `label` (its words) lies inside `seen`.
#[inline(always)]
fn inside(label: &[u64], seen: &[u64]) -> bool {
    label.iter().zip(seen).all(|(l, s)| l & !s == 0)
}

/// Bit `j` set iff label `j` of the block (`B` labels of `N` words each) lies inside `seen`.
///
/// Each label's words are masked with the words outside `seen`, then the vectors are narrowed
/// with saturation (which keeps a pair of bytes zero or non-zero, as one byte) until each label
/// is one byte, so that one comparison with zero and one bitmask give the hits of the block.
/// For 8 one-word labels: 4 masks, 4 narrowings, one comparison and one bitmask, against 4
/// comparisons and bitmasks and the scalar code to gather them.
#[inline(always)]
fn block_hits<const N: usize, const B: usize>(labels: &[u64], seen: &[u64; N]) -> u32 {
    let pair = |i: usize| u64x2::new([labels[i], labels[i + 1]]);
    let bytes = |v: u64x2| -> i8x16 { cast(v) };
    let narrow = |a: i8x16, b: i8x16| {
        let (a, b): (i16x8, i16x8) = (cast(a), cast(b));
        i8x16::from_i16x16_saturate(cast([a, b]))
    };
    // One vector per two labels (one word each) or per label (wider), zero iff inside.
    let mut vectors = [i8x16::ZERO; B];
    let count = if N == 1 { B / 2 } else { B };
    match N {
        1 => {
            let outside = u64x2::splat(!seen[0]);
            for (k, v) in vectors.iter_mut().enumerate().take(count) {
                *v = bytes(pair(2 * k) & outside);
            }
        }
        2 => {
            let outside = u64x2::new([!seen[0], !seen[1 % N]]);
            for (j, v) in vectors.iter_mut().enumerate() {
                *v = bytes(pair(2 * j) & outside);
            }
        }
        _ => {
            let low = u64x2::new([!seen[0], !seen[1 % N]]);
            let high = u64x2::new([!seen[2 % N], !seen[3 % N]]);
            for (j, v) in vectors.iter_mut().enumerate() {
                *v = bytes((pair(4 * j) & low) | (pair(4 * j + 2) & high));
            }
        }
    }
    // Pairwise into one vector, then that one with itself, until a label is one byte.
    let (mut count, mut per_label) = (count, if N == 1 { 8 } else { 16 });
    while count > 1 {
        for k in 0..count / 2 {
            vectors[k] = narrow(vectors[2 * k], vectors[2 * k + 1]);
        }
        (count, per_label) = (count / 2, per_label / 2);
    }
    let mut last = vectors[0];
    while per_label > 1 {
        last = narrow(last, last);
        per_label /= 2;
    }
    last.simd_eq(i8x16::ZERO).to_bitmask() & ((1 << B) - 1)
}

/// Whether a state stays active whatever is observed: entries and absorbing states.
fn stays(info: &StateInfo) -> bool {
    info.entry || matches!(info.kind, StateKind::Accepting | StateKind::Violation)
}

const UNREACHABLE: u32 = u32::MAX;

/// Edges as `(interned label, target)`, all states' in one vector.
struct EdgeTable {
    /// Where each state's edges begin in `edges`, and one past the last state's end.
    starts: Vec<usize>,
    edges: Vec<(u32, StateId)>,
}

impl std::ops::Index<usize> for EdgeTable {
    type Output = [(u32, StateId)];
    fn index(&self, state: usize) -> &[(u32, StateId)] {
        &self.edges[self.starts[state]..self.starts[state + 1]]
    }
}

/// Collects states and edges, then finishes them into a [`Machine`].
#[derive(Clone, Debug, Default)]
pub struct MachineBuilder {
    /// The states so far.
    pub states: Vec<StateInfo>,
    /// The edges so far, as `(from, label, to)`.
    pub edges: Vec<(StateId, BitSet, StateId)>,
}

impl MachineBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a state and returns its id.
    pub fn add_state(&mut self, info: StateInfo) -> StateId {
        self.states.push(info);
        (self.states.len() - 1) as StateId
    }

    /// Adds an edge.
    pub fn add_edge(&mut self, from: StateId, label: BitSet, to: StateId) {
        self.edges.push((from, label, to));
    }

    /// Checks the structure, without the tracker's tables: for a machine that is only minimised
    /// (tracking it would find no edge).
    fn finish_structure(self) -> Result<Machine, String> {
        let n = self.states.len();
        if n >= PADDING as usize {
            return Err(format!("{n} states are more than a machine can number"));
        }
        let tracks = self
            .states
            .iter()
            .map(|s| s.track as usize + 1)
            .max()
            .unwrap_or(0);
        let mut starts = vec![None; tracks];
        for (id, s) in self.states.iter().enumerate() {
            if s.kind == StateKind::Start {
                let slot = &mut starts[s.track as usize];
                if slot.is_some() {
                    return Err(format!("track {} has two start states", s.track));
                }
                *slot = Some(id as StateId);
            }
        }
        let starts = starts
            .into_iter()
            .enumerate()
            .map(|(t, s)| s.ok_or_else(|| format!("track {t} has no start state")))
            .collect::<Result<Vec<_>, _>>()?;
        if starts.is_empty() {
            return Err("a machine needs a start state".into());
        }
        let mut edges: Vec<Vec<(BitSet, StateId)>> = vec![Vec::new(); n];
        for (from, label, to) in self.edges {
            if from as usize >= n || to as usize >= n {
                return Err(format!(
                    "edge {from} -> {to} names a state that does not exist"
                ));
            }
            if self.states[from as usize].track != self.states[to as usize].track {
                return Err(format!("edge {from} -> {to} crosses tracks"));
            }
            edges[from as usize].push((label, to));
        }
        for out in &mut edges {
            out.sort();
            out.dedup();
        }
        let mut states = self.states;
        // A start is an entry by definition; the flag keeps the step function branch-free.
        for &s in &starts {
            states[s as usize].entry = true;
        }
        Ok(Machine {
            states,
            edges,
            starts,
            distance: Vec::new(),
            commit_scope: HashMap::new(),
            scan: EdgeScan::new(&[]),
            compact: None,
        })
    }

    /// Checks the structure and computes the tracker's tables. Each track must have exactly one
    /// start state, and the tracks must be numbered from 0 without gaps.
    pub fn finish(self) -> Result<Machine, String> {
        Ok(self.finish_structure()?.tabulated())
    }
}

impl Machine {
    /// Builds the machine of Algorithm 1 from positive and negative core paths: one trie per
    /// label under a shared start, self-loops on intermediate stages, then minimisation.
    pub fn from_core_paths<'a>(
        positive: impl IntoIterator<Item = &'a [BitSet]>,
        negative: impl IntoIterator<Item = &'a [BitSet]>,
    ) -> Machine {
        let trie = Self::trie_structure(positive, negative);
        if trie.is_compressed_trie() {
            trie.minimised_trie()
        } else {
            trie.minimised()
        }
    }

    /// The unminimised trie machine (exposed so tests can check that minimisation preserves
    /// outcomes).
    pub fn trie<'a>(
        positive: impl IntoIterator<Item = &'a [BitSet]>,
        negative: impl IntoIterator<Item = &'a [BitSet]>,
    ) -> Machine {
        Self::trie_structure(positive, negative).tabulated()
    }

    /// The tracker's tables, computed once the structure is final.
    fn tabulated(mut self) -> Machine {
        self.scan = EdgeScan::new(&self.edges);
        self.distance = self.compute_distances();
        self.commit_scope = self.compute_commit_scopes();
        self.compact = Compact::new(&self);
        self
    }

    /// The trie's structure only: minimisation reads its states and edges, never its tables.
    fn trie_structure<'a>(
        positive: impl IntoIterator<Item = &'a [BitSet]>,
        negative: impl IntoIterator<Item = &'a [BitSet]>,
    ) -> Machine {
        let mut b = MachineBuilder::new();
        let info = |kind| StateInfo {
            kind,
            track: 0,
            phase: 0,
            entry: false,
        };
        let start = b.add_state(info(StateKind::Start));
        let accept = b.add_state(info(StateKind::Accepting));
        let violate = b.add_state(info(StateKind::Violation));
        // The children of each trie node by label, indexed by node: a long path then costs no
        // hashing, and its nodes sit next to each other in memory.
        let mut children: Vec<SmallVec<[(&BitSet, StateId); 1]>> = vec![SmallVec::new(); 3];
        for (paths, leaf) in [
            (positive.into_iter().collect::<Vec<_>>(), accept),
            (negative.into_iter().collect::<Vec<_>>(), violate),
        ] {
            // Each label has a trie of its own under the shared start.
            children[start as usize].clear();
            for path in paths {
                let Some((last, stages)) = path.split_last() else {
                    continue;
                };
                let mut node = start;
                for label in stages {
                    let known = children[node as usize]
                        .iter()
                        .find(|(l, _)| *l == label)
                        .map(|&(_, child)| child);
                    node = match known {
                        Some(child) => child,
                        None => {
                            let stage = b.add_state(info(StateKind::Stage));
                            b.add_edge(node, label.clone(), stage);
                            b.add_edge(stage, label.clone(), stage);
                            children[node as usize].push((label, stage));
                            children.push(SmallVec::new());
                            stage
                        }
                    };
                }
                b.add_edge(node, last.clone(), leaf);
            }
        }
        // The builder's invariants hold by construction: one start, edges within track 0.
        b.finish_structure()
            .unwrap_or_else(|e| unreachable!("trie construction: {e}"))
    }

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

    /// The active set after observing `observed` from `active`. Callers feed compressed traces:
    /// observing a state equal to the previous one again could move a stage a second time.
    pub fn step(&self, active: &[StateId], observed: &BitSet, mode: MatchMode) -> ActiveSet {
        let mut next = ActiveSet::new();
        self.step_into(active, observed, mode, &mut next);
        next
    }

    /// Like [`step`](Self::step), writing into `next` (cleared first) so that a caller can reuse
    /// one buffer instead of allocating per observation.
    pub fn step_into(
        &self,
        active: &[StateId],
        observed: &BitSet,
        mode: MatchMode,
        next: &mut ActiveSet,
    ) {
        next.clear();
        if let (Some(compact), MatchMode::AllMatching) = (&self.compact, mode) {
            let seen = observed.words().first().copied().unwrap_or(0);
            from_bits(compact.step(to_bits(active), seen), next);
            return;
        }
        self.follow(active, observed.words(), mode, next);
        let kept = self.tidy(next);
        next.truncate(kept);
    }

    /// Like [`step_into`](Self::step_into), into `room` (resized as needed, never shrunk):
    /// returns how many of its slots the next active set fills. The tracker's path: the step
    /// writes into room reserved in advance, so that no push can grow a buffer inside the loops.
    fn step_into_room(
        &self,
        active: &[StateId],
        observed: &[u64],
        mode: MatchMode,
        room: &mut Vec<StateId>,
    ) -> usize {
        // Each active state stays at most once and follows each of its edges at most once, and
        // an active set has no repeats. (Bounds known in advance: a sum over the active states
        // would be one more loop per step.)
        let most = (active.len() * self.scan.most_per_state).min(self.scan.most_in_all);
        if room.len() < most {
            room.resize(most, 0);
        }
        let mut next = Room {
            slots: room,
            filled: 0,
        };
        self.follow(active, observed, mode, &mut next);
        let filled = next.filled;
        room.get_mut(..filled).map_or(0, |next| self.tidy(next))
    }

    /// Puts the targets of the edges `active` follows on `observed`, and the states that stay,
    /// in any order and possibly repeated.
    #[inline(always)]
    fn follow(
        &self,
        active: &[StateId],
        observed: &[u64],
        mode: MatchMode,
        next: &mut impl Successors,
    ) {
        // Dispatched once per step, not per state, so that each loop is compiled for one label
        // width.
        match (mode, self.scan.width) {
            (MatchMode::AllMatching, 1) => self.follow_all::<1>(active, observed, next),
            (MatchMode::AllMatching, 2) => self.follow_all::<2>(active, observed, next),
            (MatchMode::AllMatching, 4) => self.follow_all::<4>(active, observed, next),
            (MatchMode::MostSpecific, 1) => self.follow_most_specific::<1>(active, observed, next),
            (MatchMode::MostSpecific, 2) => self.follow_most_specific::<2>(active, observed, next),
            (MatchMode::MostSpecific, 4) => self.follow_most_specific::<4>(active, observed, next),
            _ => self.follow_any_width(active, observed, mode, next),
        }
    }

    /// Makes the states `follow` put an active set: sorted, without repeats, committed. Returns
    /// how many lead `next`.
    #[inline(always)]
    fn tidy(&self, next: &mut [StateId]) -> usize {
        // Sorts and drops repeats in one pass, an insertion sort that appends in the common
        // case: the states come mostly in order (the active set is sorted, and a trie's edges
        // lead to later states). Inside wasm, each loop iteration pays a deadline check.
        let mut kept = 0usize;
        for i in 0..next.len() {
            let s = next[i];
            match kept.checked_sub(1).map(|last| next[last]) {
                Some(last) if s == last => {}
                Some(last) if s < last => {
                    if let Err(at) = next[..kept].binary_search(&s) {
                        next.copy_within(at..kept, at + 1);
                        next[at] = s;
                        kept += 1;
                    }
                }
                _ => {
                    next[kept] = s;
                    kept += 1;
                }
            }
        }
        match next.get_mut(..kept) {
            Some(next) if !self.commit_scope.is_empty() => self.commit(next),
            _ => kept,
        }
    }

    /// Whether `state` stays active whatever is observed.
    #[inline(always)]
    fn stays(&self, state: StateId) -> bool {
        self.states.get(state as usize).is_some_and(stays)
    }

    /// Follows the edges of every active state whose labels are `N` words wide: the states that
    /// stay, then what `follow` pushes for the state's edges.
    #[inline(always)]
    fn follow_fixed<const N: usize, S: Successors>(
        &self,
        active: &[StateId],
        observed: &[u64],
        next: &mut S,
        follow: impl Fn(&[u64], &[StateId], &[u64; N], &mut S),
    ) {
        // Word by word: a slice copy would be a `memory.copy` call inside wasm.
        let seen: [u64; N] = std::array::from_fn(|i| observed.get(i).copied().unwrap_or(0));
        for &s in active {
            if self.stays(s) {
                next.put(s);
            }
            let (labels, targets) = self.scan.edges::<N>(s);
            follow(labels, targets, &seen, next);
        }
    }

    /// [`MatchMode::AllMatching`] for labels of `N` words.
    #[inline(always)]
    fn follow_all<const N: usize>(
        &self,
        active: &[StateId],
        observed: &[u64],
        next: &mut impl Successors,
    ) {
        self.follow_fixed::<N, _>(active, observed, next, |labels, targets, seen, next| {
            for_each_hit::<N>(labels, targets, seen, |_, to| next.put(to));
        });
    }

    /// [`MatchMode::MostSpecific`] for labels of `N` words: per state, the matching edges with
    /// the most propositions.
    #[inline(never)]
    fn follow_most_specific<const N: usize>(
        &self,
        active: &[StateId],
        observed: &[u64],
        next: &mut impl Successors,
    ) {
        self.follow_fixed::<N, _>(active, observed, next, |labels, targets, seen, next| {
            let size = |j: usize| {
                labels
                    .get(j * N..(j + 1) * N)
                    .map_or(0, |l| l.iter().map(|w| w.count_ones()).sum::<u32>())
            };
            let mut best = None;
            for_each_hit::<N>(labels, targets, seen, |j, _| best = best.max(Some(size(j))));
            if let Some(best) = best {
                for_each_hit::<N>(labels, targets, seen, |j, to| {
                    if size(j) == best {
                        next.put(to);
                    }
                });
            }
        });
    }

    /// Either mode, for labels of any width: the general path, off the hot one.
    #[inline(never)]
    fn follow_any_width(
        &self,
        active: &[StateId],
        observed: &[u64],
        mode: MatchMode,
        next: &mut impl Successors,
    ) {
        for &s in active {
            if self.stays(s) {
                next.put(s);
            }
            let out = &self.edges[s as usize];
            match mode {
                MatchMode::AllMatching => {
                    for (label, to) in out {
                        if contained(label, observed) {
                            next.put(*to);
                        }
                    }
                }
                MatchMode::MostSpecific => push_most_specific(out, observed, next),
            }
        }
    }

    /// Drops, per track, the states that the latest active entry cannot reach. Out of line: it
    /// runs only for concatenations, and inlined it made `step_into` too large for Cranelift
    /// (the wasm compiler) to keep the common path in registers.
    #[inline(never)]
    fn commit(&self, next: &mut [StateId]) -> usize {
        let mut kept = next.len();
        for track in 0..self.starts.len() as u16 {
            let live = &next[..kept];
            let latest = live
                .iter()
                .filter(|&&s| {
                    let i = self.states[s as usize];
                    i.track == track && i.entry
                })
                .map(|&s| self.states[s as usize].phase)
                .max();
            let Some(phase) = latest.filter(|&p| p > 0) else {
                continue;
            };
            let scopes: Vec<&BitSet> = live
                .iter()
                .filter(|&&s| {
                    let i = self.states[s as usize];
                    i.track == track && i.entry && i.phase == phase
                })
                .filter_map(|s| self.commit_scope.get(s))
                .collect();
            let stays = |s: StateId| {
                let i = self.states[s as usize];
                i.track != track
                    || i.kind == StateKind::Violation
                    || scopes.iter().any(|scope| scope.contains(s))
            };
            // In place, keeping the order (a `retain` on a slice).
            let mut write = 0;
            for read in 0..kept {
                let s = next[read];
                if stays(s) {
                    next[write] = s;
                    write += 1;
                }
            }
            kept = write;
        }
        kept
    }

    /// The outcome of an active set: violation if any violation state is active, else success if
    /// an accepting state of the verb (track 0) is, else incomplete.
    pub fn outcome(&self, active: &[StateId]) -> Outcome {
        let mut accepted = false;
        for &s in active {
            let i = self.states[s as usize];
            match i.kind {
                StateKind::Violation => return Outcome::Violation,
                StateKind::Accepting if i.track == 0 => accepted = true,
                _ => {}
            }
        }
        if accepted {
            Outcome::Success
        } else {
            Outcome::Incomplete
        }
    }

    /// The heuristic Φ of an active set: `None` (infinite) once a violation state is active,
    /// else the fewest edges from any active state of the verb to acceptance along paths that
    /// avoid violation. 0 exactly at success.
    ///
    /// The spec's fallback for active sets that cannot reach acceptance ("the start's distance
    /// plus one") is covered without the extra step: our start state is always active, so the
    /// minimum already includes the start's distance. This keeps Φ admissible and consistent
    /// (Φ(S) ≤ Φ(S') + 1), which A* relies on. Φ is `None` also when the machine has no path to
    /// acceptance at all (no positive example yet).
    pub fn heuristic(&self, active: &[StateId]) -> Heuristic {
        let mut best = UNREACHABLE;
        for &s in active {
            let i = self.states[s as usize];
            if i.kind == StateKind::Violation {
                return None;
            }
            if i.track == 0 {
                best = best.min(self.distance[s as usize]);
            }
        }
        (best != UNREACHABLE).then_some(best)
    }

    /// The distance of one state to acceptance (`None` if it cannot get there).
    pub fn distance(&self, state: StateId) -> Option<u32> {
        let d = self.distance[state as usize];
        (d != UNREACHABLE).then_some(d)
    }

    /// Tracks a whole trace from the initial active set and returns the final outcome. A state
    /// equal to its predecessor is skipped, as in a compressed trace.
    pub fn run<'a>(&self, trace: impl IntoIterator<Item = &'a BitSet>, mode: MatchMode) -> Outcome {
        let mut tracker = Tracker::start(self, mode);
        for observed in trace {
            tracker.observe(observed);
        }
        tracker.outcome()
    }

    fn compute_distances(&self) -> Vec<u32> {
        let n = self.states.len();
        let mut reverse: Vec<Vec<StateId>> = vec![Vec::new(); n];
        for (from, out) in self.edges.iter().enumerate() {
            for &(_, to) in out {
                if to as usize != from {
                    reverse[to as usize].push(from as StateId);
                }
            }
        }
        let mut distance = vec![UNREACHABLE; n];
        let mut queue = VecDeque::new();
        for (id, s) in self.states.iter().enumerate() {
            if s.track == 0 && s.kind == StateKind::Accepting {
                distance[id] = 0;
                queue.push_back(id as StateId);
            }
        }
        while let Some(s) = queue.pop_front() {
            let d = distance[s as usize];
            for &p in &reverse[s as usize] {
                let info = self.states[p as usize];
                // Paths through a violation (or out of acceptance) do not count.
                if distance[p as usize] == UNREACHABLE
                    && !matches!(info.kind, StateKind::Violation | StateKind::Accepting)
                {
                    distance[p as usize] = d + 1;
                    queue.push_back(p);
                }
            }
        }
        distance
    }

    fn reachable_from(&self, from: StateId) -> BitSet {
        let mut seen = BitSet::new();
        let mut stack = vec![from];
        seen.insert(from);
        while let Some(s) = stack.pop() {
            for &(_, to) in &self.edges[s as usize] {
                if seen.insert(to) {
                    stack.push(to);
                }
            }
        }
        seen
    }

    fn compute_commit_scopes(&self) -> HashMap<StateId, BitSet> {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.entry && s.phase > 0)
            .map(|(id, _)| (id as StateId, self.reachable_from(id as StateId)))
            .collect()
    }

    /// Removes states that cannot matter (unreachable from a start, or unable to reach a state
    /// whose activity changes the outcome), then merges equivalent states: the coarsest
    /// partition such that merged states have the same description and, for every label, edges
    /// into the same classes (Moore-style partition refinement, which yields the minimal DFA on
    /// a deterministic machine and a bisimulation quotient on a nondeterministic one; both keep
    /// every trace's outcome). Starts are never merged with other states.
    pub fn minimised(&self) -> Machine {
        let keep = self.useful_states();
        let n = self.states.len();
        let edges = self.interned_edges(&keep);
        let live: Vec<usize> = (0..n).filter(|&s| keep.contains(s as StateId)).collect();

        let mut class = vec![u32::MAX; n];
        {
            let mut ids: HashMap<(StateInfo, Option<usize>), u32> = HashMap::new();
            for &s in &live {
                let info = self.states[s];
                // Each start in a class of its own.
                let key = (info, (info.kind == StateKind::Start).then_some(s));
                let next_id = ids.len() as u32;
                class[s] = *ids.entry(key).or_insert(next_id);
            }
        }
        let mut classes = live.iter().map(|&s| class[s]).max().map_or(0, |m| m + 1);
        loop {
            let mut ids: HashMap<(u32, Vec<(u32, u32)>), u32> = HashMap::new();
            let mut next = vec![u32::MAX; n];
            for &s in &live {
                let mut sig: Vec<(u32, u32)> = edges[s]
                    .iter()
                    .map(|&(l, to)| (l, class[to as usize]))
                    .collect();
                sig.sort_unstable();
                sig.dedup();
                let next_id = ids.len() as u32;
                next[s] = *ids.entry((class[s], sig)).or_insert(next_id);
            }
            let refined = ids.len() as u32;
            class = next;
            if refined == classes {
                break;
            }
            classes = refined;
        }

        self.quotient(&keep, &edges, &class)
    }

    /// Whether this is a trie of compressed core paths ([`Machine::trie`] of traces in which no
    /// two consecutive states are equal): every edge other than a self-loop leaves a stage or
    /// the start for a state created after it, a stage's label differs from its parent's, and
    /// the leaves have no edges. [`Machine::minimised_trie`] relies on exactly this.
    fn is_compressed_trie(&self) -> bool {
        let self_label: Vec<Option<&BitSet>> = self
            .edges
            .iter()
            .enumerate()
            .map(|(s, out)| out.iter().find(|(_, to)| *to as usize == s).map(|(l, _)| l))
            .collect();
        let is_leaf = |s: usize| {
            matches!(
                self.states[s].kind,
                StateKind::Accepting | StateKind::Violation
            )
        };
        self.starts.len() == 1
            && self.edges.iter().enumerate().all(|(from, out)| {
                if is_leaf(from) {
                    return out.is_empty();
                }
                out.iter().all(|(label, to)| {
                    let to = *to as usize;
                    if to == from {
                        return self.states[from].kind == StateKind::Stage;
                    }
                    let leaf = is_leaf(to);
                    (leaf || (to > from && self_label[to] == Some(label)))
                        && self.states[to].kind != StateKind::Start
                        && self_label[from] != Some(label)
                })
            })
    }

    /// [`Machine::minimised`] for a compressed trie, in one bottom-up pass instead of one
    /// refinement round per stage (which made learning a single trace quadratic in its length).
    ///
    /// Why it gives the same partition: in such a trie, bisimilar stages have the same height
    /// (the longest path of non-self-loop edges to a leaf). A parent and child cannot be
    /// bisimilar, since the child's label differs from the parent's self-loop label and matching
    /// that loop forces an ever-deeper chain; by induction on height, no pair of unequal heights
    /// is. So two stages of equal height are bisimilar exactly when they agree on their
    /// description, their self-loop label and the classes of their children: the signature
    /// below, computed level by level from the leaves up, each level's signatures sorted and
    /// equal runs made one class. `docs/verb-model.md` has the argument in full, and the
    /// property test `the_trie_pass_partitions_as_the_refinement` checks it.
    fn minimised_trie(&self) -> Machine {
        // Every stage of a trie reaches its leaf; a leaf matters when some path ends in it.
        let mut keep = BitSet::from_indices((0..self.states.len() as StateId).filter(|&s| {
            !matches!(
                self.states[s as usize].kind,
                StateKind::Accepting | StateKind::Violation
            )
        }));
        for out in &self.edges {
            for &(_, to) in out {
                keep.insert(to);
            }
        }
        let n = self.states.len();
        let edges = self.interned_edges(&keep);
        // A stage's self-loop, in a signature, points at this marker rather than a class.
        const ITSELF: u32 = u32::MAX - 1;
        const NOT_A_START: u32 = u32::MAX;
        // Leaves have no edges and every other child is created after its parent, so the leaves
        // and then the rest from the last created to the first come children first. Heights
        // follow in that order.
        let (leaves, inner): (Vec<usize>, Vec<usize>) = (0..n)
            .rev()
            .filter(|&s| keep.contains(s as StateId))
            .partition(|&s| edges[s].is_empty());
        let mut height = vec![0u32; n];
        for &s in &inner {
            height[s] = edges[s]
                .iter()
                .filter(|&&(_, to)| to as usize != s)
                .map(|&(_, to)| height[to as usize] + 1)
                .max()
                .unwrap_or(0);
        }
        // The states by height (a counting sort), so that each level is classified at once by
        // sorting its signatures: no map of every state, and a long chain, one state a level,
        // is walked in order.
        let levels = height.iter().max().map_or(0, |&h| h as usize + 1);
        let mut level_start = vec![0usize; levels + 1];
        for &s in leaves.iter().chain(&inner) {
            level_start[height[s] as usize + 1] += 1;
        }
        for h in 0..levels {
            level_start[h + 1] += level_start[h];
        }
        let mut by_height = vec![0usize; level_start[levels]];
        let mut fill = level_start.clone();
        for &s in leaves.iter().chain(&inner) {
            let h = height[s] as usize;
            by_height[fill[h]] = s;
            fill[h] += 1;
        }
        // A stage has its self-loop and usually one child: two edges, kept inline.
        type Signature = (StateInfo, u32, SmallVec<[(u32, u32); 2]>);
        let mut class = vec![u32::MAX; n];
        let mut classes = 0u32;
        let mut level: Vec<(Signature, usize)> = Vec::new();
        for h in 0..levels {
            level.clear();
            for &s in &by_height[level_start[h]..level_start[h + 1]] {
                let info = self.states[s];
                let mut sig: SmallVec<[(u32, u32); 2]> = edges[s]
                    .iter()
                    .map(|&(l, to)| {
                        let to = to as usize;
                        (l, if to == s { ITSELF } else { class[to] })
                    })
                    .collect();
                sig.sort_unstable();
                sig.dedup();
                let start = if info.kind == StateKind::Start {
                    s as u32
                } else {
                    NOT_A_START
                };
                level.push(((info, start, sig), s));
            }
            if level.len() > 1 {
                level.sort_unstable_by(|a, b| a.0.cmp(&b.0));
            }
            for (k, (sig, s)) in level.iter().enumerate() {
                if k == 0 || level[k - 1].0 != *sig {
                    classes += 1;
                }
                class[*s] = classes - 1;
            }
        }
        self.quotient(&keep, &edges, &class)
    }

    /// Each state's edges into kept states, with labels interned so that signatures compare
    /// numbers, not bitsets: one flat table, indexed by state.
    fn interned_edges(&self, keep: &BitSet) -> EdgeTable {
        let mut label_ids: FastMap<&BitSet, u32> = FastMap::default();
        let mut table = EdgeTable {
            starts: Vec::with_capacity(self.states.len() + 1),
            edges: Vec::with_capacity(self.states.len() * 2),
        };
        for out in &self.edges {
            table.starts.push(table.edges.len());
            for (label, to) in out.iter().filter(|(_, to)| keep.contains(*to)) {
                let next_id = label_ids.len() as u32;
                table
                    .edges
                    .push((*label_ids.entry(label).or_insert(next_id), *to));
            }
        }
        table.starts.push(table.edges.len());
        table
    }

    /// The machine of the classes of `class` over the kept states, numbered breadth-first from
    /// the starts.
    fn quotient(&self, keep: &BitSet, edges: &EdgeTable, class: &[u32]) -> Machine {
        // Number classes in breadth-first order from the starts, for readable output. Class
        // ids are dense, below the number of states.
        const UNNUMBERED: StateId = StateId::MAX;
        let mut order: Vec<StateId> = vec![UNNUMBERED; self.states.len()];
        let mut representative: Vec<usize> = Vec::new();
        let mut queue: VecDeque<usize> = self.starts.iter().map(|&s| s as usize).collect();
        for &s in &self.starts {
            order[class[s as usize] as usize] = representative.len() as StateId;
            representative.push(s as usize);
        }
        while let Some(s) = queue.pop_front() {
            for &(_, to) in &edges[s] {
                let c = class[to as usize] as usize;
                if order[c] == UNNUMBERED {
                    order[c] = representative.len() as StateId;
                    representative.push(to as usize);
                    queue.push_back(to as usize);
                }
            }
        }
        let mut b = MachineBuilder::new();
        for &r in &representative {
            b.add_state(self.states[r]);
        }
        for (new_from, &r) in representative.iter().enumerate() {
            for (label, to) in &self.edges[r] {
                if keep.contains(*to) {
                    let new_to = order[class[*to as usize] as usize];
                    if new_to != UNNUMBERED {
                        b.add_edge(new_from as StateId, label.clone(), new_to);
                    }
                }
            }
        }
        b.finish()
            .unwrap_or_else(|e| unreachable!("minimisation keeps every start: {e}"))
    }

    /// States reachable from a start that can reach a state that matters: acceptance of the verb
    /// or violation of any track. Starts and entries are always kept.
    fn useful_states(&self) -> BitSet {
        let n = self.states.len();
        let mut reachable = BitSet::new();
        for &s in &self.starts {
            reachable = reachable.union(&self.reachable_from(s));
        }
        let mut reverse: Vec<Vec<StateId>> = vec![Vec::new(); n];
        for (from, out) in self.edges.iter().enumerate() {
            for &(_, to) in out {
                reverse[to as usize].push(from as StateId);
            }
        }
        let mut useful = BitSet::new();
        let mut stack: Vec<StateId> = Vec::new();
        for (id, s) in self.states.iter().enumerate() {
            let matters = s.kind == StateKind::Violation
                || (s.kind == StateKind::Accepting && s.track == 0)
                || s.entry;
            if matters && useful.insert(id as StateId) {
                stack.push(id as StateId);
            }
        }
        while let Some(s) = stack.pop() {
            for &p in &reverse[s as usize] {
                if useful.insert(p) {
                    stack.push(p);
                }
            }
        }
        BitSet::from_indices(
            (0..n as StateId).filter(|&s| reachable.contains(s) && useful.contains(s)),
        )
    }

    /// Rewrites every label through `f` (used for role renaming under composition).
    pub fn map_labels(&self, mut f: impl FnMut(&BitSet) -> BitSet) -> Machine {
        let mut b = self.to_builder();
        for (_, label, _) in &mut b.edges {
            *label = f(label);
        }
        b.finish()
            .unwrap_or_else(|e| unreachable!("relabelling keeps structure: {e}"))
    }

    /// A builder holding this machine's states and edges.
    pub fn to_builder(&self) -> MachineBuilder {
        let mut b = MachineBuilder::new();
        b.states = self.states.clone();
        for (from, out) in self.edges.iter().enumerate() {
            for (label, to) in out {
                b.add_edge(from as StateId, label.clone(), *to);
            }
        }
        b
    }
}

/// Follows a trace through a machine one observation at a time, ignoring an observation equal
/// to the previous one (traces are compressed).
#[derive(Clone, Debug)]
pub struct Tracker<'m> {
    machine: &'m Machine,
    /// A compact machine's layout (in the all-matching mode): the active states are then the
    /// bits of `bits`, and the buffers below stay empty.
    compact: Option<&'m Compact>,
    bits: u64,
    /// The active states are `active[..filled]`; both buffers keep their largest length, so
    /// that a step writes into room already there.
    active: Vec<StateId>,
    filled: usize,
    scratch: Vec<StateId>,
    mode: MatchMode,
    last: Previous,
    /// Propositions from this index on are cleared from every observation.
    keep: usize,
    /// An observation's words once cleared, when that changes them.
    kept: Vec<u64>,
}

/// The previous observation's words, to ignore a repeat: up to 4 words kept inline and copied
/// and compared without a loop (inside wasm a copy of unknown length is a call to the engine's
/// `memory.copy`, and each loop iteration pays a deadline check), longer ones on the heap.
#[derive(Clone, Debug, Default)]
enum Previous {
    #[default]
    None,
    Short([u64; 4]),
    Long(Vec<u64>),
}

impl Previous {
    /// Whether `words` (trailing zero words allowed) are the previous observation's.
    #[inline(always)]
    fn is(&self, words: &[u64]) -> bool {
        match self {
            Previous::None => false,
            Previous::Short(own) if words.len() <= 4 => {
                (0..4).all(|i| own[i] == words.get(i).copied().unwrap_or(0))
            }
            Previous::Short(own) => same_words(own, words),
            Previous::Long(own) => same_words(own, words),
        }
    }

    /// Remembers `words` as the previous observation.
    #[inline(always)]
    fn set(&mut self, words: &[u64]) {
        if words.len() <= 4 {
            *self = Previous::Short(std::array::from_fn(|i| words.get(i).copied().unwrap_or(0)));
        } else {
            self.set_long(words);
        }
    }

    #[inline(never)]
    fn set_long(&mut self, words: &[u64]) {
        match self {
            Previous::Long(own) => {
                own.clear();
                own.extend_from_slice(words);
            }
            _ => *self = Previous::Long(words.to_vec()),
        }
    }
}

/// Whether two lists of words are the same set (trailing zero words allowed in either).
fn same_words(a: &[u64], b: &[u64]) -> bool {
    let (short, long) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    short.iter().zip(long).all(|(x, y)| x == y) && long[short.len()..].iter().all(|&w| w == 0)
}

impl<'m> Tracker<'m> {
    /// A tracker at the machine's initial active set.
    pub fn start(machine: &'m Machine, mode: MatchMode) -> Self {
        let initial = machine.initial();
        let compact = machine
            .compact
            .as_ref()
            .filter(|_| mode == MatchMode::AllMatching);
        let active = if compact.is_some() {
            Vec::new()
        } else {
            initial.to_vec()
        };
        Tracker {
            machine,
            compact,
            bits: to_bits(&initial),
            filled: active.len(),
            active,
            scratch: Vec::new(),
            mode,
            last: Previous::None,
            keep: usize::MAX,
            kept: Vec::new(),
        }
    }

    /// Observes one relational state.
    pub fn advance(&mut self, observed: &BitSet) -> Outcome {
        self.observe(observed);
        self.outcome()
    }

    /// Observes one relational state without computing the outcome (for callers that need
    /// only the last one).
    #[inline(always)]
    pub fn observe(&mut self, observed: &BitSet) {
        self.observe_words(observed.words());
    }

    /// Observes the relational state whose 64-bit words are `words` (trailing zero words
    /// allowed): what [`observe`](Self::observe) does, without building the set first. For
    /// callers that receive states packed as words, such as a plugin's tracking call.
    #[inline(always)]
    pub fn observe_words(&mut self, words: &[u64]) {
        if self.keep < words.len().saturating_mul(64) {
            let mut kept = std::mem::take(&mut self.kept);
            kept.clear();
            kept.extend(words_below(words, self.keep));
            self.observe_kept(&kept);
            self.kept = kept;
        } else {
            self.observe_kept(words);
        }
    }

    /// Drops the propositions from index `propositions` on from every observation: for callers
    /// whose numbering has propositions the verb never declared (a plugin's host), which a
    /// step must not tell apart from the observation without them.
    pub fn ignoring_from(mut self, propositions: usize) -> Self {
        self.keep = propositions;
        self
    }

    /// Observes each `stride`-word chunk of `packed` in turn (the last may be shorter), as
    /// [`observe_words`](Self::observe_words) does: for callers that receive a whole trace
    /// packed as words, such as a plugin's tracking call.
    pub fn observe_stream(&mut self, packed: &[u64], stride: usize) {
        match self.compact {
            // One word per observation is the usual case, compiled apart: no other words to
            // compare and mask.
            Some(compact) if stride == 1 => {
                self.observe_stream_compact::<1>(compact, packed.iter().map(std::slice::from_ref))
            }
            Some(compact) if stride <= 4 => {
                self.observe_stream_compact::<4>(compact, packed.chunks(stride))
            }
            _ if stride > 0 => packed
                .chunks(stride)
                .for_each(|words| self.observe_words(words)),
            _ => {}
        }
    }

    /// [`observe_stream`](Self::observe_stream) on a compact machine, observations of up to `W`
    /// words, compiled apart for a tiny machine.
    fn observe_stream_compact<'a, const W: usize>(
        &mut self,
        compact: &Compact,
        observations: impl IntoIterator<Item = &'a [u64]>,
    ) {
        if compact.tiny() {
            self.observe_stream_sized::<W, true>(compact, observations)
        } else {
            self.observe_stream_sized::<W, false>(compact, observations)
        }
    }

    /// [`observe_stream_compact`](Self::observe_stream_compact): the active set, the previous
    /// observation and the mask stay in locals (inside wasm the tracker is in linear memory,
    /// so each field would be a load and a store).
    #[inline(never)]
    fn observe_stream_sized<'a, const W: usize, const TINY: bool>(
        &mut self,
        compact: &Compact,
        observations: impl IntoIterator<Item = &'a [u64]>,
    ) {
        let keep: [u64; W] = std::array::from_fn(|i| word_below(self.keep, i));
        let (mut seen_before, mut previous) = match &self.last {
            Previous::None => (false, [0; W]),
            // Up to `W` words, or else unlike every observation of this stream.
            Previous::Short(words) if words[W..].iter().any(|&w| w != 0) => (false, [0; W]),
            Previous::Short(words) => (true, std::array::from_fn(|i| words[i])),
            Previous::Long(words) if words.iter().skip(W).any(|&w| w != 0) => (false, [0; W]),
            Previous::Long(words) => (
                true,
                std::array::from_fn(|i| words.get(i).copied().unwrap_or(0)),
            ),
        };
        let mut bits = self.bits;
        for words in observations {
            let now: [u64; W] =
                std::array::from_fn(|i| words.get(i).copied().unwrap_or(0) & keep[i]);
            // Word by word, not `now == previous`: that compares the arrays in memory, and
            // natively the vector loads then wait on the four stores just made.
            let change = (0..W).fold(0, |change, i| change | (now[i] ^ previous[i]));
            if !seen_before || change != 0 {
                bits = compact.step_sized::<TINY>(bits, now[0]);
            }
            (seen_before, previous) = (true, now);
        }
        self.bits = bits;
        if seen_before {
            self.last = Previous::Short(std::array::from_fn(|i| {
                previous.get(i).copied().unwrap_or(0)
            }));
        }
    }

    /// Observes words already cleared of the ignored propositions.
    #[inline(always)]
    fn observe_kept(&mut self, words: &[u64]) {
        if !self.last.is(words) {
            if let Some(compact) = self.compact {
                self.bits = compact.step(self.bits, words.first().copied().unwrap_or(0));
            } else {
                let active = self.active.get(..self.filled).unwrap_or(&[]);
                self.filled =
                    self.machine
                        .step_into_room(active, words, self.mode, &mut self.scratch);
                std::mem::swap(&mut self.active, &mut self.scratch);
            }
            self.last.set(words);
        }
    }

    /// The outcome so far.
    pub fn outcome(&self) -> Outcome {
        self.machine.outcome(&self.active())
    }

    /// The heuristic Φ of the current active set.
    pub fn heuristic(&self) -> Heuristic {
        self.machine.heuristic(&self.active())
    }

    /// The active states, sorted.
    pub fn active(&self) -> ActiveSet {
        if self.compact.is_some() {
            let mut active = ActiveSet::new();
            from_bits(self.bits, &mut active);
            active
        } else {
            self.active.get(..self.filled).unwrap_or(&[]).into()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(ix: &[u32]) -> BitSet {
        BitSet::from_indices(ix.iter().copied())
    }

    #[test]
    fn trie_shares_prefixes_and_minimises_suffixes() {
        let p1 = vec![s(&[0]), s(&[1]), s(&[2])];
        let p2 = vec![s(&[3]), s(&[1]), s(&[2])];
        let trie = Machine::trie([p1.as_slice(), p2.as_slice()], []);
        let min = trie.minimised();
        // start, A_p, A_n(pruned), two first stages, one shared second stage.
        assert!(min.state_count() < trie.state_count());
        assert_eq!(min.run(&p1, MatchMode::AllMatching), Outcome::Success);
        assert_eq!(min.run(&p2, MatchMode::AllMatching), Outcome::Success);
        assert_eq!(
            min.run(&[s(&[1]), s(&[2])], MatchMode::AllMatching),
            Outcome::Incomplete
        );
    }

    #[test]
    fn run_up_is_recognised_and_violation_wins() {
        let pos = vec![s(&[1]), s(&[2])];
        let neg = vec![s(&[2]), s(&[3])];
        let m = Machine::from_core_paths([pos.as_slice()], [neg.as_slice()]);
        let run = |t: &[BitSet]| m.run(t, MatchMode::AllMatching);
        assert_eq!(run(&[s(&[0]), s(&[0, 1]), s(&[2])]), Outcome::Success);
        assert_eq!(run(&[s(&[1]), s(&[2]), s(&[3])]), Outcome::Violation);
        let mut t = Tracker::start(&m, MatchMode::AllMatching);
        assert_eq!(t.heuristic(), Some(2));
        t.advance(&s(&[1]));
        assert_eq!(t.heuristic(), Some(1));
        t.advance(&s(&[2]));
        assert_eq!(t.heuristic(), Some(0));
        t.advance(&s(&[3]));
        assert_eq!(t.heuristic(), None);
    }

    /// A machine of `kinds.len()` states (state 0 the start) and the given one-word edges.
    fn small_machine(kinds: &[(u8, bool)], edges: &[(u32, u64, u32)]) -> Machine {
        let n = kinds.len() as u32;
        let mut b = MachineBuilder::new();
        for (s, &(kind, entry)) in kinds.iter().enumerate() {
            let kind = match (s, kind % 4) {
                (0, _) => StateKind::Start,
                (_, 0) => StateKind::Accepting,
                (_, 1) => StateKind::Violation,
                _ => StateKind::Stage,
            };
            b.add_state(StateInfo {
                kind,
                track: 0,
                phase: 0,
                entry,
            });
        }
        for &(from, label, to) in edges {
            b.add_edge(from % n, BitSet::from_words(&[label]), to % n);
        }
        b.finish().expect("a well-formed machine")
    }

    use proptest::strategy::Strategy;

    proptest::proptest! {
        /// The compact layout (active set as a bitmask) steps exactly as the general one, on
        /// machines up to its limits (64 states, 64 edges), both by `step` and by the tracker's
        /// stream, with propositions dropped from a point on.
        #[test]
        fn the_compact_layout_steps_as_the_general_one(
            // Tiny machines (up to 8 states and 16 edges, compiled apart) half the time.
            (kinds, edges) in (1usize..=64, 0usize..=64, proptest::bool::ANY).prop_flat_map(|(n, e, tiny)| {
                let (n, e) = if tiny { (n % 8 + 1, e % 17) } else { (n, e) };
                (
                    proptest::collection::vec((0u8..4, proptest::bool::ANY), n),
                    proptest::collection::vec((0u32..64, 0u64..16, 0u32..64, 0u32..64), e),
                )
            }),
            trace in proptest::collection::vec((0u64..64, proptest::bool::ANY), 1..40),
            keep in 0usize..80,
        ) {
            // Labels of a few of the low 8 propositions (`pick` selects them, `spread` moves
            // some higher), so that many edges match; observations repeat now and then.
            let edges: Vec<_> = edges
                .iter()
                .map(|&(from, pick, spread, to)| (from, pick << (spread % 8), to))
                .collect();
            let compact = small_machine(&kinds, &edges);
            proptest::prop_assert!(compact.compact.is_some());
            let mut general = compact.clone();
            general.compact = None;
            let observations: Vec<u64> = trace
                .iter()
                .scan(0, |last, &(bits, repeat)| {
                    *last = if repeat { *last } else { bits | bits << 7 };
                    Some(*last)
                })
                .collect();
            let mut active = compact.initial();
            let mut reference = general.initial();
            for &o in &observations {
                let observed = BitSet::from_words(&[o]);
                active = compact.step(&active, &observed, MatchMode::AllMatching);
                reference = general.step(&reference, &observed, MatchMode::AllMatching);
                proptest::prop_assert_eq!(&active, &reference);
            }
            // The stream, split in two calls, against the general tracker on the kept bits.
            let mut stream = Tracker::start(&compact, MatchMode::AllMatching).ignoring_from(keep);
            let mut each = Tracker::start(&general, MatchMode::AllMatching);
            let (head, tail) = observations.split_at(observations.len() / 2);
            stream.observe_stream(head, 1);
            stream.observe_stream(tail, 1);
            for &o in &observations {
                let kept = BitSet::from_indices((0..64).filter(|&i| o >> i & 1 == 1 && (i as usize) < keep));
                each.observe(&kept);
            }
            proptest::prop_assert_eq!(stream.active(), each.active());
        }

        /// The one-pass minimisation of a compressed trie gives the machine the refinement
        /// gives, state for state and edge for edge; an uncompressed path is not taken for one.
        #[test]
        fn the_trie_pass_partitions_as_the_refinement(
            positive in proptest::collection::vec(proptest::collection::vec(0u64..8, 1..7), 0..6),
            negative in proptest::collection::vec(proptest::collection::vec(0u64..8, 1..7), 0..4),
        ) {
            // Few propositions (3), so that paths share prefixes and suffixes and stages merge.
            let paths = |raw: &[Vec<u64>]| -> Vec<Vec<BitSet>> {
                raw.iter()
                    .map(|p| crate::Trace::new(p.iter().map(|&w| BitSet::from_words(&[w]))).states().to_vec())
                    .collect()
            };
            let (pos, neg) = (paths(&positive), paths(&negative));
            let trie = Machine::trie(pos.iter().map(Vec::as_slice), neg.iter().map(Vec::as_slice));
            proptest::prop_assert!(trie.is_compressed_trie());
            let (fast, refined) = (trie.minimised_trie(), trie.minimised());
            proptest::prop_assert_eq!(fast.states(), refined.states());
            for state in 0..refined.state_count() as StateId {
                proptest::prop_assert_eq!(fast.edges_from(state), refined.edges_from(state));
            }
            // A path with a repeated state is no compressed trie.
            let repeated = [BitSet::from_words(&[1]), BitSet::from_words(&[1]), BitSet::from_words(&[2])];
            let uncompressed = Machine::trie(pos.iter().map(Vec::as_slice).chain([&repeated[..]]), []);
            proptest::prop_assert!(!uncompressed.is_compressed_trie());
        }
    }
}
