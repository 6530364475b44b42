//! The compact layout: machines of at most 64 states and edges, tracked as bitmasks.

use super::*;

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
pub(super) struct Compact {
    /// Bit `s`: state `s` stays active whatever is observed.
    pub(super) stays: u64,
    /// For each group of 8 states (`8g..8g + 8`) and each subset of them (a byte, bit `i` for
    /// state `8g + i`), bit `e`: edge `e` leaves a state of the subset. A step looks the edges
    /// leaving the active states up a byte at a time, not state by state.
    pub(super) leaving: Vec<[u64; 256]>,
    /// One word per edge, padded to a multiple of 16 with filler edges, which leave no state.
    pub(super) labels: Vec<u64>,
    /// The target of each edge (0 for the filler).
    pub(super) targets: Vec<u8>,
}

/// Edges per block of the compact layout's test.
pub(super) const COMPACT_BLOCK: usize = 16;

impl Compact {
    pub(super) fn new(machine: &Machine) -> Option<Compact> {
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
    pub(super) fn step(&self, active: u64, seen: u64) -> u64 {
        if self.tiny() {
            self.step_sized::<true>(active, seen)
        } else {
            self.step_sized::<false>(active, seen)
        }
    }

    /// Whether the machine has at most 8 states and 16 edges (most learned verbs): one group
    /// of states, one block of edges.
    pub(super) fn tiny(&self) -> bool {
        self.leaving.len() == 1 && self.labels.len() == COMPACT_BLOCK
    }

    /// [`step`](Self::step), for a machine that is [`tiny`](Self::tiny) or not: compiled for
    /// a tiny one, the step has no loop and no lengths to keep (inside wasm, a loop's deadline
    /// check makes the code around it keep its values on the stack).
    #[inline(always)]
    pub(super) fn step_sized<const TINY: bool>(&self, active: u64, seen: u64) -> u64 {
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
    pub(super) fn later_blocks(labels: &[u64], live: u64, seen: u64) -> u64 {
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
pub(super) fn subset_unions(masks: &[u64]) -> Vec<[u64; 256]> {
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
pub(super) fn to_bits(active: &[StateId]) -> u64 {
    active
        .iter()
        .filter(|&&s| s < 64)
        .fold(0, |bits, &s| bits | 1 << s)
}

/// The states of a bitmask, in order.
pub(super) fn from_bits(mut bits: u64, into: &mut ActiveSet) {
    while bits != 0 {
        into.push(bits.trailing_zeros());
        bits &= bits - 1;
    }
}
