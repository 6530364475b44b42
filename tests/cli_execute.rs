//! End-to-end tests of `enact execute`: the real binary, the world and relation components,
//! the ground-truth verbs, both planners.

mod common;
use common::repo;

use std::process::{Command, Output};

fn enact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enact"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// What must replay exactly: actions, states and fluents (not the planning times).
fn replayable(
    v: &serde_json::Value,
) -> Vec<(serde_json::Value, serde_json::Value, serde_json::Value)> {
    v["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["action"].clone(),
                s["state"].clone(),
                s["fluents"].clone(),
            )
        })
        .collect()
}

#[test]
fn astar_delivers_in_the_3d_world_and_saves_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.json");
    let o = enact(&[
        "execute",
        "--scenario",
        "worlds/scenarios/3d/deliver/03.toml",
        "--save-trace",
        trace.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().last(), Some("success"), "{out}");
    assert!(out.contains("pick-up") && out.contains("put-down"), "{out}");
    let saved: enact_vfsm::TraceRecord =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    let steps = out.lines().filter(|l| l.starts_with("step ")).count();
    assert_eq!(saved.states.len(), steps + 1, "the start and every step");
    assert!(
        saved
            .states
            .last()
            .unwrap()
            .contains(&"At(Object,Target)".to_string()),
        "{saved:?}"
    );
}

#[test]
fn uct_replays_exactly_and_components_match_native_code() {
    let args = [
        "execute",
        "--scenario",
        "worlds/scenarios/2d/go/02.toml",
        "--seed",
        "5",
        "--json",
    ];
    let a = json(&enact(&args));
    let b = json(&enact(&args));
    assert_eq!(a["outcome"], "success");
    assert_eq!(replayable(&a), replayable(&b));
    let mut native = args.to_vec();
    native.extend(["--engine", "native"]);
    assert_eq!(replayable(&a), replayable(&json(&enact(&native))));
    let step = &a["steps"][0];
    assert_eq!(step["expanded"], 500);
    assert!(step["planning_ms"].as_f64().unwrap() > 0.0);
    assert!(!step["intended"].as_array().unwrap().is_empty());
}

#[test]
fn a_learned_model_whose_roles_do_not_fit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("v.json");
    let traces = dir.path().join("t.jsonl");
    std::fs::write(&traces, r#"{"label": "success", "states": [["At(A,B)"]]}"#).unwrap();
    let o = enact(&[
        "verb",
        "learn",
        traces.to_str().unwrap(),
        "--signature",
        "go(A,B)",
        "-o",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = enact(&[
        "execute",
        "--scenario",
        "worlds/scenarios/3d/go/01.toml",
        "--verb",
        model.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the command's binding does not fit go(A,B)"),
        "{err}"
    );
}

#[test]
fn execute_prints_each_step_as_it_happens() {
    use std::io::BufRead;
    // A search of 50,000 simulations a step takes far longer than reading two lines: the
    // first step is on the terminal while the second is still being planned.
    let mut child = Command::new(env!("CARGO_BIN_EXE_enact"))
        .args([
            "execute",
            "--scenario",
            "worlds/scenarios/2d/go/09.toml",
            "--engine",
            "native",
            "--iterations",
            "50000",
        ])
        .current_dir(repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let header = lines.next().unwrap().unwrap();
    assert!(header.starts_with("executing go(Robot,Target)"), "{header}");
    let first = lines.next().unwrap().unwrap();
    assert!(first.starts_with("step  1:"), "{first}");
    let still_running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        still_running,
        "the run ended before its first step was read"
    );
}
