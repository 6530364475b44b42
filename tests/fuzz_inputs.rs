//! Fuzzing the parsers of every file format the command line reads, and the co-simulation's
//! message decoder, with arbitrary bytes and with mutations of real files (issue 18): none may
//! panic; each returns a value or an error. Bounded (a few hundred cases each) so that it runs
//! in CI on every commit.

mod common;
use proptest::prelude::*;
use std::path::Path;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 384,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A real file's text with a byte range replaced by arbitrary bytes (lossy UTF-8): inputs that
/// get past the first token, where random bytes alone rarely do.
fn mutated(original: &'static str) -> impl Strategy<Value = String> {
    (
        0..=original.len(),
        0usize..64,
        proptest::collection::vec(any::<u8>(), 0..64),
    )
        .prop_map(move |(at, cut, bytes)| {
            let bytes_of = original.as_bytes();
            let end = (at + cut).min(bytes_of.len());
            let mut out = bytes_of[..at].to_vec();
            out.extend(&bytes);
            out.extend(&bytes_of[end..]);
            String::from_utf8_lossy(&out).into_owned()
        })
}

fn text() -> impl Strategy<Value = String> {
    proptest::collection::vec(any::<u8>(), 0..512)
        .prop_map(|b| String::from_utf8_lossy(&b).into_owned())
}

const SCENARIO: &str = include_str!("../worlds/scenarios/2d/go-via/01.toml");
const GRAPH: &str = include_str!("../worlds/graphs/go-2d.toml");
const TRACES: &str = include_str!("../worlds/verbs/2d/go.jsonl");
const EXPERIMENT: &str = include_str!("../experiments/irl-padding.toml");

fn verb_model() -> &'static str {
    static MODEL: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        enact_exec::ground_truth::load(enact_worlds::WorldKind::TwoD, "go")
            .unwrap()
            .to_json()
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scenario_toml(t in prop_oneof![text(), mutated(SCENARIO)]) {
        let _ = enact_worlds::Scenario::parse(&t);
    }

    #[test]
    fn graph_toml(t in prop_oneof![text(), mutated(GRAPH)]) {
        let _ = enact_cosim::Graph::parse(Path::new("/tmp/fuzz/graph.toml"), &t);
    }

    #[test]
    fn trace_json_lines(t in prop_oneof![text(), mutated(TRACES)]) {
        let _ = enact_vfsm::trace::parse_jsonl(&t);
    }

    #[test]
    fn verb_model_json(t in prop_oneof![text(), mutated(verb_model())]) {
        let _ = enact_vfsm::VerbModel::from_json(&t);
    }

    #[test]
    fn experiment_toml(t in prop_oneof![text(), mutated(EXPERIMENT)]) {
        let _ = enact_teach::experiment::Experiment::parse(&t, "fuzz.toml", "fuzz", None);
    }

    #[test]
    fn cosim_messages(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        let _ = enact_cosim::message::decode::<enact_cosim::message::Envelope>(&bytes, "fuzz");
        let _ = enact_cosim::message::decode::<enact_cosim::message::Control>(&bytes, "fuzz");
    }
}

/// Lexicon entries are files in a folder; each case writes one and reads it back.
#[test]
fn lexicon_entries() {
    let dir = tempfile::tempdir().unwrap();
    let lexicon = enact_teach::Lexicon::open(dir.path()).unwrap();
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 128,
        ..config()
    });
    runner
        .run(&text(), |t| {
            std::fs::write(dir.path().join("go.verb.json"), &t).unwrap();
            let _ = lexicon.get("go");
            let _ = lexicon.names();
            Ok(())
        })
        .unwrap();
}
