//! World steps per second in each world, natively and inside the world-model component, with 3,
//! 10 and 30 objects; and the cost of fluent extraction as the object count grows.
//!
//! Run with `cargo bench -p enact-host --bench worlds`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use enact_builtin_plugins::builtin;
use enact_host::{FluentExtractor, Runtime, Sandbox, WorldModel};
use std::hint::black_box;

/// A scenario with `n` objects: the agent or robot and a mix of the world's other classes,
/// laid out on a ring around it.
fn scenario(world: &str, n: usize) -> String {
    let (subject, classes): (&str, &[&str]) = match world {
        "2d" => ("agent", &["place", "obstacle", "block"]),
        _ => ("robot", &["block", "location", "wall"]),
    };
    let mut text = format!(
        "world = \"{world}\"\n[command]\nverb = \"go\"\nbinding = {{ Robot = \"{subject}\" }}\n[[object]]\nname = \"{subject}\"\nclass = \"{subject}\"\nx = 0.0\ny = 0.0\n"
    );
    for i in 1..n {
        let angle = i as f64 * 2.399;
        let r = 1.0 + 0.35 * i as f64;
        text.push_str(&format!(
            "[[object]]\nname = \"o{i}\"\nclass = \"{}\"\nx = {:.3}\ny = {:.3}\n",
            classes[i % classes.len()],
            r * angle.cos(),
            r * angle.sin()
        ));
    }
    text
}

fn worlds(c: &mut Criterion) {
    let runtime = Runtime::new().expect("runtime");
    let wb = builtin("worlds").expect("worlds");
    let xb = builtin("spatial-fluents").expect("spatial-fluents");
    let world_component = runtime.load_builtin(wb.name, wb.wasm).expect("load");
    let relation_component = runtime.load_builtin(xb.name, xb.wasm).expect("load");
    let mut steps = c.benchmark_group("world_step");
    for world in ["2d", "3d"] {
        for n in [3usize, 10, 30] {
            let text = scenario(world, n);
            let native = enact_worlds::Scenario::parse(&text).expect("scenario");
            let start = enact_worlds::reset(&native, 0);
            steps.bench_function(BenchmarkId::new(format!("{world}_native"), n), |b| {
                b.iter(|| {
                    black_box(enact_worlds::step(&native, black_box(&start), 1, 7).expect("step"))
                })
            });
            let mut w =
                WorldModel::new(&world_component, Sandbox::default(), vec![]).expect("instantiate");
            w.reset(&text, 0).expect("reset");
            steps.bench_function(BenchmarkId::new(format!("{world}_wasm"), n), |b| {
                b.iter(|| black_box(w.step(black_box(&start), 1, 7).expect("step")))
            });
        }
    }
    steps.finish();

    let mut extract = c.benchmark_group("extract");
    for world in ["2d", "3d"] {
        for n in [3usize, 10, 30] {
            let text = scenario(world, n);
            let native = enact_worlds::Scenario::parse(&text).expect("scenario");
            let v = enact_worlds::vocabulary(&native);
            let x = enact_worlds::fluents::Extractor::new(&v).expect("extractor");
            let start = enact_worlds::reset(&native, 0);
            let next = enact_worlds::step(&native, &start, 1, 7).expect("step");
            extract.bench_function(BenchmarkId::new(format!("{world}_native"), n), |b| {
                b.iter(|| black_box(x.extract(Some(&start), &next).expect("extract")))
            });
            let mut w =
                WorldModel::new(&world_component, Sandbox::default(), vec![]).expect("instantiate");
            let vocabulary = w.vocabulary(&text).expect("vocabulary");
            let mut xw = FluentExtractor::new(&relation_component, Sandbox::default(), vec![])
                .expect("instantiate");
            let declared = xw.declare(&vocabulary).expect("declare");
            eprintln!(
                "{world} with {n} objects: {} fluents declared",
                declared.len()
            );
            extract.bench_function(BenchmarkId::new(format!("{world}_wasm"), n), |b| {
                b.iter(|| black_box(xw.extract(Some(&start), &next).expect("extract")))
            });
        }
    }
    extract.finish();
}

criterion_group!(benches, worlds);
criterion_main!(benches);
