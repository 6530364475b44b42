//! What an experiment's trajectories share gives the same records as computing it again.

use enact_teach::baselines::Engine;
use enact_teach::experiment::{
    plan, run_trajectory, select_curves, Curve, Record, Reuse, Settings, Shared,
};

/// A run of one trajectory of two episodes per curve, on one thread.
fn short_settings() -> Settings {
    Settings {
        trajectories: 1,
        seed: 0,
        episodes: Some(2),
        threads: 1,
        engine: Engine::Native,
    }
}

/// The records without the planning times (the only fields a clock decides).
fn untimed(mut records: Vec<Record>) -> Vec<Record> {
    for r in &mut records {
        r.planning_ms = 0.0;
        r.teaching_ms = 0.0;
    }
    records
}

/// Each curve's first trajectory, in order, through `shared`.
fn run_all(curves: &[Curve], shared: &Shared) -> Vec<Vec<Record>> {
    let settings = short_settings();
    plan(curves, &settings)
        .iter()
        .map(|job| {
            let curve = &curves[job.curve];
            run_trajectory(
                curve,
                job.trajectory,
                job.seed,
                job.episodes,
                settings.engine,
                shared,
            )
            .unwrap_or_else(|e| panic!("{}: {e}", curve.id))
        })
        .collect()
}

/// The curves named by `ids`, the first trajectory of each run through one [`Shared`].
fn run_together(ids: &str) -> (Vec<Curve>, Shared, Vec<Vec<Record>>) {
    let curves = select_curves(Some(ids), false).expect("curves");
    let shared = Shared::default();
    let together = run_all(&curves, &shared);
    (curves, shared, together)
}

/// Each curve's records, run alone, equal those it gave run together with the others.
fn assert_each_alone_the_same(curves: &[Curve], together: &[Vec<Record>]) {
    for (curve, records) in curves.iter().zip(together) {
        let alone = run_all(std::slice::from_ref(curve), &Shared::default());
        assert_eq!(
            untimed(records.clone()),
            untimed(alone[0].clone()),
            "{}",
            curve.id
        );
    }
}

#[test]
fn a_bootstrapped_curve_takes_its_learners_teaching_and_scores_the_same() {
    let (curves, shared, together) =
        run_together("go-2d-vfsm-signature,go-via-2d-vfsm-signature-bootstrapped");
    assert_eq!(
        shared.teaching_reuse(),
        Reuse {
            computed: 1,
            reused: 1
        },
        "the bootstrapped curve teaches go as the go curve did"
    );
    assert_each_alone_the_same(&curves[1..], &together[1..]);
    // The bootstrapped curve's teaching time is its go episodes', taken from the go curve.
    for (go, via) in together[0].iter().zip(&together[1]) {
        assert_eq!(via.teaching_ms, go.planning_ms);
        assert_eq!(via.episode, go.episode);
    }
}

#[test]
fn the_methods_of_a_verb_share_the_teachers_demonstrations() {
    let (curves, shared, together) = run_together("go-3d-vfsm,go-3d-irl");
    // Figure 2 demonstrates after every episode: two each, the second method's taken ready.
    assert_eq!(
        shared.demonstration_reuse(),
        Reuse {
            computed: 2,
            reused: 2
        }
    );
    assert_eq!(shared.teaching_reuse().reused, 0, "different learners");
    assert_each_alone_the_same(&curves, &together);
    assert!(together.iter().flatten().all(|r| r.demonstration.is_some()));
}

#[test]
fn the_bootstrapped_curves_share_the_execution_of_a_machine_both_composed() {
    let (curves, shared, together) =
        run_together("go-via-2d-vfsm-bootstrapped,go-via-2d-vfsm-signature-bootstrapped");
    // After one demonstration both learners hold the same `go`, so the first episode's composed
    // machine is the same; after the second they differ (the committed Figure 2: 9 states for
    // both, then 13 and 7).
    assert_eq!(together[0][0].machine_size, together[1][0].machine_size);
    assert_eq!(
        shared.composed_execution_reuse(),
        Reuse {
            computed: 3,
            reused: 1
        }
    );
    assert_each_alone_the_same(&curves, &together);
}
