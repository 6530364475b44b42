//! What recording to Rerun costs an execution.
//!
//! - `recording/<case>/off`: one execution, natively linked, recorder off.
//! - `recording/<case>/save`: the same execution streamed live to an `.rrd` file: the sink
//!   opened, the blueprint and the machine sent, every step logged (world, fluents, relations,
//!   active states, the plan simulated and drawn), the file flushed and closed.
//!
//! Cases: `deliver-3d` (A*, 4 steps, about 2 ms in all: the worst case for the ratio, since
//! opening and closing a recording costs milliseconds) and `intercept-2d` (UCT, 500
//! simulations per decision, 9 steps). After criterion, an interleaved run of each
//! case prints the median ratio on/off.
//!
//! Run with `cargo bench -p enact-viewer --bench recording`.

use criterion::{criterion_group, criterion_main, Criterion};
use enact_exec::{
    execute_observed, ground_truth, ExecConfig, Execution, NativeRelations, NativeWorld,
    PlannerChoice, PlannerModel, Planning, VerbMachine,
};
use enact_planning::{AstarConfig, UctConfig};
use enact_vfsm::{Binding, VerbModel};
use enact_viewer::{Layout, LiveRecording, Recorder, Sink};
use enact_worlds::{Scenario, WorldKind};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

struct Case {
    name: &'static str,
    scenario: Scenario,
    verb: Arc<VerbModel>,
    binding: Binding,
    planner: PlannerChoice,
}

fn case(name: &'static str, file: &str, planner: PlannerChoice) -> Case {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../worlds/scenarios")
            .join(file),
    )
    .expect("scenario");
    let scenario = Scenario::parse(&text).expect("scenario parses");
    let verb = ground_truth::load(scenario.world, &scenario.command.verb).expect("ground truth");
    let text = scenario.command.binding_pairs();
    let binding = Binding::parse(&text.join(","), verb.signature()).expect("binding");
    Case {
        name,
        scenario,
        verb: Arc::new(verb),
        binding,
        planner,
    }
}

/// Where a recorded execution's extra time goes (s): opening, logging steps, finishing.
#[derive(Default, Clone, Copy)]
struct Phases {
    open: f64,
    steps: f64,
    finish: f64,
}

/// One execution; with `rrd`, recorded live to that file.
fn run(c: &Case, rrd: Option<&Path>) -> Execution {
    run_timed(c, rrd).0
}

fn run_timed(c: &Case, rrd: Option<&Path>) -> (Execution, Phases) {
    let mut phases = Phases::default();
    let clock = Instant::now();
    let mut recording = rrd.map(|path| {
        let mut r = Recorder::open(
            &Sink::Save(path.to_path_buf()),
            "bench",
            Layout::Execution {
                three_d: c.scenario.world == WorldKind::ThreeD,
            },
        )
        .expect("recorder");
        r.log_machine(&enact_vfsm::dot::describe(&c.verb))
            .expect("machine");
        LiveRecording::new(r, &c.scenario, &c.binding.display(c.verb.signature()))
    });
    phases.open = clock.elapsed().as_secs_f64();
    let model = PlannerModel {
        world: Box::new(NativeWorld::unmemoised(c.scenario.clone())),
        relations: Box::new(NativeRelations::default()),
    };
    let execution = execute_observed(
        &mut NativeWorld::unmemoised(c.scenario.clone()),
        &mut NativeRelations::default(),
        model,
        c.verb.clone() as Arc<dyn VerbMachine>,
        &c.binding,
        &ExecConfig {
            horizon: 30,
            seed: 0,
        },
        &mut Planning::Native(c.planner),
        &mut |so_far| {
            if let Some(r) = recording.as_mut() {
                let t = Instant::now();
                r.observe(so_far);
                phases.steps += t.elapsed().as_secs_f64();
            }
        },
    )
    .expect("execute");
    if let Some(r) = recording {
        let t = Instant::now();
        r.finish().expect("finish");
        phases.finish = t.elapsed().as_secs_f64();
    }
    (execution, phases)
}

fn cases() -> Vec<Case> {
    vec![
        case(
            "deliver-3d",
            "3d/deliver/01.toml",
            PlannerChoice::Astar(AstarConfig::default()),
        ),
        case(
            "intercept-2d",
            "2d/intercept/01.toml",
            PlannerChoice::Uct(UctConfig::default()),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let rrd = dir.path().join("bench.rrd");
    let mut group = c.benchmark_group("recording");
    group.sample_size(10);
    for case in cases() {
        group.bench_function(format!("{}/off", case.name), |b| {
            b.iter(|| run(&case, None))
        });
        group.bench_function(format!("{}/save", case.name), |b| {
            b.iter(|| run(&case, Some(&rrd)))
        });
    }
    group.finish();

    // Interleaved pairs, so drift of a noisy machine falls on both sides alike.
    for case in cases() {
        let mut ratios = Vec::new();
        let (mut off_total, mut on_total) = (0.0, 0.0);
        let mut steps = 0;
        let mut spent = Phases::default();
        for _ in 0..15 {
            let t = Instant::now();
            let e = run(&case, None);
            let off = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let (_, p) = run_timed(&case, Some(&rrd));
            let on = t.elapsed().as_secs_f64();
            spent.open += p.open / 15.0;
            spent.steps += p.steps / 15.0;
            spent.finish += p.finish / 15.0;
            steps = e.steps.len();
            ratios.push(on / off);
            off_total += off;
            on_total += on;
        }
        ratios.sort_by(|a, b| a.total_cmp(b));
        let size = std::fs::metadata(&rrd).map_or(0, |m| m.len());
        println!(
            "recording {}: {steps} steps; off {:.1} ms, recorded {:.1} ms per execution (means of 15); median ratio {:.3} ({:+.1}%); {} KiB .rrd",
            case.name,
            off_total / 15.0 * 1e3,
            on_total / 15.0 * 1e3,
            ratios[7],
            (ratios[7] - 1.0) * 100.0,
            size / 1024
        );
        println!(
            "  of which: opening the sink, blueprint and machine {:.2} ms; logging {:.0} µs per step (the plan simulated and drawn included); flushing and closing {:.2} ms",
            spent.open * 1e3,
            spent.steps / (steps as f64 + 1.0) * 1e6,
            spent.finish * 1e3
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
