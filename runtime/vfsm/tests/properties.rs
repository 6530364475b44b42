//! Property tests for the invariants of `shared/spec/vfsm.md`.
//!
//! Generated positive traces use propositions 0..6; every state of a generated violation trace
//! also holds the marker proposition 6. So no negative core path can match inside a positive
//! trace, and "stored positive paths end in success" holds without exception; positive paths
//! may match inside negative traces, where violation wins the tie.

use enact_vfsm::compose::{alternate, concatenate, conjoin};
use enact_vfsm::{
    BitSet, ExampleSets, Label, Machine, MatchMode, Outcome, Signature, StateKind, Trace, Tracker,
    VerbModel,
};
use proptest::prelude::*;

const MARKER: u32 = 6;
const CASES: u32 = 256;

fn state(max: u32) -> impl Strategy<Value = BitSet> {
    proptest::collection::btree_set(0..max, 0..4).prop_map(BitSet::from_indices)
}

fn trace(max: u32, len: std::ops::Range<usize>) -> impl Strategy<Value = Trace> {
    proptest::collection::vec(state(max), len).prop_map(Trace::new)
}

fn negative_trace() -> impl Strategy<Value = Trace> {
    proptest::collection::vec(state(MARKER), 1..5).prop_map(|states| {
        Trace::new(states.into_iter().map(|mut s| {
            s.insert(MARKER);
            s
        }))
    })
}

fn labelled() -> impl Strategy<Value = (Trace, Label)> {
    prop_oneof![
        3 => trace(MARKER, 1..6).prop_map(|t| (t, Label::Success)),
        2 => negative_trace().prop_map(|t| (t, Label::Violation)),
        1 => trace(MARKER + 1, 1..6).prop_map(|t| (t, Label::Incomplete)),
    ]
}

fn examples() -> impl Strategy<Value = Vec<(Trace, Label)>> {
    proptest::collection::vec(labelled(), 1..12)
}

fn learn(examples: &[(Trace, Label)]) -> ExampleSets {
    let mut sets = ExampleSets::new();
    for (t, l) in examples {
        sets.update(t.clone(), *l);
    }
    sets
}

fn machine_of(sets: &ExampleSets) -> Machine {
    Machine::from_core_paths(
        sets.positive.iter().map(Trace::states),
        sets.negative.iter().map(Trace::states),
    )
}

fn outcome(m: &Machine, t: &Trace, mode: MatchMode) -> Outcome {
    m.run(t.states(), mode)
}

fn combine(a: Outcome, b: Outcome) -> Outcome {
    // Violation > success > incomplete, the tracker's tie rule.
    use enact_vfsm::Label::*;
    match (a, b) {
        (Violation, _) | (_, Violation) => Violation,
        (Success, _) | (_, Success) => Success,
        _ => Incomplete,
    }
}

