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
