//! The paper's own cases: trimming a demonstrated `jump-over` to its core, and `go-via`
//! composed from `go`.

use enact_vfsm::{compose, Definition, Label, Outcome, Signature, UpdateEffect, VerbModel};
use std::collections::HashMap;

fn states(steps: &[&[&str]]) -> Vec<Vec<String>> {
    steps
        .iter()
        .map(|s| s.iter().map(|p| p.to_string()).collect())
        .collect()
}

#[test]
fn jump_over_is_trimmed_to_its_core() {
    let mut jump = VerbModel::new(Signature::parse("jump-over(Agent,Hurdle)").unwrap());
    // First demonstration: a run-up from afar and a run-after beyond the hurdle.
    let long = states(&[
        &["Far(Agent,Hurdle)", "DistanceDecreased(Agent,Hurdle)"],
        &[
            "Near(Agent,Hurdle)",
            "DistanceDecreased(Agent,Hurdle)",
            "InFrontOf(Hurdle,Agent)",
        ],
        &["Above(Agent,Hurdle)"],
        &[
            "Near(Agent,Hurdle)",
            "DistanceIncreased(Agent,Hurdle)",
            "Behind(Hurdle,Agent)",
        ],
        &[
            "Far(Agent,Hurdle)",
            "DistanceIncreased(Agent,Hurdle)",
            "Behind(Hurdle,Agent)",
        ],
    ]);
    assert_eq!(
        jump.learn(&long, Label::Success).unwrap(),
        UpdateEffect::Added { replaced: 0 }
    );
    assert_eq!(jump.examples().positive[0].len(), 5);

    // A shorter demonstration that still shows the essential stages (and less in each).
    let short = states(&[
        &["Near(Agent,Hurdle)", "DistanceDecreased(Agent,Hurdle)"],
        &["Above(Agent,Hurdle)"],
        &["Near(Agent,Hurdle)", "Behind(Hurdle,Agent)"],
    ]);
    assert_eq!(
        jump.learn(&short, Label::Success).unwrap(),
        UpdateEffect::Added { replaced: 1 }
    );
    assert_eq!(
        jump.examples().positive.len(),
        1,
        "the long path was replaced"
    );
    assert_eq!(jump.examples().positive[0].len(), 3);

    // The long demonstration is now explained by the core, and still recognised.
    assert_eq!(
        jump.learn(&long, Label::Success).unwrap(),
        UpdateEffect::Explained
    );
    let long_trace = jump.observe_trace(&long).unwrap();
    assert_eq!(jump.outcome(&long_trace), Outcome::Success);

    // Another run-up and run-after around the same core succeed; skipping the jump does not.
    let other = jump
        .observe_trace(&states(&[
            &["Stopped(Agent)"],
            &["Near(Agent,Hurdle)", "DistanceDecreased(Agent,Hurdle)"],
            &["Above(Agent,Hurdle)"],
            &[
                "Near(Agent,Hurdle)",
                "Behind(Hurdle,Agent)",
                "DistanceIncreased(Agent,Hurdle)",
            ],
            &["Stopped(Agent)"],
        ]))
        .unwrap();
    assert_eq!(jump.outcome(&other), Outcome::Success);
    let around = jump
        .observe_trace(&states(&[
            &["Near(Agent,Hurdle)", "DistanceDecreased(Agent,Hurdle)"],
            &["LeftOf(Hurdle,Agent)"],
            &["Near(Agent,Hurdle)", "Behind(Hurdle,Agent)"],
        ]))
        .unwrap();
    assert_eq!(jump.outcome(&around), Outcome::Incomplete);
}

/// `go` learned from a success (approach, arrive) and a violation (arrive, then leave).
fn learned_go() -> VerbModel {
    let mut go = VerbModel::new(Signature::parse("go(Robot,Target)").unwrap());
    go.learn(
        &states(&[&["DistanceDecreased(Robot,Target)"], &["At(Robot,Target)"]]),
        Label::Success,
    )
    .unwrap();
    go.learn(
        &states(&[&["At(Robot,Target)"], &["DistanceIncreased(Robot,Target)"]]),
        Label::Violation,
    )
    .unwrap();
    go
}

fn go_via() -> VerbModel {
    let models = HashMap::from([("go".to_string(), learned_go())]);
    let def = Definition::parse("go-via(R,W,T) = go(R,W) then go(R,T)").unwrap();
    compose(&def, &models).unwrap()
}

fn outcome(model: &VerbModel, steps: &[&[&str]]) -> Outcome {
    model.outcome(&model.observe_trace(&states(steps)).unwrap())
}

