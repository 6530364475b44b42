//! Planning costs.
//!
//! - `decision/uct_2d_go_{native,wasm}`: one UCT decision (500 simulations) from the start of a
//!   2D `go` scenario, with the world, relations and planner linked natively or as components.
//! - `decision/astar_3d_go_{native,wasm}`: one A* search from the start of a 3D `go` scenario
//!   (the expansions per second are printed).
//! - After them, the UCT decision's cost floor: the world steps, relation extractions and verb
//!   steps its simulations made, replayed alone, natively and through the world and relation
//!   components (the least a decision through those components can cost, whatever the planner).
//! - With `ENACT_BENCH_MONOLITH` naming the built `plugins/experiments/monolithic-uct`: the
//!   same decision with the planner, world, relations and tracking inside one component.
//! - At the end, `go-via` taught directly against `go-via` composed from `go`: the machine
//!   sizes and the planning time of whole executions over the shipped `go-via` scenarios.
//!
//! Run with `cargo bench -p enact-components --bench planning`.

use criterion::{criterion_group, criterion_main, Criterion};
use enact_components::{ComponentRelations, ComponentWorld, HostCombined};
use enact_exec::combined::{Lifting, Node, SharedCombined};
use enact_exec::{
    execute, ground_truth, Combined, ExecConfig, Execution, NativeRelations, NativeWorld,
    PlannerChoice, PlannerModel, Planning, Relations, VerbMachine, WorldSim,
};
use enact_host::{FluentExtractor, Planner, Runtime, Sandbox, WorldModel};
use enact_planning::{astar, uct, AstarConfig, UctConfig};
use enact_vfsm::{Binding, Learner, Outcome, VerbModel};
use enact_worlds::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The allocator of the `enact` binary (`runtime/cli/src/main.rs`): a search allocates a node,
/// a state and three bitsets a step, and under glibc's allocator the native decision timed here
/// was not the one users run.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn scenario_text(rel: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../worlds/scenarios")
            .join(rel),
    )
    .expect("scenario")
}

fn binding(s: &Scenario, verb: &VerbModel) -> Binding {
    let text = s.command.binding_pairs();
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
        world: Box::new(NativeWorld::unmemoised(s.clone())),
        relations: Box::new(NativeRelations::default()),
    };
    let b = binding(s, verb);
    execute(
        &mut NativeWorld::unmemoised(s.clone()),
        &mut NativeRelations::default(),
        model,
        verb.clone() as Arc<dyn VerbMachine>,
        &b,
        &ExecConfig { horizon, seed },
        &mut Planning::Native(planner),
    )
    .expect("execute")
}

/// One decision's search problem, the same for both paths: the start of a scenario.
struct Decision {
    text: String,
    scenario: Scenario,
    verb: Arc<VerbModel>,
    lifting: Arc<Lifting>,
    root: Node,
    actions: u32,
}

impl Decision {
    fn new(rel: &str, verb: &str) -> Decision {
        let text = scenario_text(rel);
        let scenario = Scenario::parse(&text).expect("scenario");
        let verb = Arc::new(ground_truth::load(scenario.world, verb).expect("ground truth"));
        let vocabulary = enact_worlds::vocabulary(&scenario);
        let mut relations = NativeRelations::default();
        let fluents = relations.declare(&vocabulary).expect("declare");
        let lifting = Arc::new(Lifting::new(
            &fluents,
            &vocabulary,
            verb.as_ref(),
            &binding(&scenario, &verb),
        ));
        let state = enact_worlds::reset(&scenario, 0);
        let observed = relations.extract(None, &state).expect("extract");
        let root = Node::start(verb.as_ref(), &lifting, state, observed).expect("start");
        Decision {
            actions: vocabulary.actions.len() as u32,
            text,
            scenario,
            verb,
            lifting,
            root,
        }
    }

