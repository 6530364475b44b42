//! The verb-learner component's tracking ignores the indices beyond the declared propositions,
//! in one `verb.run` call over a packed trace (one word per state, or more) and step by step;
//! `verb.advance` answers what `verb.step`, `verb.outcome` and `verb.heuristic` answer.

use enact_builtin_plugins::builtin;
use enact_host::learner::{pack, Label, Outcome, Proposition};
use enact_host::{Runtime, Sandbox, VerbLearner};
use proptest::prelude::*;

/// `go(A,B)` over P0, P1, P2, taught one success: {P0} then {P0, P1}. The machine's first stage
/// loops on P0, so observing {P0, P1} twice in a row would reach acceptance, and once does not.
fn taught(runtime: &Runtime) -> (VerbLearner, enact_host::VerbHandle) {
    let b = builtin("vfsm-learner").expect("built-in learner");
    let loaded = runtime.load_bytes(b.name, b.wasm).expect("load");
    let mut l = VerbLearner::new(&loaded, Sandbox::default(), vec![]).expect("instantiate");
    let v = l.create("go(A,B)").expect("create");
    let props: Vec<Proposition> = (0..3)
        .map(|i| Proposition {
            predicate: format!("P{i}"),
            roles: vec![0, 1],
        })
        .collect();
    l.declare(v, &props).expect("declare");
    l.update(v, &[vec![0b001], vec![0b011]], Label::Success)
        .expect("update");
    (l, v)
}

#[test]
fn a_packed_run_ignores_undeclared_propositions() {
    let runtime = Runtime::new().expect("runtime");
    let (mut l, v) = taught(&runtime);
    let run = |l: &mut VerbLearner, states: &[Vec<u64>]| {
        let (packed, stride) = pack(states);
        l.run(v, &packed, stride).expect("run")
    };
    assert_eq!(run(&mut l, &[vec![0b001], vec![0b011]]), Outcome::Success);
    assert_eq!(run(&mut l, &[vec![0b011]]), Outcome::Incomplete);
    // P5, and a proposition in a second word, are not declared: the second state repeats the
    // first, and is ignored.
    assert_eq!(
        run(&mut l, &[vec![0b011], vec![0b10_0011]]),
        Outcome::Incomplete
    );
    let undeclared = [vec![0b011], vec![0b10_0011, 1 << 9]];
    assert_eq!(run(&mut l, &undeclared), Outcome::Incomplete);
    // Declared ones differ, so the second is a step.
    assert_eq!(run(&mut l, &[vec![0b011], vec![0b111]]), Outcome::Success);
    // One observation at a time, the same.
    let mut active = l.initial(v).expect("initial");
    for observed in [vec![0b001], vec![0b1011, 1 << 40]] {
        active = l.step(v, &active, &observed).expect("step");
    }
    assert_eq!(l.outcome(v, &active).expect("outcome"), Outcome::Success);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// From any active set (states the machine does not have among them) and any observation
    /// (undeclared propositions and words too), one `advance` is `step`, then the `outcome`
    /// and `heuristic` of its result.
    #[test]
    fn advance_is_step_then_outcome_and_heuristic(
        active in proptest::collection::vec(0u32..6, 0..4),
        trace in proptest::collection::vec(proptest::collection::vec(any::<u64>(), 1..3), 1..6),
    ) {
        let runtime = Runtime::new().expect("runtime");
        let (mut l, v) = taught(&runtime);
        let mut stepped = active.clone();
        let mut advanced = active;
        for observed in &trace {
            stepped = l.step(v, &stepped, observed).expect("step");
            let tracked = l.advance(v, &advanced, observed).expect("advance");
            prop_assert_eq!(&tracked.active, &stepped);
            prop_assert_eq!(tracked.outcome, l.outcome(v, &stepped).expect("outcome"));
            prop_assert_eq!(tracked.heuristic, l.heuristic(v, &stepped).expect("heuristic"));
            advanced = tracked.active;
        }
    }
}
