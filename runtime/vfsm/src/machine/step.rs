//! One step of tracking on the general layout: following matching edges, tidying the active
//! set and committing to a later phase.

use super::*;

/// Where a step puts the states it reaches.
pub(super) trait Successors {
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
pub(super) struct Room<'a> {
    pub(super) slots: &'a mut [StateId],
    pub(super) filled: usize,
}

impl Successors for Room<'_> {
    #[inline(always)]
    fn put(&mut self, state: StateId) {
        self.slots[self.filled] = state;
        self.filled += 1;
    }
}

impl Machine {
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
    pub(super) fn step_into_room(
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
    pub(super) fn follow(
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
    pub(super) fn tidy(&self, next: &mut [StateId]) -> usize {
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
    pub(super) fn stays(&self, state: StateId) -> bool {
        self.states.get(state as usize).is_some_and(stays)
    }

    /// Follows the edges of every active state whose labels are `N` words wide: the states that
    /// stay, then what `follow` pushes for the state's edges.
    #[inline(always)]
    pub(super) fn follow_fixed<const N: usize, S: Successors>(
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
    pub(super) fn follow_all<const N: usize>(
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
    pub(super) fn follow_most_specific<const N: usize>(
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
    pub(super) fn follow_any_width(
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
    pub(super) fn commit(&self, next: &mut [StateId]) -> usize {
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
}
