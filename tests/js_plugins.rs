//! Issue 21: a plugin written in JavaScript. `plugins/js/build` turns `plugins/js/near-extractor`
//! into a component with componentize-js (installed by `./setup`); here it is checked, refuses a
//! bad setting by name, and observes the world for a verb defined over its own relation (`Near`)
//! with `enact execute` and with `enact run` in and across processes.

mod common;

use common::{approach, ok, repo};
use std::path::{Path, PathBuf};
use std::process::Command;

fn enact(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(common::bin())
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Builds the JavaScript extractor (kept in `target/js-plugins` while its sources are older).
fn js_extractor() -> PathBuf {
    let out = repo().join("target/js-plugins");
    let status = Command::new(repo().join("plugins/js/build"))
        .arg(&out)
        .status()
        .expect("plugins/js/build (did ./setup install componentize-js?)");
    assert!(status.success(), "plugins/js/build failed");
    out.join("near_extractor_js.wasm")
}

#[test]
fn a_javascript_extractor_is_checked_and_observes_a_verb_over_its_own_relation() {
    let extractor = js_extractor();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let x = extractor.to_str().unwrap();

    common::check_near_extractor(x);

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
        ],
        d,
    ));
    assert_eq!(executed.lines().last(), Some("success"), "{executed}");

    // In a graph: the JavaScript extractor observes and is the planner's model of the
    // relations; the built-in UCT decides. Everything but the planning times is the same over
    // both transports.
    let runs = common::approach_graph_runs(d, x, None, &["inproc", "zenoh"]);
    assert_eq!(runs[0], runs[1]);
}
