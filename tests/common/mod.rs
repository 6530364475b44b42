//! What every end-to-end test shares: the binary under test, the repository, and reading a
//! finished command. Each test binary includes this module (`mod common;`) and uses some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `enact` binary cargo built for these tests.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_enact")
}

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A command's standard output.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A command's standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The standard output of a command that must have succeeded; otherwise fails showing both
/// streams.
pub fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "stdout:\n{}\nstderr:\n{}",
        stdout(&o),
        stderr(&o)
    );
    stdout(&o)
}

/// A TCP port on loopback that was free a moment ago.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap_or_else(|e| panic!("no free loopback port: {e}"))
}

/// The processes whose command line matches `pattern` (`pgrep -f`).
pub fn pids_matching(pattern: &str) -> Vec<i32> {
    let o = Command::new("pgrep")
        .args(["-f", pattern])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.trim().parse().ok())
        .collect()
}

/// Kills process `pid` outright (SIGKILL).
pub fn kill(pid: i32) {
    Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
}

/// Waits until no process's command line matches `pattern`, or fails naming what is left.
pub fn wait_none_matching(pattern: &str, what: &str) {
    let start = std::time::Instant::now();
    loop {
        let left = pids_matching(pattern);
        if left.is_empty() {
            return;
        }
        if start.elapsed() > std::time::Duration::from_secs(30) {
            for &pid in &left {
                kill(pid);
            }
            panic!("{what}: processes {left:?} still running 30 s later (now killed)");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// The fenced code blocks of a Markdown page, as (info string, body): the pages the tests
/// follow literally.
pub fn blocks(markdown: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut current: Option<(String, String)> = None;
    for line in markdown.lines() {
        match (&mut current, line.strip_prefix("```")) {
            (None, Some(info)) => current = Some((info.trim().to_string(), String::new())),
            (Some(_), Some(_)) => out.extend(current.take()),
            (Some((_, body)), None) => {
                body.push_str(line);
                body.push('\n');
            }
            (None, None) => {}
        }
    }
    out
}

/// `approach(Robot,Target)`: succeed once `Near(Robot,Target)` holds (the plugin examples'
/// relation), learned from one trace into `dir`; and a scenario with a place 2.5 m ahead.
pub fn approach(dir: &Path) -> (PathBuf, PathBuf) {
    std::fs::write(
        dir.join("near.jsonl"),
        "{\"label\": \"success\", \"states\": [[], [\"Near(Robot,Target)\"]]}\n",
    )
    .unwrap();
    ok(Command::new(bin())
        .args([
            "verb",
            "learn",
            "near.jsonl",
            "--signature",
            "approach(Robot,Target)",
            "--output",
            "approach.json",
        ])
        .current_dir(dir)
        .output()
        .unwrap());
    std::fs::write(
        dir.join("approach.toml"),
        "world = \"2d\"\ndescription = \"a place 2.5 m ahead\"\n\
         [command]\nverb = \"approach\"\nbinding = { Robot = \"agent\", Target = \"place1\" }\n\
         [[object]]\nname = \"agent\"\nclass = \"agent\"\nx = 0.0\ny = 0.0\nheading = 0.0\n\
         [[object]]\nname = \"place1\"\nclass = \"place\"\nx = 2.5\ny = 0.0\n",
    )
    .unwrap();
    (dir.join("approach.json"), dir.join("approach.toml"))
}

/// Runs `approach` (see [`approach`], already written into `dir`) as a graph whose extractor,
/// and the planner's model of the relations, is `extractor`, and whose planner is `planner`
/// (`None`: the built-in UCT), over each transport; checks that it succeeds observing only
/// `Near` and returns each transport's steps without their planning times.
pub fn approach_graph_runs(
    dir: &Path,
    extractor: &str,
    planner: Option<&str>,
    transports: &[&str],
) -> Vec<serde_json::Value> {
    let planner_line = planner.map_or(String::new(), |p| format!("plugin = \"{p}\"\n"));
    std::fs::write(
        dir.join("approach-graph.toml"),
        format!(
            "[run]\nscenario = \"approach.toml\"\nverb = \"approach.json\"\nseed = 2\n\
             [nodes.environment]\nkind = \"environment\"\n\
             [nodes.extractor]\nkind = \"extractor\"\nplugin = \"{extractor}\"\n\
             [nodes.tracker]\nkind = \"tracker\"\n\
             [nodes.planner]\nkind = \"planner\"\n{planner_line}relations = \"{extractor}\"\n"
        ),
    )
    .unwrap();
    transports
        .iter()
        .map(|transport| {
            let out = ok(Command::new(bin())
                .args([
                    "run",
                    "approach-graph.toml",
                    "--transport",
                    transport,
                    "--json",
                ])
                .current_dir(dir)
                .output()
                .unwrap());
            let mut execution: serde_json::Value = serde_json::from_str(&out).unwrap();
            assert_eq!(execution["outcome"], "success", "{transport}: {out}");
            let steps = execution["steps"].as_array_mut().unwrap();
            assert!(
                steps.iter().all(|s| s["fluents"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .all(|f| f.as_str().unwrap().starts_with("Near("))),
                "{transport}: only the plugin's relations are observed"
            );
            for s in steps.iter_mut() {
                s["planning_ms"] = 0.into();
            }
            execution["steps"].take()
        })
        .collect()
}

/// `plugins check` of a `Near` extractor (the plugin examples' relation, in any language): it
/// checks with `threshold=0.7`, reporting the sample world's near pairs, and refuses a threshold
/// that is not a number, naming the setting.
pub fn check_near_extractor(extractor: &str) {
    let check = |setting: &str| {
        Command::new(bin())
            .args(["plugins", "check", extractor, "--config", setting])
            .output()
            .unwrap()
    };
    let checked = ok(check("threshold=0.7"));
    assert!(checked.contains("a fluent-extractor plugin"), "{checked}");
    assert!(
        checked.contains("Near(robot,block), Near(block,robot)"),
        "{checked}"
    );
    let refused = check("threshold=zero");
    assert!(!refused.status.success());
    assert!(
        stderr(&refused).contains("setting `threshold` = `zero` is not a number"),
        "{}",
        stderr(&refused)
    );
}
