//! The cost of the plugin boundary.
//!
//! - `call/extract_64_floats`: one host→plugin call of the example fluent extractor with a
//!   realistic per-step payload: a 64-float state in (16 objects × x, y, heading, radius) and a
//!   240-bit fluent set out (`Near` over the 240 ordered pairs).
//! - `call/verb_step_256_bits`: one `verb.step` call with a 256-bit observed set.
//! - `track_64_props/*`, `track_256_props/*`, `track_go/*`: tracking throughput on a machine of
//!   about 1,000 states over 64 or 256 propositions (labels of one word, or of up to four), and
//!   on the demo's `go` learned from its recorded traces (6 states), natively and inside the
//!   verb-learner component (the whole observation stream in one `verb.run` call, and one
//!   `verb.step` call per observation). The native side does what `verb.run` does inside the
//!   component: the tracker observes the packed words. At the end the ratios are printed, one
//!   line per workload (best of 60 interleaved rounds each).
//!
//! Run with `cargo bench -p enact-host --bench boundary`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use enact_builtin_plugins::{builtin, component_path};
use enact_host::learner::{Label, Proposition};
use enact_host::{FluentExtractor, ObjectDecl, Runtime, Sandbox, VerbLearner, WorldVocabulary};
use enact_vfsm::{BitSet, ExampleSets, Machine, MatchMode, Signature, Trace, Tracker, VerbModel};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Propositions of the tracking workloads: one word per state, as in `enact-vfsm`'s benchmark,
/// and the 256-bit fluent set of the call benchmark (labels of up to 4 words).
const PROPS: [u32; 2] = [64, 256];

#[path = "../../vfsm/benches/support/rng.rs"]
mod rng;
use rng::Rng;

/// What one tracking workload tracks: a verb's example sets (its machine) and the observations.
struct Workload {
    name: String,
    signature: &'static str,
    propositions: Vec<Proposition>,
    positive: Vec<Trace>,
    negative: Vec<Trace>,
    observations: Vec<BitSet>,
}

/// 110 core paths of length 10 over `props` propositions, and observations that walk them with
/// noise: for 64 propositions, the same data as `enact-vfsm`'s tracking benchmark.
fn synthetic(props: u32) -> Workload {
    let mut rng = Rng(7);
    let mut sets = ExampleSets::new();
    while sets.positive.len() < 110 {
        sets.update(
            Trace::new((0..10).map(|_| rng.state(4, props))),
            enact_vfsm::Label::Success,
        );
    }
    let observations = sets
        .positive
        .iter()
        .flat_map(|t| t.states().to_vec())
        .map(|s| s.union(&rng.state(2, props)))
        .collect();
    Workload {
        name: format!("{props}_props"),
        signature: "bench(A,B)",
        propositions: (0..props)
            .map(|i| Proposition {
                predicate: format!("P{i}"),
                roles: vec![0, 1],
            })
            .collect(),
        positive: sets.positive,
        negative: vec![],
        observations,
    }
}

/// The demo's verb: `go` learned from its recorded traces (`worlds/traces/go.jsonl`), a machine
/// of the size the experiments learn, over a handful of propositions. The observations are its
/// traces one after another, over and over: 11,000 of them, as a step takes a few nanoseconds
/// and a round must be long enough to time.
fn learned_go() -> Workload {
    let records =
        enact_vfsm::parse_jsonl(include_str!("../../../worlds/traces/go.jsonl")).expect("go.jsonl");
    let signature = Signature::parse("go(Robot,Target)").expect("signature");
    let mut model = VerbModel::new(signature);
    for (_, r) in &records {
        model
            .learn(&r.states, r.label.expect("labelled"))
            .expect("learn");
    }
    let traces: Vec<Trace> = records
        .iter()
        .map(|(_, r)| model.observe_trace(&r.states).expect("trace"))
        .collect();
    let observations = traces
        .iter()
        .flat_map(|t| t.states().to_vec())
        .cycle()
        .take(11_000)
        .collect();
    Workload {
        name: "go".into(),
        signature: "go(Robot,Target)",
        propositions: model
            .table()
            .propositions()
            .iter()
            .map(|p| Proposition {
                predicate: p.predicate.clone(),
                roles: p.roles.clone(),
            })
            .collect(),
        positive: model.examples().positive.clone(),
        negative: model.examples().negative.clone(),
        observations,
    }
}

