//! A verb inside the verb-learner component tracks as the same model does natively, and the
//! answers it remembers (tracking is pure) are forgotten when it learns.

use enact_builtin_plugins::builtin;
use enact_components::ComponentVerb;
use enact_exec::VerbMachine;
use enact_host::{Runtime, Sandbox, VerbLearner};
use enact_vfsm::{BitSet, Label, Outcome, Proposition, Signature, VerbModel};

/// A relational state of `go(Robot,Target)` over the named predicates, in `verb`'s numbering
/// (without the propositions it ignores, as the executor's lifting leaves them out).
fn state(verb: &dyn VerbMachine, predicates: &[&str]) -> BitSet {
    predicates
        .iter()
        .filter_map(|p| {
            verb.proposition(&Proposition {
                predicate: (*p).into(),
                roles: vec![0, 1],
            })
        })
        .collect()
}

/// The outcome and Φ after observing `path` from the start, and after each observation.
fn track(verb: &dyn VerbMachine, path: &[&[&str]]) -> Vec<(Outcome, Option<u32>)> {
    let mut active = verb.initial().expect("initial");
    path.iter()
        .map(|predicates| {
            let (next, outcome, heuristic) = verb
                .advance(&active, &state(verb, predicates))
                .expect("advance");
            active = next;
            (outcome, heuristic)
        })
        .collect()
}

fn trace(path: &[&[&str]]) -> Vec<Vec<String>> {
    path.iter()
        .map(|s| s.iter().map(|p| format!("{p}(Robot,Target)")).collect())
        .collect()
}

#[test]
fn a_component_verb_tracks_as_native_and_forgets_its_answers_when_it_learns() {
    let first: &[&[&str]] = &[&["Far"], &["Near"]];
    let second: &[&[&str]] = &[&["Far"], &["Touching"]];
    let mut native = VerbModel::new(Signature::parse("go(Robot,Target)").expect("signature"));
    native.learn(&trace(first), Label::Success).expect("learn");

    let runtime = Runtime::new().expect("runtime");
    let b = builtin("vfsm-learner").expect("built-in learner");
    let loaded = runtime.load_builtin(b.name, b.wasm).expect("load");
    let learner = VerbLearner::new(&loaded, Sandbox::default(), vec![]).expect("instantiate");
    let component = ComponentVerb::load(learner, &native.to_json()).expect("load the verb");

    // Asked twice, the second time from what the component verb remembers.
    for _ in 0..2 {
        for path in [first, second] {
            assert_eq!(track(&component, path), track(&native, path));
        }
    }
    assert_ne!(
        track(&native, second).last().expect("tracked").0,
        Outcome::Success
    );

    // Taught the second path, both accept it: nothing remembered from before is answered.
    native.learn(&trace(second), Label::Success).expect("learn");
    component
        .learn(&trace(second), Label::Success)
        .expect("learn in the component");
    assert_eq!(
        track(&native, second).last().expect("tracked").0,
        Outcome::Success
    );
    for path in [first, second] {
        assert_eq!(track(&component, path), track(&native, path));
    }
}
