//! End-to-end tests of `enact scenario show`: the real binary, the world and relation
//! components, the shipped scenario files.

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

#[test]
fn show_walks_a_scenario_and_names_the_relations() {
    let o = enact(&[
        "scenario",
        "show",
        "worlds/scenarios/2d/go/01.toml",
        "--seed",
        "3",
        "--actions",
        "forward,forward,left",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("command: go(Robot=agent, Target=place1)"),
        "{out}"
    );
    assert!(
        out.contains("step 0 (start)") && out.contains("step 3: left"),
        "{out}"
    );
    let step1 = out.split("step 1: forward").nth(1).unwrap();
    assert!(step1.contains("DistanceDecreased(agent,place1)"), "{out}");
    assert!(step1.contains("InFrontOf(agent,place1)"), "{out}");
    // The same seed shows the same run.
    let again = enact(&[
        "scenario",
        "show",
        "worlds/scenarios/2d/go/01.toml",
        "--seed",
        "3",
        "--actions",
        "forward,forward,left",
    ]);
    assert_eq!(o.stdout, again.stdout);
}

#[test]
fn show_refuses_bad_files_and_actions_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = agent }\n",
    )
    .unwrap();
    let o = enact(&["scenario", "show", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml: TOML parse error at line 4, column"),
        "{err}"
    );

    let o = enact(&[
        "scenario",
        "show",
        "worlds/scenarios/3d/go/01.toml",
        "--actions",
        "forward,jump",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("unknown action `jump`; this world's actions are forward, turn-left"),
        "{err}"
    );
}

/// Numbers a world cannot run (issue 18, item 14) are refused when the file is read, naming the
/// file, the object and what is allowed, on every command that reads scenarios.
#[test]
fn impossible_numbers_are_refused_at_the_edge() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("nan.toml");
    std::fs::write(
        &bad,
        "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"agent\", Target = \"t\" }\n\
         [[object]]\nname = \"agent\"\nclass = \"agent\"\nx = nan\n\
         [[object]]\nname = \"t\"\nclass = \"place\"\nx = 1.0\n",
    )
    .unwrap();
    for args in [
        vec!["scenario", "show", bad.to_str().unwrap()],
        vec![
            "execute",
            "--scenario",
            bad.to_str().unwrap(),
            "--engine",
            "native",
        ],
    ] {
        let o = enact(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("nan.toml"), "{err}");
        assert!(
            err.contains("object `agent`: x = NaN is out of range; x must be a finite number of metres within 1000 of the origin"),
            "{err}"
        );
        assert!(
            !err.contains("trapped") && !err.contains("panicked"),
            "{err}"
        );
    }
}
