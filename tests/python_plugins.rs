//! Issue 21: plugins written in Python. `plugins/python/build` turns each folder of
//! `plugins/python/` into a component with componentize-py (installed by `./setup`); here the
//! Python fluent extractor (`Near`, a relation the built-in extractor lacks) and the Python
//! planner are checked, and carry out a verb defined over `Near` with `enact execute` and with
//! `enact run` on every transport.

mod common;

use common::{approach, blocks, ok, repo};
use std::path::{Path, PathBuf};
use std::process::Command;

fn enact(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(common::bin())
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Builds the Python components (kept in `target/python-plugins` while their sources are
/// older) and returns (extractor, planner).
fn python_components() -> (PathBuf, PathBuf) {
    let out = repo().join("target/python-plugins");
    let status = Command::new(repo().join("plugins/python/build"))
        .arg(&out)
        .status()
        .expect("plugins/python/build (does ./setup's componentize-py run?)");
    assert!(status.success(), "plugins/python/build failed");
    (
        out.join("near_extractor_py.wasm"),
        out.join("rollout_planner_py.wasm"),
    )
}

#[test]
fn python_plugins_are_checked_and_carry_out_a_verb_over_their_own_relation() {
    let (extractor, planner) = python_components();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (x, p) = (extractor.to_str().unwrap(), planner.to_str().unwrap());

    common::check_near_extractor(x);
    let checked = ok(enact(&["plugins", "check", p], d));
    assert!(checked.contains("a planner plugin"), "{checked}");

    let (verb, scenario) = approach(d);
    let executed = ok(enact(
        &[
            "execute",
            "--scenario",
            scenario.to_str().unwrap(),
            "--verb",
            verb.to_str().unwrap(),
            "--extractor-plugin",
            x,
            "--planner-plugin",
            p,
        ],
        d,
    ));
    assert_eq!(executed.lines().last(), Some("success"), "{executed}");
    assert!(executed.contains("Φ=0  success"), "{executed}");

    // The same in a graph: the Python extractor observes, and is the planner's model of the
    // relations too; the Python planner decides. Everything but the planning times is the same
    // on every transport.
    let runs = common::approach_graph_runs(d, x, Some(p), &["inproc", "iceoryx2", "zenoh"]);
    assert!(runs.windows(2).all(|w| w[0] == w[1]), "{runs:?}");
}

/// Follows `docs/plugins-python.md` literally: writes the file it shows (the repository's
/// Python extractor, unchanged), runs its commands and compares the output it promises.
#[test]
fn docs_plugins_python_md_builds_and_checks_the_python_extractor() {
    let repo = repo().canonicalize().unwrap();
    let doc = std::fs::read_to_string(repo.join("docs/plugins-python.md")).unwrap();
    let blocks = blocks(&doc);
    let dir = repo.join("target/docs-python-plugin-walkthrough");
    std::fs::create_dir_all(&dir).unwrap();
    let (_, app) = blocks
        .iter()
        .find(|(info, _)| info == "python file=app.py")
        .expect("the page shows app.py");
    assert_eq!(
        app,
        &std::fs::read_to_string(repo.join("plugins/python/near-extractor/app.py")).unwrap()
    );
    std::fs::write(dir.join("app.py"), app).unwrap();
    let commands: Vec<String> = blocks
        .iter()
        .filter(|(info, _)| info == "sh")
        .flat_map(|(_, body)| body.lines().map(str::to_string).collect::<Vec<_>>())
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    let expected = &blocks.iter().find(|(info, _)| info == "text").unwrap().1;
    let mut last = String::new();
    for line in &commands {
        let line = line.replace("ENACT", repo.to_str().unwrap());
        let words: Vec<&str> = line.split_whitespace().collect();
        let mut command = match words[0] {
            // Through the python3 that ./setup installed it for: pip's script folder need not
            // be on the PATH (as plugins/python/build does).
            "componentize-py" => {
                let mut c = Command::new("python3");
                c.args([
                    "-c",
                    "import sys; from componentize_py import script; \
                     sys.argv[0] = 'componentize-py'; sys.exit(script())",
                ]);
                c
            }
            "enact" => Command::new(common::bin()),
            other => panic!("the page runs an unexpected program `{other}`"),
        };
        let out = command
            .args(&words[1..])
            .current_dir(&dir)
            .output()
            .unwrap();
        last = ok(out);
    }
    assert_eq!(last.trim(), expected.trim());
}
