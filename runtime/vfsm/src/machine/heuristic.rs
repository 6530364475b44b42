//! Outcomes, the heuristic Φ and the tables it reads (distances to acceptance, commit scopes).

use super::*;

pub(super) const UNREACHABLE: u32 = u32::MAX;

impl Machine {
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

    pub(super) fn compute_distances(&self) -> Vec<u32> {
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

    pub(super) fn reachable_from(&self, from: StateId) -> BitSet {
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

    pub(super) fn compute_commit_scopes(&self) -> HashMap<StateId, BitSet> {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.entry && s.phase > 0)
            .map(|(id, _)| (id as StateId, self.reachable_from(id as StateId)))
            .collect()
    }
}