    fn combined(
        &self,
        world: Box<dyn WorldSim + Send>,
        relations: Box<dyn Relations + Send>,
    ) -> Combined {
        let mut relations = relations;
        relations
            .declare(&enact_worlds::vocabulary(&self.scenario))
            .expect("declare");
        Combined::new(
            world,
            relations,
            self.verb.clone() as Arc<dyn VerbMachine>,
            self.lifting.clone(),
            self.actions,
            self.root.clone(),
        )
    }

    fn native(&self) -> Combined {
        self.combined(
            Box::new(NativeWorld::unmemoised(self.scenario.clone())),
            Box::new(NativeRelations::default()),
        )
    }

    /// The world and relation components, the world reset to this scenario.
    fn component_parts(&self, runtime: &Runtime) -> (ComponentWorld, ComponentRelations) {
        let load = |name: &str| {
            let b = enact_builtin_plugins::builtin(name).expect("builtin");
            runtime.load_builtin(b.name, b.wasm).expect("load")
        };
        let mut world = ComponentWorld {
            world: WorldModel::new(&load("worlds"), Sandbox::default(), vec![]).expect("world"),
            scenario: self.text.clone(),
        };
        world.reset(0).expect("reset");
        let relations = ComponentRelations {
            extractor: FluentExtractor::new(&load("spatial-fluents"), Sandbox::default(), vec![])
                .expect("relations"),
        };
        (world, relations)
    }

    fn components(&self, runtime: &Runtime) -> Combined {
        let (world, relations) = self.component_parts(runtime);
        self.combined(Box::new(world), Box::new(relations))
    }
}

fn planner(runtime: &Runtime, name: &str, model: &Arc<Mutex<Combined>>) -> Planner {
    let b = enact_builtin_plugins::builtin(name).expect("builtin");
    let mut p = Planner::new(
        &runtime.load_builtin(b.name, b.wasm).expect("load"),
        Sandbox::default(),
        vec![],
    )
    .expect("planner");
    p.set_combined_model(Box::new(HostCombined(SharedCombined(model.clone()))));
    p
}

