//! The world-model and spatial-fluents components: two separate instances agree bit for bit,
//! and agree with the same code linked natively.

use enact_builtin_plugins::builtin;
use enact_host::{FluentExtractor, Runtime, Sandbox, WorldModel};
use std::path::Path;

fn scenario(rel: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../worlds/scenarios")
            .join(rel),
    )
    .unwrap()
}

fn world(runtime: &Runtime) -> WorldModel {
    let b = builtin("worlds").unwrap();
    WorldModel::new(
        &runtime.load_bytes(b.name, b.wasm).unwrap(),
        Sandbox::default(),
        vec![],
    )
    .unwrap()
}

fn bits(s: &[f64]) -> Vec<u64> {
    s.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn two_instances_and_native_code_agree_bit_for_bit() {
    let runtime = Runtime::new().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../worlds/scenarios");
    let mut all = Vec::new();
    for world in ["2d", "3d"] {
        for verb in std::fs::read_dir(root.join(world)).unwrap() {
            for file in std::fs::read_dir(verb.unwrap().path()).unwrap() {
                all.push(
                    file.unwrap()
                        .path()
                        .strip_prefix(&root)
                        .unwrap()
                        .display()
                        .to_string(),
                );
            }
        }
    }
    assert!(all.len() >= 50);
    for rel in &all {
        let text = scenario(rel);
        let native = enact_worlds::Scenario::parse(&text).unwrap();
        let (mut a, mut b) = (world(&runtime), world(&runtime));
        let v = a.vocabulary(&text).unwrap();
        assert_eq!(v.attributes, enact_worlds::attributes(native.world));
        let mut sa = a.reset(&text, 5).unwrap();
        let mut sb = b.reset(&text, 5).unwrap();
        let mut sn = enact_worlds::reset(&native, 5);
        assert_eq!(bits(&sa), bits(&sn));
        for k in 0..12u32 {
            let action = k % v.actions.len() as u32;
            sa = a.step(&sa, action, 100 + u64::from(k)).unwrap();
            sb = b.step(&sb, action, 100 + u64::from(k)).unwrap();
            sn = enact_worlds::step(&native, &sn, action, 100 + u64::from(k)).unwrap();
            assert_eq!(bits(&sa), bits(&sb), "{rel}: instances differ at step {k}");
            assert_eq!(
                bits(&sa),
                bits(&sn),
                "{rel}: wasm and native differ at step {k}"
            );
        }
    }
}

#[test]
fn the_extractor_component_matches_the_native_relations() {
    let runtime = Runtime::new().unwrap();
    let text = scenario("3d/deliver/02.toml");
    let native = enact_worlds::Scenario::parse(&text).unwrap();
    let mut w = world(&runtime);
    let b = builtin("spatial-fluents").unwrap();
    let mut x = FluentExtractor::new(
        &runtime.load_bytes(b.name, b.wasm).unwrap(),
        Sandbox::default(),
        vec![],
    )
    .unwrap();
    let vocabulary = w.vocabulary(&text).unwrap();
    let declared = x.declare(&vocabulary).unwrap();
    let nx = enact_worlds::fluents::Extractor::new(&enact_worlds::vocabulary(&native)).unwrap();
    assert_eq!(declared.len(), nx.fluents().len());
    let start = w.reset(&text, 0).unwrap();
    let next = w.step(&start, 3, 0).unwrap();
    let words = x.extract(Some(&start), &next).unwrap();
    let got: Vec<u32> = enact_vfsm::BitSet::from_words(&words).iter().collect();
    assert_eq!(got, nx.extract(Some(&start), &next).unwrap());

    // A scenario error comes back with its line and column, naming the plugin.
    let err = w
        .vocabulary("world = \"2d\"\n[command]\nverb = 3\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("plugin `worlds` refused `vocabulary`") && err.contains("line 3"),
        "{err}"
    );
}
