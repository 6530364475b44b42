//! The teacher, the protocol, the lexicon and the baselines, natively.

use enact_baselines::ml::MaxLikelihood;

use enact_teach::baselines::{Baseline, Engine};
use enact_teach::lexicon::{Lexicon, LexiconEntry, Progress};
use enact_teach::method::{Example, Method, MethodKind, Vfsm};
use enact_teach::protocol::{episode_seed, scenario_index};
use enact_teach::session::run_episode;
use enact_teach::{scenarios, Teacher};
use enact_vfsm::{Label, Signature, VerbModel};
use enact_worlds::WorldKind;
use proptest::prelude::*;

fn states(steps: &[&[&str]]) -> Vec<Vec<String>> {
    steps
        .iter()
        .map(|s| s.iter().map(|p| p.to_string()).collect())
        .collect()
}

#[test]
fn the_teacher_labels_with_the_ground_truth() {
    let t = Teacher::builtin(WorldKind::TwoD, "go").unwrap();
    let approach = ["InFrontOf(Robot,Target)", "DistanceDecreased(Robot,Target)"];
    let touch = ["Collision(Robot,Target)"];
    let leave = ["DistanceIncreased(Robot,Target)"];
    assert_eq!(
        t.label(&states(&[&approach, &touch])).unwrap(),
        Label::Success
    );
    assert_eq!(t.label(&states(&[&approach])).unwrap(), Label::Incomplete);
    assert_eq!(
        t.label(&states(&[&approach, &touch, &leave])).unwrap(),
        Label::Violation
    );
    // A run-up and repeated states change nothing.
    assert_eq!(
        t.label(&states(&[&leave, &approach, &approach, &touch, &touch]))
            .unwrap(),
        Label::Success
    );
}

#[test]
fn an_episode_demonstrates_and_the_next_succeeds() {
    let tasks = scenarios::builtin(WorldKind::ThreeD, "go").unwrap();
    let teacher = Teacher::builtin(WorldKind::ThreeD, "go").unwrap();
    let signature = teacher.truth().signature().clone();
    let mut vfsm = Vfsm::new(WorldKind::ThreeD, VerbModel::new(signature));
    let first = run_episode(
        &mut vfsm,
        &mut &teacher,
        &tasks[0],
        1,
        7,
        Default::default(),
    )
    .unwrap();
    // Knowing nothing, the agent does nothing; the teacher shows it.
    assert_eq!(first.episode.label, Label::Incomplete);
    assert_eq!(first.episode.steps, 0);
    assert_eq!(first.episode.demonstration, Some(Label::Success));
    assert_eq!(first.traces.len(), 2);
    let second = run_episode(
        &mut vfsm,
        &mut &teacher,
        &tasks[0],
        2,
        7,
        Default::default(),
    )
    .unwrap();
    assert_eq!(second.episode.label, Label::Success);
    assert_eq!(second.episode.demonstration, None);
    assert!(second.episode.machine_size > 1);
}

proptest! {
    /// Every pass over a scenario set visits each scenario exactly once.
    #[test]
    fn each_pass_is_a_permutation(seed in any::<u64>(), count in 1usize..20, pass in 0u32..4) {
        let mut seen: Vec<usize> = (0..count as u32)
            .map(|i| scenario_index(seed, pass * count as u32 + i, count))
            .collect();
        seen.sort();
        prop_assert_eq!(seen, (0..count).collect::<Vec<_>>());
    }

    /// Episode seeds differ between episodes of a trajectory.
    #[test]
    fn episode_seeds_differ(seed in any::<u64>(), a in 0u32..1000, b in 0u32..1000) {
        prop_assume!(a != b);
        prop_assert_ne!(episode_seed(seed, a), episode_seed(seed, b));
    }
}