fn planning(c: &mut Criterion) {
    let runtime = Runtime::new().expect("runtime");
    let go2d = Decision::new("2d/go/09.toml", "go");
    let go3d = Decision::new("3d/go/12.toml", "go");
    let uct_config = UctConfig {
        seed: 3,
        ..UctConfig::default()
    };
    let astar_config = AstarConfig::default();
    let (mut uct_native, mut astar_native) = (go2d.native(), go3d.native());
    let uct_shared = Arc::new(Mutex::new(go2d.components(&runtime)));
    let astar_shared = Arc::new(Mutex::new(go3d.components(&runtime)));
    let mut uct_component = planner(&runtime, "uct", &uct_shared);
    let mut astar_component = planner(&runtime, "astar", &astar_shared);
    // Every search starts cold: the combined model's step cache would otherwise replay the
    // previous iteration's simulations.
    let reroot = |m: &Arc<Mutex<Combined>>, d: &Decision| {
        let mut m = m.lock().expect("lock");
        m.forget_steps();
        m.reroot(d.root.clone());
    };

    let mut group = c.benchmark_group("decision");
    group.sample_size(10);
    group.bench_function("uct_2d_go_native", |b| {
        b.iter(|| {
            uct_native.forget_steps();
            uct_native.reroot(go2d.root.clone());
            black_box(uct(&mut uct_native, uct_config).expect("uct"))
        })
    });
    group.bench_function("uct_2d_go_wasm", |b| {
        b.iter(|| {
            reroot(&uct_shared, &go2d);
            black_box(uct_component.recommend(3, 30).expect("uct"))
        })
    });
    group.bench_function("astar_3d_go_native", |b| {
        b.iter(|| {
            astar_native.forget_steps();
            astar_native.reroot(go3d.root.clone());
            black_box(astar(&mut astar_native, astar_config).expect("astar"))
        })
    });
    group.bench_function("astar_3d_go_wasm", |b| {
        b.iter(|| {
            reroot(&astar_shared, &go3d);
            black_box(astar_component.recommend(0, 30).expect("astar"))
        })
    });
    group.finish();

    // Direct ratios (criterion reports each figure, not their ratio).
    let time = |f: &mut dyn FnMut() -> u64| {
        let mut best = (f64::MAX, 0);
        for _ in 0..5 {
            let t = std::time::Instant::now();
            let n = f();
            let elapsed = t.elapsed().as_secs_f64();
            if elapsed < best.0 {
                best = (elapsed, n);
            }
        }
        best
    };
    let (tn, nn) = time(&mut || {
        astar_native.forget_steps();
        astar_native.reroot(go3d.root.clone());
        astar(&mut astar_native, astar_config)
            .expect("astar")
            .expanded
    });
    let (tw, nw) = time(&mut || {
        reroot(&astar_shared, &go3d);
        astar_component.recommend(0, 30).expect("astar").expanded
    });
    println!(
        "A* on 3d/go/12 from the start: {nn} expansions; native {:.0} expansions/s, wasm {:.0} expansions/s ({:.2}x slower in wasm; {nw} expansions)",
        nn as f64 / tn,
        nw as f64 / tw,
        tw / tn
    );
    let (tn, _) = time(&mut || {
        uct_native.forget_steps();
        uct_native.reroot(go2d.root.clone());
        uct(&mut uct_native, uct_config).expect("uct").expanded
    });
    let (tw, _) = time(&mut || {
        reroot(&uct_shared, &go2d);
        uct_component.recommend(3, 30).expect("uct").expanded
    });
    println!(
        "UCT on 2d/go/09, one decision of 500 simulations: native {:.1} ms, wasm {:.1} ms ({:.2}x)",
        tn * 1e3,
        tw * 1e3,
        tw / tn
    );

    uct_floor(&go2d, &runtime, uct_config, tn, tw);
    if let Some(path) = std::env::var_os(MONOLITH) {
        monolith(
            Path::new(&path),
            &runtime,
            &uct_shared,
            &mut uct_native,
            &go2d,
            uct_config,
        );
    }

    // go-via taught directly (learned from demonstrations, by each learner) against go-via
    // composed from go: the paper's comparison of planning time (80 s against 8 s).
    let composed = Arc::new(ground_truth::load(go2d.scenario.world, "go-via").expect("go-via"));
    let mut direct = VerbModel::new(composed.signature().clone());
    let mut direct_signature =
        VerbModel::with_learner(composed.signature().clone(), Learner::signature());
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
        let label = demo.outcome;
        direct.learn(&demo.trace().states, label).expect("learn");
        direct_signature
            .learn(&demo.trace().states, label)
            .expect("learn");
    }
    let (direct, direct_signature) = (Arc::new(direct), Arc::new(direct_signature));
    let report = |name: &str, verb: &Arc<VerbModel>| {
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
    let t_direct = report(
        "taught directly from 6 demonstrations (core paths)",
        &direct,
    );
    let t_signature = report(
        "taught directly from 6 demonstrations (signature learner)",
        &direct_signature,
    );
    let t_composed = report("composed from go", &composed);
    println!(
        "planning time, taught directly / composed: {:.2} (core paths), {:.2} (signature learner)",
        t_direct / t_composed,
        t_signature / t_composed
    );
}

/// Names the built experiment `plugins/experiments/monolithic-uct` (its Cargo.toml says how to
/// build it): the UCT decision with the planner, world, relations and tracking in one component.
const MONOLITH: &str = "ENACT_BENCH_MONOLITH";

