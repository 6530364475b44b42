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

/// Along random walks through the combined model, every node's relational states are those its
/// fluents lift to, whether the step repeated the full relational state (and took the previous
/// node's verb state) or not: the reuse on repeats is exact.
#[test]
fn a_node_carries_the_relational_states_of_its_fluents() {
    use enact_exec::combined::{Lifting, Node};
    use enact_exec::{Combined, Relations, VerbMachine};
    use enact_planning::Mdp;
    use std::sync::Arc;
    for (file, verb_name) in [("2d/go/09.toml", "go"), ("2d/go-via/01.toml", "go-via")] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../worlds/scenarios")
            .join(file);
        let scenario =
            Scenario::parse(&std::fs::read_to_string(&path).expect("scenario")).expect("parse");
        let verb = Arc::new(ground_truth::load(scenario.world, verb_name).expect("ground truth"));
        let binding = Binding::parse(
            &scenario.command.binding_pairs().join(","),
            verb.signature(),
        )
        .expect("binding");
        let vocabulary = enact_worlds::vocabulary(&scenario);
        let mut relations = NativeRelations::default();
        let fluents = relations.declare(&vocabulary).expect("declare");
        let lifting = Arc::new(Lifting::new(&fluents, &vocabulary, verb.as_ref(), &binding));
        let state = enact_worlds::reset(&scenario, 0);
        let observed = relations.extract(None, &state).expect("extract");
        let root = Node::start(verb.as_ref(), &lifting, state, observed).expect("start");
        let mut combined = Combined::new(
            Box::new(NativeWorld::unmemoised(scenario.clone())),
            Box::new(relations),
            verb.clone() as Arc<dyn VerbMachine>,
            lifting.clone(),
            vocabulary.actions.len() as u32,
            root,
        );
        let (mut draw, mut repeats, mut moves) = (0x9E37_79B9_7F4A_7C15u64, 0, 0);
        for _walk in 0..40 {
            let mut at = combined.root();
            for _ in 0..30 {
                draw = draw
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let action = ((draw >> 33) % u64::from(combined.action_count())) as u32;
                let step = combined.step(at, action, draw).expect("step");
                let (before, after) = (
                    combined.node(at).expect("origin").observed.clone(),
                    combined.node(step.next).expect("next"),
                );
                assert_eq!(after.relational, lifting.lift(&after.fluents), "{file}");
                assert_eq!(after.observed, lifting.lift_full(&after.fluents), "{file}");
                if after.observed == before {
                    repeats += 1;
                } else {
                    moves += 1;
                }
                if step.terminal {
                    break;
                }
                at = step.next;
            }
        }
        assert!(
            repeats > 0 && moves > 0,
            "{file}: {repeats} repeats, {moves} moves"
        );
    }
}