fn extractor(runtime: &Runtime) -> (FluentExtractor, Vec<f64>) {
    let loaded = runtime
        .load_file(&component_path("near_extractor"))
        .expect("example plugin");
    let mut x = FluentExtractor::new(
        &loaded,
        Sandbox::default(),
        vec![("threshold".into(), "2.0".into())],
    )
    .expect("instantiate");
    let vocabulary = WorldVocabulary {
        objects: (0..16)
            .map(|i| ObjectDecl {
                name: format!("o{i}"),
                class: "thing".into(),
            })
            .collect(),
        attributes: ["x", "y", "heading", "radius"].map(String::from).to_vec(),
        actions: vec!["stop".into()],
    };
    assert_eq!(x.declare(&vocabulary).expect("declare").len(), 240);
    let state: Vec<f64> = (0..64).map(|i| (i % 7) as f64 * 0.6).collect();
    (x, state)
}

/// The verb-learner component with `w`'s verb, taught the same example sets.
fn learner_for(runtime: &Runtime, w: &Workload) -> (VerbLearner, enact_host::VerbHandle) {
    let b = builtin("vfsm-learner").expect("built-in learner");
    let loaded = runtime.load_builtin(b.name, b.wasm).expect("load");
    let mut l = VerbLearner::new(&loaded, Sandbox::default(), vec![]).expect("instantiate");
    let v = l.create(w.signature).expect("create");
    l.declare(v, &w.propositions).expect("declare");
    let examples = (w.positive.iter().map(|p| (p, Label::Success)))
        .chain(w.negative.iter().map(|n| (n, Label::Violation)));
    for (trace, label) in examples {
        let words: Vec<Vec<u64>> = trace.states().iter().map(|s| s.words().to_vec()).collect();
        l.update(v, &words, label).expect("update");
    }
    (l, v)
}

/// One tracking workload, natively and in the component.
struct Tracking {
    name: String,
    propositions: usize,
    native: Machine,
    learner: VerbLearner,
    verb: enact_host::VerbHandle,
    /// Each observation's words, and all of them packed for one `verb.run` call.
    words: Vec<Vec<u64>>,
    packed: Vec<u64>,
    stride: u32,
}

impl Tracking {
    fn new(runtime: &Runtime, w: Workload) -> Tracking {
        let native = Machine::from_core_paths(
            w.positive.iter().map(Trace::states),
            w.negative.iter().map(Trace::states),
        );
        let (mut learner, verb) = learner_for(runtime, &w);
        assert_eq!(
            learner.summary(verb).expect("summary").states as usize,
            native.state_count()
        );
        let words: Vec<Vec<u64>> = w.observations.iter().map(|o| o.words().to_vec()).collect();
        let (packed, stride) = enact_host::learner::pack(&words);
        Tracking {
            name: w.name,
            propositions: w.propositions.len(),
            native,
            learner,
            verb,
            words,
            packed,
            stride,
        }
    }

    fn native(&self) -> enact_vfsm::Outcome {
        track_native(&self.native, self.propositions, &self.packed, self.stride)
    }

    fn one_call(&mut self) -> enact_host::learner::Outcome {
        self.learner
            .run(self.verb, &self.packed, self.stride)
            .expect("run")
    }

    fn call_per_step(&mut self) -> usize {
        track_per_step(&mut self.learner, self.verb, &self.words)
    }