#[test]
fn the_lexicon_round_trips_and_reports_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let lex = Lexicon::open(dir.path()).unwrap();
    let signature = Signature::parse("go(Robot,Target)").unwrap();
    let mut entry = LexiconEntry::new(&signature, WorldKind::TwoD);
    let mut model = VerbModel::new(signature);
    model
        .learn(&states(&[&["Collision(Robot,Target)"]]), Label::Success)
        .unwrap();
    entry.model = Some(model.to_saved());
    entry.progress = Some(Progress {
        seed: 3,
        completed: 1,
        demonstrations: Default::default(),
    });
    lex.put(&entry).unwrap();
    assert_eq!(lex.names().unwrap(), ["go"]);
    assert_eq!(lex.model("go").unwrap().to_json(), model.to_json());
    assert_eq!(lex.get("go").unwrap().unwrap().progress, entry.progress);

    // A temporary file left by a killed writer is cleaned away and never read.
    std::fs::write(dir.path().join(".tmpXYZ"), "{half").unwrap();
    let lex = Lexicon::open(dir.path()).unwrap();
    assert!(!dir.path().join(".tmpXYZ").exists());
    assert_eq!(lex.names().unwrap(), ["go"]);

    // A broken file is reported with its path and line.
    std::fs::write(dir.path().join("meet.verb.json"), "{\n  \"format\": 3\n}").unwrap();
    let err = lex.get("meet").unwrap_err().to_string();
    assert!(
        err.contains("meet.verb.json") && err.contains("line 2"),
        "{err}"
    );

    // A definition may not hide a taught verb.
    let err = lex.define("go(R,T) = go(R,T) then go(R,T)").unwrap_err();
    assert!(err.to_string().contains("already a taught verb"), "{err}");
    lex.define("go-twice(R,A,B) = go(R,A) then go(R,B)")
        .unwrap();
    assert!(lex.model("go-twice").unwrap().machine().state_count() >= 3);
}

#[test]
fn ml_prefers_traces_like_its_positives() {
    let mut ml = MaxLikelihood::new(4);
    // Proposition 0: InFrontOf, 1: Contact. Negative traces are ignored.
    ml.learn(&[vec![0], vec![1]], Label::Violation);
    assert_eq!(ml.size(), 0);
    ml.learn(&[vec![0], vec![1]], Label::Success);
    assert_eq!(ml.size(), 4);
    // Half the steps each, like the positive, scores higher than neither.
    let like = ml.score(&[1, 1], 2);
    let unlike = ml.score(&[0, 0], 2);
    assert!(like > unlike, "{like} <= {unlike}");
    assert_eq!(MaxLikelihood::depth_for("deliver"), 6);
    assert_eq!(MaxLikelihood::depth_for("go"), 4);
}

#[test]
fn baselines_learn_from_demonstrations_and_act() {
    let tasks = scenarios::builtin(WorldKind::ThreeD, "go").unwrap();
    let teacher = Teacher::builtin(WorldKind::ThreeD, "go").unwrap();
    let shown = teacher.demonstrate(&tasks[0], 0).unwrap();
    let (demo, label) = (shown.execution, shown.label);
    assert_eq!(label, Label::Success);
    let signature = teacher.truth().signature().clone();
    let end = demo.steps.last().map(|s| s.state.clone());
    let trace = demo.trace().states;
    for kind in [MethodKind::Ml, MethodKind::Irl, MethodKind::IrlUnpadded] {
        let mut method = Baseline::new(kind, signature.clone(), Engine::Native).unwrap();
        // Knowing nothing, a baseline does nothing.
        assert!(method.execute(&tasks[0], 0).unwrap().steps.is_empty());
        method
            .learn(&Example {
                states: &trace,
                label,
                demonstration: true,
                task: &tasks[0],
                seed: 0,
                end_state: end.as_deref(),
            })
            .unwrap();
        assert!(method.size() > 0, "{kind:?}");
        let run = method.execute(&tasks[0], 0).unwrap();
        assert!(!run.steps.is_empty(), "{kind:?}");
        if kind != MethodKind::Ml {
            assert_eq!(
                run.steps.len(),
                30,
                "IRL has no stop rule: it acts for the horizon"
            );
        }
    }
    assert_eq!(MethodKind::parse("irl").unwrap(), MethodKind::Irl);
    assert!(MethodKind::parse("svm").is_err());
}

#[test]
fn wilson_intervals_hold_the_fraction_and_stay_in_bounds() {
    use enact_teach::experiment::wilson;
    // Known values: 0 of 15 is [0, 0.204]; 15 of 15 is [0.796, 1]; 8 of 15 is [0.301, 0.752].
    let close = |a: f64, b: f64| (a - b).abs() < 1e-3;
    let (lo, hi) = wilson(0.0, 15.0);
    assert!(close(lo, 0.0) && close(hi, 0.2039), "{lo} {hi}");
    let (lo, hi) = wilson(1.0, 15.0);
    assert!(close(lo, 0.7961) && close(hi, 1.0), "{lo} {hi}");
    let (lo, hi) = wilson(8.0 / 15.0, 15.0);
    assert!(close(lo, 0.3014) && close(hi, 0.7518), "{lo} {hi}");
    for k in 0..=30 {
        let p = f64::from(k) / 30.0;
        let (lo, hi) = wilson(p, 30.0);
        assert!((0.0..=p).contains(&lo) && (p..=1.0).contains(&hi));
    }
}