fn sorted(mut v: Vec<Trace>) -> Vec<Trace> {
    v.sort();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn stored_core_paths_end_with_their_label(ex in examples()) {
        let sets = learn(&ex);
        let m = machine_of(&sets);
        for p in &sets.positive {
            prop_assert_eq!(outcome(&m, p, MatchMode::AllMatching), Outcome::Success);
        }
        for n in &sets.negative {
            prop_assert_eq!(outcome(&m, n, MatchMode::AllMatching), Outcome::Violation);
        }
    }

    #[test]
    fn every_training_trace_ends_with_its_label(ex in examples()) {
        let m = machine_of(&learn(&ex));
        for (t, l) in &ex {
            let got = outcome(&m, t, MatchMode::AllMatching);
            match l {
                Label::Success => prop_assert_eq!(got, Outcome::Success),
                Label::Violation => prop_assert_eq!(got, Outcome::Violation),
                Label::Incomplete => {}
            }
        }
    }

    #[test]
    fn core_paths_are_an_antichain_of_minimal_traces(ex in examples()) {
        let sets = learn(&ex);
        for set in [&sets.positive, &sets.negative] {
            for (i, a) in set.iter().enumerate() {
                for (j, b) in set.iter().enumerate() {
                    if i != j {
                        prop_assert!(!a.is_explained_by(b), "{:?} explained by {:?}", a, b);
                    }
                }
            }
        }
        // Every success trace is explained by some positive core path.
        for (t, l) in &ex {
            if *l == Label::Success {
                prop_assert!(sets.positive.iter().any(|c| t.is_explained_by(c)));
            }
        }
        prop_assert_eq!(
            sets.incomplete.len(),
            ex.iter().filter(|(_, l)| *l == Label::Incomplete).count()
        );
    }

    #[test]
    fn learning_is_order_insensitive(ex in examples(), seed in any::<u64>(), probes in proptest::collection::vec(trace(MARKER + 1, 1..7), 8)) {
        let mut shuffled = ex.clone();
        // Fisher-Yates with a simple LCG: the permutation is part of the generated case.
        let mut x = seed | 1;
        for i in (1..shuffled.len()).rev() {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            shuffled.swap(i, (x >> 33) as usize % (i + 1));
        }
        let (a, b) = (learn(&ex), learn(&shuffled));
        prop_assert_eq!(sorted(a.positive.clone()), sorted(b.positive.clone()));
        prop_assert_eq!(sorted(a.negative.clone()), sorted(b.negative.clone()));
        let (ma, mb) = (machine_of(&a), machine_of(&b));
        prop_assert_eq!(ma.state_count(), mb.state_count());
        for p in &probes {
            prop_assert_eq!(outcome(&ma, p, MatchMode::AllMatching), outcome(&mb, p, MatchMode::AllMatching));
        }
    }

    #[test]
    fn minimisation_preserves_outcomes(ex in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..8), 16)) {
        let sets = learn(&ex);
        let pos: Vec<&[BitSet]> = sets.positive.iter().map(Trace::states).collect();
        let neg: Vec<&[BitSet]> = sets.negative.iter().map(Trace::states).collect();
        let trie = Machine::trie(pos.iter().copied(), neg.iter().copied());
        let min = trie.minimised();
        prop_assert!(min.state_count() <= trie.state_count());
        // At most one accepting and one violation state once minimised.
        let count = |k| min.states().iter().filter(|s| s.kind == k).count();
        prop_assert!(count(StateKind::Accepting) <= 1);
        prop_assert!(count(StateKind::Violation) <= 1);
        for mode in [MatchMode::AllMatching, MatchMode::MostSpecific] {
            for p in probes.iter().chain(&sets.positive).chain(&sets.negative) {
                prop_assert_eq!(outcome(&trie, p, mode), outcome(&min, p, mode));
            }
        }
        // Minimising again changes nothing.
        prop_assert_eq!(min.minimised().state_count(), min.state_count());
    }

    #[test]
    fn containment_laws(a in trace(5, 1..6), b in trace(5, 1..6), c in trace(5, 1..6), cut in 0usize..6, len in 1usize..6) {
        prop_assert!(!a.contains(&a), "containment is strict");
        prop_assert!(!(a.contains(&b) && b.contains(&a)), "antisymmetric");
        if a.contains(&b) && b.contains(&c) {
            prop_assert!(a.contains(&c), "transitive");
        }
        if b.contains(&a) {
            prop_assert!(a.len() < b.len());
        }
        // Every proper window of a trace, with states shrunk, is contained in it.
        if cut < a.len() {
            let end = (cut + len).min(a.len());
            if end - cut < a.len() {
                let window: Vec<BitSet> = a.states()[cut..end]
                    .iter()
                    .map(|s| s.iter().skip(1).collect())
                    .collect();
                let window = Trace::new(window);
                if window.len() == end - cut {
                    prop_assert!(a.contains(&window));
                }
            }
        }
    }

    #[test]
    fn heuristic_is_zero_exactly_at_success_and_consistent(ex in examples(), probe in trace(MARKER + 1, 1..10)) {
        let sets = learn(&ex);
        let m = machine_of(&sets);
        let shortest = sets.positive.iter().map(Trace::len).min();
        let mut t = Tracker::start(&m, MatchMode::AllMatching);
        prop_assert_eq!(t.heuristic(), shortest.map(|n| n as u32));
        let mut before = t.heuristic();
        for s in probe.states() {
            let o = t.advance(s);
            let phi = t.heuristic();
            prop_assert_eq!(phi == Some(0), o == Outcome::Success);
            prop_assert_eq!(phi.is_none(), o == Outcome::Violation || shortest.is_none());
            if let (Some(b), Some(a)) = (before, phi) {
                prop_assert!(b <= a + 1, "consistent: {} then {}", b, a);
            }
            prop_assert_eq!(enact_vfsm::reward(o), if o == Outcome::Success { 0.0 } else { -1.0 });
            before = phi;
        }
    }

    #[test]
    fn alternation_is_the_union(e1 in examples(), e2 in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..8), 16)) {
        let (m1, m2) = (machine_of(&learn(&e1)), machine_of(&learn(&e2)));
        let or = alternate(&m1, &m2);
        for p in &probes {
            let mode = MatchMode::AllMatching;
            prop_assert_eq!(outcome(&or, p, mode), combine(outcome(&m1, p, mode), outcome(&m2, p, mode)));
        }
    }

    #[test]
    fn while_and_avoid_act_as_constraints(e1 in examples(), e2 in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..8), 16)) {
        let (m1, m2) = (machine_of(&learn(&e1)), machine_of(&learn(&e2)));
        let during = conjoin(&m1, &m2, false);
        let avoid = conjoin(&m1, &m2, true);
        let mode = MatchMode::AllMatching;
        for p in &probes {
            let (o1, o2) = (outcome(&m1, p, mode), outcome(&m2, p, mode));
            let want = if o1 == Outcome::Violation || o2 == Outcome::Violation { Outcome::Violation } else { o1 };
            prop_assert_eq!(outcome(&during, p, mode), want);
            // Avoiding m2: carrying it out (an accepting state active, whatever its violations) violates.
            let mut t2 = Tracker::start(&m2, mode);
            for s in p.states() { t2.advance(s); }
            let did_m2 = t2.active().iter().any(|&s| m2.states()[s as usize].kind == StateKind::Accepting);
            let want = if o1 == Outcome::Violation || did_m2 { Outcome::Violation } else { o1 };
            prop_assert_eq!(outcome(&avoid, p, mode), want);
        }
    }

    #[test]
    fn concatenation_runs_the_second_verb_after_the_first(e1 in examples(), e2 in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..10), 16)) {
        let (m1, m2) = (machine_of(&learn(&e1)), machine_of(&learn(&e2)));
        let then = concatenate(&m1, &m2);
        let mode = MatchMode::AllMatching;
        for p in &probes {
            // Reference: track m1 until it first ends (success or violation); on success, run m2
            // on the rest of the trace.
            let states = p.states();
            let mut t1 = Tracker::start(&m1, mode);
            let mut want = Outcome::Incomplete;
            for (k, s) in states.iter().enumerate() {
                match t1.advance(s) {
                    Outcome::Incomplete => continue,
                    Outcome::Violation => want = Outcome::Violation,
                    Outcome::Success => want = m2.run(&states[k + 1..], mode),
                }
                break;
            }
            prop_assert_eq!(outcome(&then, p, mode), want, "probe {:?}", p);
        }
    }

    /// The tracker (which steps into reserved room and ignores a repeated observation) and
    /// `Machine::step` (which pushes onto an active set) reach the same active sets, on plain
    /// machines and on concatenations (which commit).
    #[test]
    fn the_tracker_agrees_with_step(e1 in examples(), e2 in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..10), 8)) {
        let (m1, m2) = (machine_of(&learn(&e1)), machine_of(&learn(&e2)));
        for m in [concatenate(&m1, &m2), m1] {
            for mode in [MatchMode::AllMatching, MatchMode::MostSpecific] {
                for p in &probes {
                    let mut tracker = Tracker::start(&m, mode);
                    let mut active = m.initial();
                    for (k, s) in p.states().iter().enumerate() {
                        // As a set, then again as words with trailing zero words (up to 6
                        // words, past the 4 the tracker keeps inline): a repeat, ignored.
                        tracker.observe(s);
                        let padded = [s.words(), &vec![0; k % 6]].concat();
                        tracker.observe_words(&padded);
                        active = m.step(&active, s, mode);
                        prop_assert_eq!(tracker.active(), active.clone(), "probe {:?}", p);
                    }
                }
            }
        }
    }

    /// A trace packed as words and observed in one call (`observe_stream`, split in two calls
    /// here) reaches the active set of observing its states one by one, with the propositions
    /// from `keep` on dropped (`ignoring_from`), whatever the stride (up to 4 words the compact
    /// layout's loop, beyond it the general one).
    #[test]
    fn a_packed_stream_is_tracked_as_its_states(e1 in examples(), e2 in examples(), probe in proptest::collection::vec(proptest::collection::btree_set(0..MARKER + 1, 0..8), 1..12), noise in proptest::collection::vec(0u32..300, 0..12), keep in 0usize..400, stride in 1usize..7, cut in 0usize..18) {
        let (m1, m2) = (machine_of(&learn(&e1)), machine_of(&learn(&e2)));
        // Propositions beyond the verb's, some beyond the stride's words (dropped by packing).
        // Large states (up to every proposition), so that a step followed twice goes further.
        let states: Vec<BitSet> = probe
            .iter()
            .map(|s| BitSet::from_indices(s.iter().copied()))
            .enumerate()
            .map(|(k, s)| s.union(&BitSet::from_indices(noise.iter().copied().filter(|&n| n as usize % 12 == k))))
            .map(|s| BitSet::from_indices(s.iter().filter(|&i| (i as usize) < stride * 64)))
            // Every other state twice: a repeat, ignored (and so across the cut, sometimes).
            .enumerate()
            .flat_map(|(k, s)| std::iter::repeat_n(s, 1 + k % 2))
            .collect();
        let packed: Vec<u64> = states
            .iter()
            .flat_map(|s| (0..stride).map(|w| s.words().get(w).copied().unwrap_or(0)))
            .collect();
        for m in [concatenate(&m1, &m2), m1] {
            for mode in [MatchMode::AllMatching, MatchMode::MostSpecific] {
                let mut stream = Tracker::start(&m, mode).ignoring_from(keep);
                let (head, tail) = packed.split_at(cut.min(states.len()) * stride);
                stream.observe_stream(head, stride);
                stream.observe_stream(tail, stride);
                let mut each = Tracker::start(&m, mode);
                for s in &states {
                    each.observe(&BitSet::from_indices(s.iter().filter(|&i| (i as usize) < keep)));
                }
                prop_assert_eq!(stream.active(), each.active(), "stride {} keep {}", stride, keep);
            }
        }
    }

    #[test]
    fn saving_and_loading_preserves_outcomes(ex in examples(), probes in proptest::collection::vec(trace(MARKER + 1, 1..8), 8)) {
        let sig = Signature::parse("v(A,B)").unwrap();
        let mut model = VerbModel::new(sig);
        let render = |t: &Trace| -> Vec<Vec<String>> {
            t.states().iter().map(|s| s.iter().map(|i| format!("P{i}(A,B)")).collect()).collect()
        };
        for (t, l) in &ex {
            model.learn(&render(t), *l).unwrap();
        }
        let loaded = VerbModel::from_json(&model.to_json()).unwrap();
        prop_assert_eq!(loaded.machine().state_count(), model.machine().state_count());
        prop_assert_eq!(loaded.examples().positive.len(), model.examples().positive.len());
        for p in &probes {
            let a = model.outcome(&model.observe_trace(&render(p)).unwrap());
            let b = loaded.outcome(&loaded.observe_trace(&render(p)).unwrap());
            prop_assert_eq!(a, b);
        }
    }
}