    /// Ratios from a direct measurement (criterion reports each figure, not their ratio). The
    /// three are interleaved, round after round, so that a slow spell of a shared machine hits
    /// them alike; each keeps its best round.
    fn print_ratios(&mut self) {
        let time = |f: &mut dyn FnMut()| {
            let t = Instant::now();
            f();
            t.elapsed()
        };
        let (mut t_native, mut t_one, mut t_each) = (Duration::MAX, Duration::MAX, Duration::MAX);
        for _ in 0..60 {
            t_native = t_native.min(time(&mut || {
                black_box(self.native());
            }));
            t_one = t_one.min(time(&mut || {
                black_box(self.one_call());
            }));
            t_each = t_each.min(time(&mut || {
                black_box(self.call_per_step());
            }));
        }
        let (t_native, t_one, t_each) = (
            t_native.as_secs_f64(),
            t_one.as_secs_f64(),
            t_each.as_secs_f64(),
        );
        let n = self.words.len() as f64;
        println!(
            "tracking {}, a {}-state machine over {} propositions, {} observations: native {:.1} ns/advance; wasm one call {:.1} ns/advance ({:.2}x native); wasm one call per step {:.0} ns/advance ({:.1}x native)",
            self.name,
            self.native.state_count(),
            self.propositions,
            self.words.len(),
            t_native / n * 1e9,
            t_one / n * 1e9,
            t_one / t_native,
            t_each / n * 1e9,
            t_each / t_native
        );
    }
}

fn boundary(c: &mut Criterion) {
    let runtime = Runtime::new().expect("runtime");
    let mut workloads: Vec<Tracking> = PROPS
        .map(synthetic)
        .into_iter()
        .chain([learned_go()])
        .map(|w| Tracking::new(&runtime, w))
        .collect();
    let (mut x, state) = extractor(&runtime);

    let mut calls = c.benchmark_group("call");
    calls.bench_function("extract_64_floats", |b| {
        b.iter(|| black_box(x.extract(None, black_box(&state)).expect("extract")))
    });
    let wide = workloads
        .iter_mut()
        .find(|w| w.propositions == 256)
        .expect("256");
    let active = wide.learner.initial(wide.verb).expect("initial");
    let observed = vec![u64::MAX, 0, 0, 0];
    calls.bench_function("verb_step_256_bits", |b| {
        b.iter(|| {
            black_box(
                wide.learner
                    .step(wide.verb, &active, black_box(&observed))
                    .expect("step"),
            )
        })
    });
    calls.finish();

    for w in &mut workloads {
        let mut track = c.benchmark_group(format!("track_{}", w.name));
        track.throughput(Throughput::Elements(w.words.len() as u64));
        let states = w.native.state_count();
        track.bench_function(BenchmarkId::new("native", states), |b| {
            b.iter(|| black_box(w.native()))
        });
        track.bench_function(BenchmarkId::new("wasm_one_call", states), |b| {
            b.iter(|| black_box(w.one_call()))
        });
        track.bench_function(BenchmarkId::new("wasm_call_per_step", states), |b| {
            b.iter(|| black_box(w.call_per_step()))
        });
        track.finish();
    }
    for w in &mut workloads {
        w.print_ratios();
    }
}

/// What the component's `verb.run` does, natively: the observations arrive packed as words,
/// which the tracker observes, the undeclared propositions dropped (the component's identity
/// translation).
fn track_native(
    machine: &Machine,
    propositions: usize,
    packed: &[u64],
    stride: u32,
) -> enact_vfsm::Outcome {
    let mut t = Tracker::start(machine, MatchMode::AllMatching).ignoring_from(propositions);
    t.observe_stream(packed, stride as usize);
    t.outcome()
}

fn track_per_step(
    learner: &mut VerbLearner,
    verb: enact_host::VerbHandle,
    words: &[Vec<u64>],
) -> usize {
    let mut active = learner.initial(verb).expect("initial");
    for w in words {
        active = learner.step(verb, &active, w).expect("step");
    }
    active.len()
}

criterion_group!(benches, boundary);
criterion_main!(benches);
