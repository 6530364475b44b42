//! The planners against the ground-truth verbs: A* in the deterministic 3D world, UCT in the
//! stochastic 2D world, and exact replay from a seed.

use enact_exec::{
    execute, ground_truth, ExecConfig, Execution, NativeRelations, NativeWorld, PlannerChoice,
    PlannerModel, Planning,
};
use enact_planning::{AstarConfig, UctConfig};
use enact_vfsm::{Binding, Outcome};
use enact_worlds::Scenario;
use std::path::{Path, PathBuf};

fn scenarios(dir: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../worlds/scenarios")
        .join(dir);
    let mut out: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    out.sort();
    out
}

fn run(path: &Path, planner: PlannerChoice, seed: u64) -> Execution {
    let scenario = Scenario::parse(&std::fs::read_to_string(path).unwrap()).unwrap();
    let verb = ground_truth::load(scenario.world, &scenario.command.verb).unwrap();
    let binding: String = scenario
        .command
        .binding
        .iter()
        .map(|(r, o)| format!("{r}={o}"))
        .collect::<Vec<_>>()
        .join(",");
    let binding = Binding::parse(&binding, verb.signature()).unwrap();
    let model = PlannerModel {
        world: Box::new(NativeWorld::new(scenario.clone())),
        relations: Box::new(NativeRelations::default()),
    };
    let mut env = NativeWorld::new(scenario);
    let config = ExecConfig { horizon: 30, seed };
    execute(
        &mut env,
        &mut NativeRelations::default(),
        model,
        std::sync::Arc::new(verb) as std::sync::Arc<dyn enact_exec::VerbMachine>,
        &binding,
        &config,
        &mut Planning::Native(planner),
    )
    .unwrap()
}

#[test]
fn astar_carries_out_every_3d_go_and_deliver() {
    for dir in ["3d/go", "3d/deliver"] {
        for path in scenarios(dir) {
            let e = run(&path, PlannerChoice::Astar(AstarConfig::default()), 0);
            let actions: Vec<&str> = e.steps.iter().map(|s| s.action.as_str()).collect();
            assert_eq!(
                e.outcome,
                Outcome::Success,
                "{}: {actions:?}",
                path.display()
            );
        }
    }
}

fn uct_rate(dir: &str, seeds: u64) -> (usize, usize, Vec<String>) {
    let paths = scenarios(dir);
    let mut ok = 0;
    let mut failures = Vec::new();
    let total = seeds as usize;
    for seed in 0..seeds {
        let path = &paths[seed as usize % paths.len()];
        let e = run(
            path,
            PlannerChoice::Uct(UctConfig {
                gamma: 0.8,
                ..UctConfig::default()
            }),
            seed,
        );
        if e.outcome == Outcome::Success {
            ok += 1;
        } else {
            failures.push(format!("{} seed {seed}: {}", path.display(), e.outcome));
        }
    }
    (ok, total, failures)
}

#[test]
fn uct_carries_out_go_in_the_2d_world() {
    let (ok, total, failures) = uct_rate("2d/go", 24);
    eprintln!("UCT go: {ok}/{total}");
    assert!(
        ok * 10 >= total * 9,
        "{ok}/{total} succeeded; failures: {failures:#?}"
    );
}

#[test]
fn uct_carries_out_intercept_in_the_2d_world() {
    let (ok, total, failures) = uct_rate("2d/intercept", 24);
    eprintln!("UCT intercept: {ok}/{total}");
    assert!(
        ok * 10 >= total * 9,
        "{ok}/{total} succeeded; failures: {failures:#?}"
    );
}

#[test]
fn the_same_seed_gives_the_same_execution() {
    let path = &scenarios("2d/intercept")[1];
    let uct = PlannerChoice::Uct(UctConfig::default());
    let strip = |e: Execution| -> Vec<(String, Vec<u64>, Vec<String>)> {
        e.steps
            .into_iter()
            .map(|s| {
                (
                    s.action,
                    s.state.iter().map(|v| v.to_bits()).collect(),
                    s.fluents,
                )
            })
            .collect()
    };
    let (a, b) = (run(path, uct, 7), run(path, uct, 7));
    assert_eq!(a.trace(), b.trace());
    assert_eq!(strip(a), strip(b));
    let c = run(path, uct, 8);
    assert_ne!(
        strip(run(path, uct, 7)),
        strip(c),
        "another seed, another run"
    );
}

/// One place chooses the planner: by world, with the verb's discount from the ground-truth data
/// (go-via's 0.9 comes from `worlds/verbs/verbs.toml`, not from its name in code), and what the
/// user asked for on top.
#[test]
fn the_planner_is_chosen_by_world_and_verb_data() {
    use enact_exec::{PlannerChoice, PlannerRequest};
    use enact_worlds::WorldKind;
    let gamma = |verb: &str| match PlannerChoice::for_verb(WorldKind::TwoD, verb) {
        PlannerChoice::Uct(c) => c.gamma,
        other => panic!("{other:?}"),
    };
    assert_eq!(gamma("go-via"), 0.9);
    assert_eq!(gamma("go"), 0.8);
    assert_eq!(gamma("a-verb-of-my-own"), 0.8);
    assert!(matches!(
        PlannerChoice::for_verb(WorldKind::ThreeD, "deliver"),
        PlannerChoice::Astar(c) if c.max_expansions == 10_000
    ));
    let asked = PlannerRequest {
        algorithm: Some("uct"),
        gamma: Some(0.5),
        iterations: Some(7),
        ..PlannerRequest::default()
    };
    assert!(matches!(
        PlannerChoice::requested(WorldKind::ThreeD, "go", &asked),
        Ok(PlannerChoice::Uct(c)) if c.gamma == 0.5 && c.iterations == 7
    ));
    let wrong = PlannerRequest {
        algorithm: Some("dijkstra"),
        ..PlannerRequest::default()
    };
    let err = PlannerChoice::requested(WorldKind::TwoD, "go", &wrong).unwrap_err();
    assert!(err
        .to_string()
        .contains("unknown planner `dijkstra` (astar or uct)"));
}
