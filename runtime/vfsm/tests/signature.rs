//! Property tests of the `signature` learner (`enact_vfsm::signature`, `docs/verb-model.md`).

use enact_vfsm::signature::{self, Signature};
use enact_vfsm::{BitSet, Label, Learner, MatchMode, Outcome, Trace, VerbModel};
use proptest::prelude::*;

const CASES: u32 = 256;

fn state() -> impl Strategy<Value = BitSet> {
    proptest::collection::btree_set(0..6u32, 0..4).prop_map(BitSet::from_indices)
}

fn trace() -> impl Strategy<Value = Trace> {
    proptest::collection::vec(state(), 1..7).prop_map(Trace::new)
}

fn traces() -> impl Strategy<Value = Vec<Trace>> {
    proptest::collection::vec(trace(), 1..8)
}

fn threshold() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(0.5), Just(0.8), Just(1.0), 0.0..=1.0]
}

/// A trace as role-level proposition strings of `v(A,B)`.
fn named(trace: &Trace) -> Vec<Vec<String>> {
    trace
        .states()
        .iter()
        .map(|s| s.iter().map(|p| format!("P{p}(A,B)")).collect())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Every symbol of every example is counted once: matched into the signature (its weight
    /// grows by one) or inserted with weight one; and each example keeps all of its own.
    #[test]
    fn the_signature_counts_every_symbol_of_every_example(examples in traces()) {
        let sig = Signature::of(&examples, &signature::by_number);
        let total: u32 = sig.symbols().iter().map(|(_, w)| w).sum();
        let expected: usize = examples.iter().map(|t| signature::symbols(t.states(), &signature::by_number).len()).sum();
        prop_assert_eq!(total as usize, expected);
        prop_assert_eq!(sig.examples(), examples.len());
        prop_assert!(sig.symbols().iter().all(|&(_, w)| w >= 1 && w as usize <= examples.len()));
    }

    /// A higher threshold keeps a subset of what a lower one keeps; threshold 0 keeps every
    /// symbol.
    #[test]
    fn pruning_is_monotone_and_zero_keeps_everything(
        examples in traces(),
        a in threshold(),
        b in threshold(),
    ) {
        let sig = Signature::of(&examples, &signature::by_number);
        let (low, high) = if a <= b { (a, b) } else { (b, a) };
        let kept_low = sig.surviving(low);
        let kept_high = sig.surviving(high);
        prop_assert!(kept_high.iter().all(|p| kept_low.contains(p)));
        prop_assert_eq!(sig.surviving(0.0).len(), sig.symbols().len());
    }

    /// An example's chain is a projection of a window of it: each pattern lies inside the state
    /// of the example it was drawn from, in order.
    #[test]
    fn a_chain_projects_its_example(examples in traces(), t in threshold()) {
        let sig = Signature::of(&examples, &signature::by_number);
        let chains = sig.chains(t);
        prop_assert!(chains.len() <= examples.len());
        for chain in &chains {
            prop_assert!(!chain.is_empty());
            // Some example holds the chain as a subsequence of supersets.
            let held = examples.iter().any(|e| {
                let mut states = e.states().iter();
                chain.iter().all(|p| states.any(|s| p.is_subset(s)))
            });
            prop_assert!(held, "chain {:?}", chain);
        }
    }

    /// Every positive example it was taught is accepted (where the threshold leaves it a
    /// chain), whatever the threshold and the order of the examples.
    #[test]
    fn every_taught_positive_example_is_accepted(
        examples in traces(),
        t in threshold(),
        rotate in 0usize..8,
    ) {
        let mut order = examples.clone();
        let k = rotate % order.len();
        order.rotate_left(k);
        let machine = signature::machine(&order, &[], t, &signature::by_number);
        let sig = Signature::of(&order, &signature::by_number);
        let chains = sig.chains(t);
        for chain in &chains {
            prop_assert_eq!(machine.run(chain.iter(), MatchMode::AllMatching), Outcome::Success);
        }
        // With threshold 0 every example with a relation in it is accepted as taught.
        let all = Signature::of(&order, &signature::by_number).chains(0.0);
        let machine0 = signature::machine(&order, &[], 0.0, &signature::by_number);
        for e in &order {
            if !signature::symbols(e.states(), &signature::by_number).is_empty() {
                prop_assert_eq!(
                    machine0.run(e.states().iter(), MatchMode::AllMatching),
                    Outcome::Success,
                    "{:?} (chains {:?})", e, all
                );
            }
        }
    }

    /// The model saves and loads with its learner, and the machine is rebuilt the same.
    #[test]
    fn a_signature_model_round_trips(examples in traces()) {
        let mut model = VerbModel::with_learner(
            enact_vfsm::Signature::parse("v(A,B)").unwrap(),
            Learner::signature(),
        );
        for e in &examples {
            model.learn(&named(e), Label::Success).unwrap();
        }
        let saved = model.to_json();
        let back = VerbModel::from_json(&saved).unwrap();
        prop_assert_eq!(back.learner(), Learner::signature());
        prop_assert_eq!(back.to_json(), saved.clone());

        // However the table happens to number the propositions (a component numbers them as
        // the host declares them), the same examples give the same model.
        let mut renumbered = VerbModel::with_learner(
            enact_vfsm::Signature::parse("v(A,B)").unwrap(),
            Learner::signature(),
        );
        for p in (0..6).rev() {
            renumbered
                .intern_trace(&[vec![format!("P{p}(A,B)")]])
                .unwrap();
        }
        for e in &examples {
            renumbered.learn(&named(e), Label::Success).unwrap();
        }
        prop_assert_eq!(renumbered.to_json(), saved);
    }
}

#[test]
fn learners_parse_and_show() {
    assert_eq!(Learner::parse("corepath"), Ok(Learner::Corepath));
    assert_eq!(Learner::parse("signature"), Ok(Learner::signature()));
    assert_eq!(
        Learner::parse("signature:0.5"),
        Ok(Learner::Signature { threshold: 0.5 })
    );
    for bad in ["signature:1.5", "signature:x", "cave", "corepath:1"] {
        assert!(Learner::parse(bad).is_err(), "{bad}");
    }
    for l in [Learner::Corepath, Learner::Signature { threshold: 0.25 }] {
        assert_eq!(Learner::parse(&l.to_string()), Ok(l));
    }
}
