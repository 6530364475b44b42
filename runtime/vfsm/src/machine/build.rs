//! Building machines: the builder, the tries of Algorithm 1 and relabelling.

use super::*;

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

    /// A state of a learned verb (track 0, phase 0).
    pub(super) fn in_verb(kind: StateKind) -> StateInfo {
        StateInfo {
            kind,
            track: 0,
            phase: 0,
            entry: false,
        }
    }

    /// A learned verb's builder with its start, accepting and violation states.
    pub(super) fn verb_skeleton() -> (MachineBuilder, StateId, StateId, StateId) {
        let mut b = MachineBuilder::new();
        let start = b.add_state(Self::in_verb(StateKind::Start));
        let accept = b.add_state(Self::in_verb(StateKind::Accepting));
        let violate = b.add_state(Self::in_verb(StateKind::Violation));
        (b, start, accept, violate)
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
    pub(super) fn finish_structure(self) -> Result<Machine, String> {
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
    pub(super) fn tabulated(mut self) -> Machine {
        self.scan = EdgeScan::new(&self.edges);
        self.distance = self.compute_distances();
        self.commit_scope = self.compute_commit_scopes();
        self.compact = Compact::new(&self);
        self
    }

    /// The trie's structure only: minimisation reads its states and edges, never its tables.
    pub(super) fn trie_structure<'a>(
        positive: impl IntoIterator<Item = &'a [BitSet]>,
        negative: impl IntoIterator<Item = &'a [BitSet]>,
    ) -> Machine {
        let (mut b, start, accept, violate) = MachineBuilder::verb_skeleton();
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
                            let stage = b.add_state(MachineBuilder::in_verb(StateKind::Stage));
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

    /// The pattern graph of chains of bit patterns (the `signature` learner's machine): under a
    /// shared start, one stage per distinct pattern of each label's chains, an edge for each
    /// pattern that follows another in some chain (and a self-loop, so a stage may last), and
    /// each chain's last pattern leading to acceptance (violation for the negative chains).
    pub fn from_pattern_chains<'a>(
        positive: impl IntoIterator<Item = &'a [BitSet]>,
        negative: impl IntoIterator<Item = &'a [BitSet]>,
    ) -> Machine {
        let (mut b, start, accept, violate) = MachineBuilder::verb_skeleton();
        // Edges in the order the chains first show them (not by label, whose order depends on
        // how the propositions are numbered).
        let mut edges: Vec<(StateId, BitSet, StateId)> = Vec::new();
        let mut seen: std::collections::HashSet<(StateId, BitSet, StateId)> =
            std::collections::HashSet::new();
        let mut edge = |e: (StateId, BitSet, StateId)| {
            if seen.insert(e.clone()) {
                edges.push(e);
            }
        };
        for (chains, leaf) in [
            (positive.into_iter().collect::<Vec<_>>(), accept),
            (negative.into_iter().collect::<Vec<_>>(), violate),
        ] {
            // The stages of one label, by pattern.
            let mut stage_of: std::collections::HashMap<&BitSet, StateId> =
                std::collections::HashMap::new();
            for chain in chains {
                let Some((last, stages)) = chain.split_last() else {
                    continue;
                };
                let mut node = start;
                for pattern in stages {
                    let stage = *stage_of.entry(pattern).or_insert_with(|| {
                        let stage = b.add_state(MachineBuilder::in_verb(StateKind::Stage));
                        edge((stage, pattern.clone(), stage));
                        stage
                    });
                    edge((node, pattern.clone(), stage));
                    node = stage;
                }
                edge((node, last.clone(), leaf));
            }
        }
        for (from, label, to) in edges {
            b.add_edge(from, label, to);
        }
        // The builder's invariants hold by construction: one start, edges within track 0. Not
        // minimised: a stage per distinct pattern is already small, and minimisation would
        // number the states in an order that depends on how the propositions are numbered.
        b.finish()
            .unwrap_or_else(|e| unreachable!("pattern graph construction: {e}"))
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
