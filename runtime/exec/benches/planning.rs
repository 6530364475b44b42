//! Planning costs.
//!
//! - `decision/uct_2d_go_{native,wasm}`: one UCT decision (500 simulations) from the start of a
//!   2D `go` scenario, with the world, relations and planner linked natively or as components.
//! - `decision/astar_3d_go_{native,wasm}`: one A* search from the start of a 3D `go` scenario
//!   (the expansions per second are printed).
//! - At the end, `go-via` taught directly against `go-via` composed from `go`: the machine
//!   sizes and the planning time of whole executions over the shipped `go-via` scenarios.
//!
//! Run with `cargo bench -p enact-exec --bench planning`.

use criterion::{criterion_group, criterion_main, Criterion};
use enact_exec::{
    execute, ground_truth, ComponentRelations, ComponentWorld, ExecConfig, Execution,
    NativeRelations, NativeWorld, PlannerChoice, PlannerModel, Planning,
};
use enact_host::{FluentExtractor, Planner, Runtime, Sandbox, WorldModel};
use enact_planning::{AstarConfig, UctConfig};
use enact_vfsm::{Binding, Label, Outcome, VerbModel};
use enact_worlds::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

fn scenario_text(rel: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../worlds/scenarios")
            .join(rel),
    )
    .expect("scenario")
}

fn binding(s: &Scenario, verb: &VerbModel) -> Binding {
    let text: Vec<String> = s
        .command
        .binding
        .iter()
        .map(|(r, o)| format!("{r}={o}"))
        .collect();
    Binding::parse(&text.join(","), verb.signature()).expect("binding")
}

fn native_run(
    s: &Scenario,
    verb: &Arc<VerbModel>,
    planner: PlannerChoice,
    horizon: u32,
    seed: u64,
) -> Execution {
    let model = PlannerModel {
        world: Box::new(NativeWorld {
            scenario: s.clone(),
        }),
        relations: Box::new(NativeRelations::default()),
    };
    let b = binding(s, verb);
    execute(
        &mut NativeWorld {
            scenario: s.clone(),
        },
        &mut NativeRelations::default(),
        model,
        verb.clone(),
        &b,
        &ExecConfig { horizon, seed },
        &mut Planning::Native(planner),
    )
    .expect("execute")
}

struct Components {
    runtime: Runtime,
}

impl Components {
    fn load(&self, name: &str) -> enact_host::Loaded {
        let b = enact_builtin_plugins::builtin(name).expect("builtin");
        self.runtime.load_bytes(b.name, b.wasm).expect("load")
    }

    fn run(
        &self,
        text: &str,
        verb: &Arc<VerbModel>,
        planner: &mut Planner,
        horizon: u32,
        seed: u64,
    ) -> Execution {
        let s = Scenario::parse(text).expect("scenario");
        let (worlds, spatial) = (self.load("worlds"), self.load("spatial-fluents"));
        let world = || ComponentWorld {
            world: WorldModel::new(&worlds, Sandbox::default(), vec![]).expect("world"),
            scenario: text.to_string(),
        };
        let relations = || ComponentRelations {
            extractor: FluentExtractor::new(&spatial, Sandbox::default(), vec![]).expect("x"),
        };
        let model = PlannerModel {
            world: Box::new(world()),
            relations: Box::new(relations()),
        };
        let b = binding(&s, verb);
        execute(
            &mut world(),
            &mut relations(),
            model,
            verb.clone(),
            &b,
            &ExecConfig { horizon, seed },
            &mut Planning::Component(planner),
        )
        .expect("execute")
    }
}

