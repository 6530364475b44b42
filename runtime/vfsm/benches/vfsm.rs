//! Learning and tracking costs of the verb model.
//!
//! - `update_rebuild/N`: one Algorithm 1 update that adds a new core path to a verb that already
//!   has N-1 (length 10, over 64 propositions), plus the rebuild of the machine.
//! - `track/1000_states`: advances per second of the tracker on a machine of about 1,000 states,
//!   fed observations that walk its core paths with noise (so the active set is non-trivial).
//!
//! Run with `cargo bench -p enact-vfsm`; figures are recorded in the README.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use enact_vfsm::{BitSet, ExampleSets, Label, Machine, MatchMode, Trace, Tracker};
use std::hint::black_box;

const PROPS: u32 = 64;
const PATH_LEN: usize = 10;

#[path = "support/rng.rs"]
mod rng;
use rng::Rng;

fn random_path(rng: &mut Rng) -> Trace {
    Trace::new((0..PATH_LEN).map(|_| rng.state(4, PROPS)))
}

/// Example sets with `n` positive core paths (random paths of this size essentially never
/// contain one another, which the assertion checks).
fn examples(n: usize, rng: &mut Rng) -> ExampleSets {
    let mut sets = ExampleSets::new();
    while sets.positive.len() < n {
        sets.update(random_path(rng), Label::Success);
    }
    sets
}

fn rebuild(sets: &ExampleSets) -> Machine {
    Machine::from_core_paths(
        sets.positive.iter().map(Trace::states),
        sets.negative.iter().map(Trace::states),
    )
}

fn update_rebuild(c: &mut Criterion) {
    let mut group = c.benchmark_group("update_rebuild");
    for n in [10usize, 100, 1000] {
        let mut rng = Rng(n as u64);
        let base = examples(n - 1, &mut rng);
        let fresh = random_path(&mut rng);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || base.clone(),
                |mut sets| {
                    let effect = sets.update(fresh.clone(), Label::Success);
                    assert!(effect.changed_machine());
                    black_box(rebuild(&sets))
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn track(c: &mut Criterion) {
    let mut rng = Rng(7);
    let sets = examples(110, &mut rng);
    let machine = rebuild(&sets);
    eprintln!(
        "tracking machine: {} states, {} edges",
        machine.state_count(),
        machine.edge_count()
    );
    // Observations: each core path's stages with two extra random propositions, in turn.
    let observations: Vec<BitSet> = sets
        .positive
        .iter()
        .flat_map(|t| t.states().to_vec())
        .map(|s| s.union(&rng.state(2, PROPS)))
        .collect();
    let mut group = c.benchmark_group("track");
    group.throughput(Throughput::Elements(observations.len() as u64));
    for (name, mode) in [
        ("1000_states", MatchMode::AllMatching),
        ("1000_states_most_specific", MatchMode::MostSpecific),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut t = Tracker::start(&machine, mode);
                for o in &observations {
                    black_box(t.advance(o));
                }
                black_box(t.heuristic())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, update_rebuild, track);
criterion_main!(benches);