/// The UCT decision inside one component against the native one, three times (each the best of
/// ten, alternated), loaded as the built-in components are (no deadline checks). No boundary is
/// crossed inside it, so this is the floor of any composition of the planner, world and
/// extractor components.
fn monolith(
    path: &Path,
    runtime: &Runtime,
    model: &Arc<Mutex<Combined>>,
    native: &mut Combined,
    d: &Decision,
    config: UctConfig,
) {
    let wasm = std::fs::read(path).expect("the monolithic-uct component");
    let loaded = runtime.load_builtin("monolithic-uct", &wasm).expect("load");
    let mut planner = Planner::new(&loaded, Sandbox::default(), vec![]).expect("planner");
    // Never called: the component has its own world and relations.
    planner.set_combined_model(Box::new(HostCombined(SharedCombined(model.clone()))));
    let mut decide_native = || {
        native.forget_steps();
        native.reroot(d.root.clone());
        uct(native, config).expect("uct")
    };
    let (native_plan, inside) = (
        decide_native(),
        planner.recommend(config.seed, 30).expect("monolith"),
    );
    assert_eq!(
        native_plan.actions, inside.actions,
        "the monolith decides otherwise"
    );
    // Alternated, the best of ten each: the machine's load drifts between a run of one and a
    // run of the other.
    let timed = |f: &mut dyn FnMut()| {
        let t = std::time::Instant::now();
        f();
        t.elapsed().as_secs_f64()
    };
    for _ in 0..3 {
        let (mut tn, mut tm) = (f64::MAX, f64::MAX);
        for _ in 0..10 {
            tn = tn.min(timed(&mut || {
                black_box(decide_native());
            }));
            tm = tm.min(timed(&mut || {
                black_box(planner.recommend(config.seed, 30).expect("monolith"));
            }));
        }
        println!(
            "UCT on 2d/go/09 in one component (planner, world, relations, tracking): {:.2} ms, native {:.2} ms ({:.2}x)",
            tm * 1e3,
            tn * 1e3,
            tm / tn
        );
    }
}

/// The cost floor of a UCT decision: the world steps, relation extractions and verb steps its
/// simulations made, replayed alone (no tree, no search nodes), natively and through the world
/// and relation components, against the decisions' own times (s). Prints each floor per ply,
/// split into free and contact steps, and what the components' floor is of the native one.
fn uct_floor(
    d: &Decision,
    runtime: &Runtime,
    config: UctConfig,
    decision_native: f64,
    decision_wasm: f64,
) {
    /// Logs every step a search makes.
    struct Logged {
        inner: Combined,
        steps: Vec<(u32, u32, u64)>,
    }
    impl enact_planning::Mdp for Logged {
        type Node = u32;
        type Error = enact_exec::ExecError;
        fn root(&mut self) -> u32 {
            self.inner.root()
        }
        fn action_count(&mut self) -> u32 {
            self.inner.action_count()
        }
        fn step(
            &mut self,
            origin: u32,
            action: u32,
            seed: u64,
        ) -> Result<enact_planning::Transition<u32>, Self::Error> {
            self.steps.push((origin, action, seed));
            self.inner.step(origin, action, seed)
        }
        fn heuristic(&mut self, node: u32) -> Result<Option<u32>, Self::Error> {
            self.inner.heuristic(node)
        }
        fn fingerprint(&mut self, node: u32) -> Result<u64, Self::Error> {
            self.inner.fingerprint(node)
        }
    }
    let mut logged = Logged {
        inner: d.native(),
        steps: Vec::new(),
    };
    uct(&mut logged, config).expect("uct");
    let plies: Vec<(Node, u32, u64)> = logged
        .steps
        .iter()
        .map(|&(o, a, s)| (logged.inner.node(o).expect("held").clone(), a, s))
        .collect();
    let contact: Vec<bool> = plies
        .iter()
        .map(|(n, a, s)| enact_worlds::world2d::contact_ticks(&d.scenario, &n.state, *a, *s) > 0)
        .collect();
    let (mut native_world, mut native_relations) = (
        NativeWorld::unmemoised(d.scenario.clone()),
        NativeRelations::default(),
    );
    let (mut world, mut relations) = d.component_parts(runtime);
    for r in [&mut native_relations as &mut dyn Relations, &mut relations] {
        r.declare(&enact_worlds::vocabulary(&d.scenario))
            .expect("declare");
    }
    // The same work on both sides: the components reach the native states to the bit.
    for (node, action, seed) in &plies {
        let native = native_world
            .step(&node.state, *action, *seed)
            .expect("step");
        let component = world.step(&node.state, *action, *seed).expect("step");
        assert!(
            native
                .iter()
                .map(|v| v.to_bits())
                .eq(component.iter().map(|v| v.to_bits())),
            "the world component and the native world differ"
        );
    }
    // Best of seven replays each, native and components taking turns, so that the machine's
    // load moves both alike.
    let (mut native, mut components) = (Floor::unmeasured(), Floor::unmeasured());
    for _ in 0..7 {
        native.keep_least(replay(
            d,
            &plies,
            &contact,
            &mut native_world,
            &mut native_relations,
        ));
        components.keep_least(replay(d, &plies, &contact, &mut world, &mut relations));
    }
    let n = plies.len();
    let touching = contact.iter().filter(|&&c| c).count();
    let per_ply = |f: &Floor| {
        format!(
            "free world step {:.2} us, contact world step {:.1} us, relations {:.2} us, tracking {:.2} us",
            f.world_free / (n - touching).max(1) as f64 * 1e6,
            f.world_contact / touching.max(1) as f64 * 1e6,
            f.extract / n as f64 * 1e6,
            f.track / n as f64 * 1e6,
        )
    };
    println!(
        "UCT floor on 2d/go/09: {n} plies ({touching} with a contact); per ply: {}; floor {:.1} ms = {:.2} us per ply; the decision {:.1} ms is {:.2}x its floor",
        per_ply(&native),
        native.total() * 1e3,
        native.total() / n as f64 * 1e6,
        decision_native * 1e3,
        decision_native / native.total()
    );
    println!(
        "The same plies through the world and relation components (tracking native): per ply: {}; floor {:.1} ms, {:.2}x the native floor (world steps {:.2}x, relations {:.2}x); the decision through components {:.1} ms is {:.2}x this floor. No planner can take a decision through these components in less than {:.2}x the native floor.",
        per_ply(&components),
        components.total() * 1e3,
        components.total() / native.total(),
        (components.world_free + components.world_contact) / (native.world_free + native.world_contact),
        components.extract / native.extract,
        decision_wasm * 1e3,
        decision_wasm / components.total(),
        components.total() / native.total()
    );
}