fn planning(c: &mut Criterion) {
    let components = Components {
        runtime: Runtime::new().expect("runtime"),
    };
    let go2d_text = scenario_text("2d/go/09.toml");
    let go2d = Scenario::parse(&go2d_text).expect("scenario");
    let go3d_text = scenario_text("3d/go/12.toml");
    let go3d = Scenario::parse(&go3d_text).expect("scenario");
    let go_2d = Arc::new(ground_truth::load(go2d.world, "go").expect("ground truth"));
    let go_3d = Arc::new(ground_truth::load(go3d.world, "go").expect("ground truth"));
    let uct = PlannerChoice::Uct(UctConfig::default());
    let astar = PlannerChoice::Astar(AstarConfig::default());
    let mut uct_component =
        Planner::new(&components.load("uct"), Sandbox::default(), vec![]).expect("uct");
    let mut astar_component =
        Planner::new(&components.load("astar"), Sandbox::default(), vec![]).expect("astar");

    let mut group = c.benchmark_group("decision");
    group.sample_size(10);
    group.bench_function("uct_2d_go_native", |b| {
        b.iter(|| black_box(native_run(&go2d, &go_2d, uct, 1, 3)))
    });
    group.bench_function("uct_2d_go_wasm", |b| {
        b.iter(|| black_box(components.run(&go2d_text, &go_2d, &mut uct_component, 1, 3)))
    });
    group.bench_function("astar_3d_go_native", |b| {
        b.iter(|| black_box(native_run(&go3d, &go_3d, astar, 1, 0)))
    });
    group.bench_function("astar_3d_go_wasm", |b| {
        b.iter(|| black_box(components.run(&go3d_text, &go_3d, &mut astar_component, 1, 0)))
    });
    group.finish();

    // Expansions per second from one search each.
    let e = native_run(&go3d, &go_3d, astar, 1, 0);
    let w = components.run(&go3d_text, &go_3d, &mut astar_component, 1, 0);
    let rate = |x: &Execution| x.steps[0].expanded as f64 / (x.steps[0].planning_ms / 1e3);
    println!(
        "A* on 3d/go/12 from the start: {} expansions; native {:.0} expansions/s, wasm {:.0} expansions/s ({:.2}x)",
        e.steps[0].expanded,
        rate(&e),
        rate(&w),
        rate(&e) / rate(&w)
    );
    let e = native_run(&go2d, &go_2d, uct, 1, 3);
    let w = components.run(&go2d_text, &go_2d, &mut uct_component, 1, 3);
    println!(
        "UCT on 2d/go/09, first decision (500 simulations): native {:.1} ms, wasm {:.1} ms ({:.2}x)",
        e.steps[0].planning_ms,
        w.steps[0].planning_ms,
        w.steps[0].planning_ms / e.steps[0].planning_ms
    );

    // go-via taught directly (learned from demonstrations) against go-via composed from go.
    let composed = Arc::new(ground_truth::load(go2d.world, "go-via").expect("go-via"));
    let mut direct = VerbModel::new(composed.signature().clone());
    let vias: Vec<Scenario> = (1..=6)
        .map(|i| Scenario::parse(&scenario_text(&format!("2d/go-via/{i:02}.toml"))).expect("s"))
        .collect();
    let via_uct = PlannerChoice::Uct(UctConfig {
        gamma: 0.9,
        ..UctConfig::default()
    });
    for (i, s) in vias.iter().enumerate() {
        // The teacher's demonstration: the ground truth carried out, labelled by its outcome.
        let demo = native_run(s, &composed, via_uct, 30, 100 + i as u64);
        let label = match demo.outcome {
            Outcome::Success => Label::Success,
            Outcome::Violation => Label::Violation,
            Outcome::Incomplete => Label::Incomplete,
        };
        direct.learn(&demo.trace().states, label).expect("learn");
    }
    let direct = Arc::new(direct);
    let mut report = |name: &str, verb: &Arc<VerbModel>| {
        let (mut ms, mut ok) = (0.0, 0);
        for (i, s) in vias.iter().enumerate() {
            let e = native_run(s, verb, via_uct, 30, i as u64);
            ms += e.planning_ms();
            ok += usize::from(e.outcome == Outcome::Success);
        }
        println!(
            "go-via {name}: machine of {} states and {} edges; {ok}/{} executions succeeded; {:.0} ms of planning in all",
            verb.machine().state_count(),
            verb.machine().edge_count(),
            vias.len(),
            ms
        );
        ms
    };
    let t_direct = report("taught directly from 6 demonstrations", &direct);
    let t_composed = report("composed from go", &composed);
    println!(
        "planning time, taught directly / composed: {:.2}",
        t_direct / t_composed
    );
}

criterion_group!(benches, planning);
criterion_main!(benches);
