//! Minimisation: the useful states, then partition refinement (level by level for a trie).

use super::*;

/// Edges as `(interned label, target)`, all states' in one vector.
pub(super) struct EdgeTable {
    /// Where each state's edges begin in `edges`, and one past the last state's end.
    pub(super) starts: Vec<usize>,
    pub(super) edges: Vec<(u32, StateId)>,
}

impl std::ops::Index<usize> for EdgeTable {
    type Output = [(u32, StateId)];
    fn index(&self, state: usize) -> &[(u32, StateId)] {
        &self.edges[self.starts[state]..self.starts[state + 1]]
    }
}

impl Machine {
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
    pub(super) fn is_compressed_trie(&self) -> bool {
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
    pub(super) fn minimised_trie(&self) -> Machine {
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
    pub(super) fn interned_edges(&self, keep: &BitSet) -> EdgeTable {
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
    pub(super) fn quotient(&self, keep: &BitSet, edges: &EdgeTable, class: &[u32]) -> Machine {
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
    pub(super) fn useful_states(&self) -> BitSet {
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
}