/// A single-track machine of `n` stage states (state 0 the start) with the given edges.
fn machine_with_edges(n: u32, edges: &[(u32, BitSet, u32)]) -> Machine {
    let mut b = enact_vfsm::MachineBuilder::new();
    for s in 0..n {
        b.add_state(enact_vfsm::StateInfo {
            kind: if s == 0 {
                StateKind::Start
            } else {
                StateKind::Stage
            },
            track: 0,
            phase: 0,
            entry: false,
        });
    }
    for (from, label, to) in edges {
        b.add_edge(from % n, label.clone(), to % n);
    }
    b.finish().expect("a well-formed machine")
}

/// Labels and observations over `max` propositions: 1 to 7 words, so that every label width of
/// the tracking layout (1, 2, 4 and wider) is exercised.
fn wide_set(max: u32, size: std::ops::Range<usize>) -> impl Strategy<Value = BitSet> {
    proptest::collection::btree_set(0..max, size).prop_map(BitSet::from_indices)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Tracking follows exactly the edges whose label the observation contains (vfsm.md, "the
    /// tracker"), or in the most-specific mode the largest of them, whatever the labels' widths
    /// and however many edges a state has.
    #[test]
    fn a_step_follows_exactly_the_contained_labels(
        (observed, edges) in prop_oneof![Just(64u32), Just(128), Just(256), Just(448)]
            .prop_flat_map(|max| (
                // Now and then every proposition, which the filler edges' labels also hold.
                prop_oneof![
                    4 => wide_set(max, 0..12),
                    1 => Just(BitSet::from_indices(0..max)),
                ],
                proptest::collection::vec(
                    (0u32..3, wide_set(max, 0..6), any::<Option<u16>>(), 0u32..64),
                    0..120,
                ),
            )),
        active in proptest::collection::btree_set(0u32..3, 1..3),
    ) {
        // Some labels are subsets of the observation (a bit mask picks its members), so that
        // many edges match, in every position of a block.
        let edges: Vec<_> = edges
            .iter()
            .map(|(from, label, pick, to)| {
                let label = match pick {
                    Some(mask) => BitSet::from_indices(
                        observed
                            .iter()
                            .enumerate()
                            .filter(|&(k, _)| mask.checked_shr(k as u32).is_some_and(|m| m & 1 == 1))
                            .map(|(_, i)| i),
                    ),
                    None => label.clone(),
                };
                (*from, label, *to)
            })
            .collect();
        // Many targets, so that a dropped edge shows in the next active set.
        let m = machine_with_edges(64, &edges);
        let active: Vec<u32> = active.into_iter().collect();
        // The definition: the start stays; each state follows its matching edges, or in the
        // original implementation's mode only those with the largest label.
        let expected = |mode: MatchMode| {
            let mut next: Vec<u32> = active
                .iter()
                .flat_map(|&s| {
                    let matching: Vec<_> = m
                        .edges_from(s)
                        .iter()
                        .filter(|(label, _)| label.is_subset(&observed))
                        .collect();
                    let best = matching.iter().map(|(label, _)| label.len()).max();
                    let moves = matching
                        .into_iter()
                        .filter(move |(label, _)| {
                            mode == MatchMode::AllMatching || Some(label.len()) == best
                        })
                        .map(|&(_, to)| to);
                    (s == 0).then_some(0).into_iter().chain(moves).collect::<Vec<_>>()
                })
                .collect();
            next.sort_unstable();
            next.dedup();
            next
        };
        for mode in [MatchMode::AllMatching, MatchMode::MostSpecific] {
            let got = m.step(&active, &observed, mode);
            let want = expected(mode);
            prop_assert_eq!(got.as_slice(), want.as_slice(), "{:?}", mode);
        }
    }
}
