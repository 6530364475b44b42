//! Learning time against the length of one trace (issue 22: it was quadratic).
//!
//! `long_trace/N`: [`VerbModel::learn`] of one successful trace of N steps, given as role-level
//! proposition strings as `enact verb learn` reads them (parsing, interning, Algorithm 1, the
//! machine's construction and minimisation). Each step is a random non-empty subset of 16
//! propositions, different from the step before, so the compressed trace has N states.
//!
//! After the criterion groups, a summary times N = 10^3 ... 10^6 (best of 3 each) and prints
//! the time per step and the ratio of the slowest to the fastest per-step time (the goal: at
//! most 2, i.e. flat).
//!
//! Run with `cargo bench -p enact-vfsm --bench learning`.

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use enact_vfsm::{Label, Signature, VerbModel};
use std::hint::black_box;
use std::time::{Duration, Instant};

const PREDICATES: [&str; 8] = [
    "InFrontOf",
    "Behind",
    "LeftOf",
    "RightOf",
    "DistanceDecreased",
    "DistanceIncreased",
    "DistanceConstant",
    "Collision",
];

#[path = "support/rng.rs"]
mod rng;
use rng::Rng;

/// A trace of `steps` states over 16 propositions (8 predicates, both role orders), no two
/// consecutive states equal.
fn long_trace(steps: usize) -> Vec<Vec<String>> {
    let names: Vec<String> = PREDICATES
        .iter()
        .flat_map(|p| [format!("{p}(Robot,Target)"), format!("{p}(Target,Robot)")])
        .collect();
    let mut rng = Rng(steps as u64);
    let mut last = 0u64;
    (0..steps)
        .map(|_| {
            let mut bits = last;
            while bits == last || bits == 0 {
                bits = rng.next() & 0xFFFF;
            }
            last = bits;
            (0..16)
                .filter(|i| bits >> i & 1 == 1)
                .map(|i| names[i].clone())
                .collect()
        })
        .collect()
}

fn learn(trace: &[Vec<String>]) -> VerbModel {
    let signature = Signature::parse("go(Robot,Target)").unwrap_or_else(|e| panic!("{e}"));
    let mut model = VerbModel::new(signature);
    model
        .learn(trace, Label::Success)
        .unwrap_or_else(|e| panic!("{e}"));
    model
}

fn long_traces(c: &mut Criterion) {
    let mut group = c.benchmark_group("long_trace");
    group.sample_size(10);
    for steps in [1_000usize, 10_000, 100_000] {
        let trace = long_trace(steps);
        group.throughput(Throughput::Elements(steps as u64));
        group.bench_with_input(BenchmarkId::from_parameter(steps), &trace, |b, t| {
            b.iter(|| black_box(learn(t)))
        });
    }
    group.finish();
}

/// Best of three, per step.
fn per_step(steps: usize) -> (Duration, f64) {
    let trace = long_trace(steps);
    let best = (0..3)
        .map(|_| {
            let start = Instant::now();
            let model = learn(&trace);
            let took = start.elapsed();
            // One stage per compressed state, plus start, acceptance and violation.
            assert_eq!(model.machine().state_count(), steps - 1 + 2);
            took
        })
        .min()
        .unwrap_or_default();
    (best, best.as_nanos() as f64 / steps as f64)
}

fn summary() {
    println!("\nlearning one trace, best of 3:");
    println!("{:>10}  {:>12}  {:>10}", "steps", "total", "ns/step");
    let mut rates = Vec::new();
    for steps in [1_000usize, 10_000, 100_000, 1_000_000] {
        let (total, rate) = per_step(steps);
        println!("{steps:>10}  {:>12.3?}  {rate:>10.0}", total);
        rates.push(rate);
    }
    let (min, max) = rates
        .iter()
        .fold((f64::MAX, 0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    println!(
        "per-step ratio, slowest/fastest from 10^3 to 10^6 steps: {:.2} (goal: at most 2)",
        max / min
    );
}

criterion_group!(benches, long_traces);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
    summary();
}