#[test]
fn go_via_accepts_waypoint_then_target() {
    let via = go_via();
    assert_eq!(via.signature().to_string(), "go-via(R,W,T)");
    // Approach W, arrive, leave W (not a violation of go(W): that part is done), reach T.
    let good: &[&[&str]] = &[
        &["DistanceDecreased(R,W)", "DistanceDecreased(R,T)"],
        &["At(R,W)", "DistanceDecreased(R,T)"],
        &["DistanceIncreased(R,W)", "DistanceDecreased(R,T)"],
        &["At(R,T)", "DistanceIncreased(R,W)"],
    ];
    assert_eq!(outcome(&via, good), Outcome::Success);

    // Straight to the target, never at the waypoint.
    let direct: &[&[&str]] = &[
        &["DistanceDecreased(R,T)", "DistanceDecreased(R,W)"],
        &["At(R,T)", "DistanceIncreased(R,W)"],
    ];
    assert_eq!(outcome(&via, direct), Outcome::Incomplete);

    // Target first, then the waypoint: the target is still to be reached afterwards.
    let backwards: &[&[&str]] = &[
        &["DistanceDecreased(R,T)", "DistanceDecreased(R,W)"],
        &["At(R,T)"],
        &["DistanceIncreased(R,T)", "DistanceDecreased(R,W)"],
        &["At(R,W)", "DistanceIncreased(R,T)"],
    ];
    assert_eq!(outcome(&via, backwards), Outcome::Incomplete);
    let mut then_target = backwards.to_vec();
    then_target.push(&["DistanceDecreased(R,T)", "DistanceIncreased(R,W)"]);
    then_target.push(&["At(R,T)"]);
    assert_eq!(outcome(&via, &then_target), Outcome::Success);

    // Leaving the waypoint before ever arriving is fine; arriving at T and leaving violates.
    let mut overshoot = good.to_vec();
    overshoot.push(&["DistanceIncreased(R,T)", "DistanceIncreased(R,W)"]);
    assert_eq!(outcome(&via, &overshoot), Outcome::Violation);

    // Only the waypoint.
    assert_eq!(outcome(&via, &good[..2]), Outcome::Incomplete);
}

#[test]
fn go_via_exactly_matches_waypoint_then_target_on_all_short_traces() {
    // Every trace of length up to 5 over an alphabet of qualitative states of the two places.
    let via = go_via();
    let alphabet: [&[&str]; 5] = [
        &["DistanceDecreased(R,W)", "DistanceDecreased(R,T)"],
        &["At(R,W)", "DistanceDecreased(R,T)"],
        &["DistanceIncreased(R,W)", "DistanceDecreased(R,T)"],
        &["At(R,T)", "DistanceIncreased(R,W)"],
        &["DistanceDecreased(R,W)", "DistanceIncreased(R,T)"],
    ];
    let mut count = 0;
    let mut traces: Vec<Vec<usize>> = vec![vec![]];
    for _ in 0..5 {
        traces = traces
            .into_iter()
            .flat_map(|t| {
                (0..alphabet.len()).map(move |a| {
                    let mut n = t.clone();
                    n.push(a);
                    n
                })
            })
            .collect();
        for t in &traces {
            if t.windows(2).any(|w| w[0] == w[1]) {
                continue;
            }
            let steps: Vec<&[&str]> = t.iter().map(|&a| alphabet[a]).collect();
            // Ground truth, written out by hand from the two `go` examples:
            // go(W) completes at the first k where an approach of W (0 or 4) is followed by
            // At(R,W) (1); before that, At(R,W) followed by leaving W (2 or 3) violates.
            // After k, go(T) runs on the rest: an approach of T (0, 1, 2) followed by At(R,T)
            // (3) succeeds, and At(R,T) followed by leaving T (4) violates.
            let mut expected = Outcome::Incomplete;
            let mut k = None;
            for i in 1..t.len() {
                if t[i - 1] == 1 && matches!(t[i], 2 | 3) {
                    expected = Outcome::Violation;
                    break;
                }
                if matches!(t[i - 1], 0 | 4) && t[i] == 1 {
                    k = Some(i);
                    break;
                }
            }
            if let Some(k) = k {
                let rest = &t[k + 1..];
                if rest.windows(2).any(|w| w == [3, 4]) {
                    expected = Outcome::Violation;
                } else if rest.windows(2).any(|w| matches!(w[0], 0..=2) && w[1] == 3) {
                    expected = Outcome::Success;
                }
            }
            assert_eq!(outcome(&via, &steps), expected, "trace {t:?}");
            count += 1;
        }
    }
    assert!(count > 500, "checked {count} traces");
}