/// The time a decision's plies took, replayed, each part summed over every ply.
#[derive(Default)]
struct Floor {
    world_free: f64,
    world_contact: f64,
    extract: f64,
    track: f64,
}

impl Floor {
    fn unmeasured() -> Floor {
        Floor {
            world_free: f64::MAX,
            world_contact: f64::MAX,
            extract: f64::MAX,
            track: f64::MAX,
        }
    }

    /// Keeps, part by part, the least of this and `other`.
    fn keep_least(&mut self, other: Floor) {
        self.world_free = self.world_free.min(other.world_free);
        self.world_contact = self.world_contact.min(other.world_contact);
        self.extract = self.extract.min(other.extract);
        self.track = self.track.min(other.track);
    }

    fn total(&self) -> f64 {
        self.world_free + self.world_contact + self.extract + self.track
    }
}

/// Replays `plies` once through `world` and `relations` (declared), with the verb's tracking
/// natively.
fn replay(
    d: &Decision,
    plies: &[(Node, u32, u64)],
    contact: &[bool],
    world: &mut dyn WorldSim,
    relations: &mut dyn Relations,
) -> Floor {
    let mut floor = Floor::default();
    for ((node, action, seed), &touches) in plies.iter().zip(contact) {
        let t = std::time::Instant::now();
        let next = world.step(&node.state, *action, *seed).expect("step");
        let w = t.elapsed().as_secs_f64();
        if touches {
            floor.world_contact += w;
        } else {
            floor.world_free += w;
        }
        let t = std::time::Instant::now();
        let fluents = relations
            .extract(Some(&node.state), &next)
            .expect("extract");
        floor.extract += t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        black_box(
            node.then(d.verb.as_ref(), &d.lifting, next, fluents)
                .expect("then"),
        );
        floor.track += t.elapsed().as_secs_f64();
    }
    floor
}

criterion_group!(benches, planning);
criterion_main!(benches);
