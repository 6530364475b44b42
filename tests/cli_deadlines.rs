//! Every plugin kind that loops or sleeps without end, at every entry point that loads it, is
//! stopped by its deadline and named (issue 18, the first point of its Must show): `plugins
//! check`, `execute` and `run` over each transport (where `iceoryx2` and `zenoh` run each node
//! as an `enact node` process). One fixture (`plugins/fixtures/stalling`) is every kind at once;
//! its settings say which kind misbehaves, how (`loop`, or `sleep` again and again) and where
//! (`init`, the kind's first call after it, or for the verb learner its tracking calls, which
//! planning and the tracker node make).
//!
//! Each command must end well before the generous limit below; the time it took is printed.
//! (No test asserts a duration: the machines are noisy. The limit only keeps a regression from
//! hanging the suite, and every run also has a step timeout of 600 s, so only the plugin's
//! deadline can end it this soon.)

mod common;
use common::{bin, repo};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A plugin kind: its name in the fixture's settings, the graph node that loads it, the
/// `execute` option that takes it, and its first call after `init`.
struct KindCase {
    kind: &'static str,
    node: Option<&'static str>,
    execute_option: Option<&'static str>,
    first_call: &'static str,
    /// Whether `plugins check` makes that first call.
    checked_call: bool,
    /// The first call a run makes once it tracks through the kind (the verb learner's
    /// `verb.advance`), where the fixture's `at = "track"` misbehaves.
    tracking_call: Option<&'static str>,
}

const KINDS: [KindCase; 5] = [
    KindCase {
        kind: "world-model",
        node: Some("environment"),
        execute_option: Some("--world-plugin"),
        first_call: "vocabulary",
        checked_call: true,
        tracking_call: None,
    },
    KindCase {
        kind: "fluent-extractor",
        node: Some("extractor"),
        execute_option: Some("--extractor-plugin"),
        first_call: "declare",
        checked_call: true,
        tracking_call: None,
    },
    KindCase {
        kind: "verb-learner",
        node: Some("tracker"),
        execute_option: Some("--learner-plugin"),
        first_call: "load",
        checked_call: false,
        tracking_call: Some("verb.advance"),
    },
    KindCase {
        kind: "planner",
        node: Some("planner"),
        execute_option: Some("--planner-plugin"),
        first_call: "recommend",
        checked_call: false,
        tracking_call: None,
    },
    KindCase {
        kind: "policy-learner",
        node: None,
        execute_option: None,
        first_call: "create",
        checked_call: true,
        tracking_call: None,
    },
];

/// Longest any one command may take before the test calls it hung.
const LIMIT: Duration = Duration::from_secs(90);

/// Commands a test runs at once: each mostly waits out its plugin's deadline (a looping plugin
/// spins a core meanwhile, a sleeping one does not), and a deadline is wall-clock time, so
/// they need not wait for each other.
const AT_ONCE: usize = 4;

/// Runs `check` on every case, [`AT_ONCE`] at a time; a case that panics fails the test once
/// the others are done.
fn each_at_once<T: Sync>(cases: &[T], check: impl Fn(&T) + Sync) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..AT_ONCE.min(cases.len()) {
            scope.spawn(|| {
                while let Some(case) = cases.get(next.fetch_add(1, Ordering::Relaxed)) {
                    check(case);
                }
            });
        }
    });
}

fn fixture() -> PathBuf {
    enact_builtin_plugins::component_path("stalling_plugin")
}

fn settings(kind: &str, fault: &str, at: &str) -> [(String, String); 3] {
    [
        ("kind".into(), kind.into()),
        ("fault".into(), fault.into()),
        ("at".into(), at.into()),
    ]
}

/// Runs `command`, killing it (and failing) past [`LIMIT`]; returns its output and duration.
fn run_limited(command: &mut Command, what: &str) -> (Output, Duration) {
    let start = Instant::now();
    let mut child = command
        .current_dir(repo())
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("{what}: still running after {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), start.elapsed())
}

/// Asserts that the command failed, naming the fixture, the call and its deadline.
fn stopped_by_deadline(o: &Output, took: Duration, what: &str, call: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "{what}: should have failed; stderr: {err}"
    );
    for needle in [
        "stalling_plugin.wasm",
        &format!("{call}`"),
        "within its deadline",
    ] {
        assert!(err.contains(needle), "{what}: no {needle:?} in: {err}");
    }
    eprintln!("{what}: stopped after {:.1} s", took.as_secs_f64());
}

/// The faults tried and where: looping and sleeping, in `init` and in the first call (and in
/// tracking, for a kind that tracks).
fn faults(kind: &KindCase) -> Vec<(&'static str, &'static str, &'static str)> {
    let mut out = Vec::new();
    for fault in ["loop", "sleep"] {
        out.push((fault, "init", "init"));
        out.push((fault, "call", kind.first_call));
        if let Some(call) = kind.tracking_call {
            out.push((fault, "track", call));
        }
    }
    out
}

#[test]
fn plugins_check_stops_every_kind_that_loops_or_sleeps() {
    let cases: Vec<_> = KINDS
        .iter()
        .flat_map(|kind| faults(kind).into_iter().map(move |f| (kind, f)))
        // `plugins check` makes the first call only where it says so, and tracks nothing.
        .filter(|(kind, (_, at, _))| *at == "init" || (*at == "call" && kind.checked_call))
        .collect();
    each_at_once(&cases, |&(kind, (fault, at, call))| {
        let what = format!("plugins check: {} {fault} in {call}", kind.kind);
        let mut command = Command::new(bin());
        command
            .args(["plugins", "check"])
            .arg(fixture())
            .args(["--deadline", "2"]);
        for (k, v) in settings(kind.kind, fault, at) {
            command.args(["--config", &format!("{k}={v}")]);
        }
        let (o, took) = run_limited(&mut command, &what);
        stopped_by_deadline(&o, took, &what, call);
    });
    // With nothing misbehaving, every kind of it checks.
    let (o, _) = run_limited(
        Command::new(bin())
            .args(["plugins", "check"])
            .arg(fixture()),
        "plugins check",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 5);
}

#[test]
fn execute_stops_every_kind_that_loops_or_sleeps() {
    let cases: Vec<_> = KINDS
        .iter()
        .filter_map(|kind| Some((kind, kind.execute_option?)))
        .flat_map(|(kind, option)| faults(kind).into_iter().map(move |f| (kind, option, f)))
        .collect();
    each_at_once(&cases, |&(kind, option, (fault, at, call))| {
        let what = format!("execute: {} {fault} in {call}", kind.kind);
        let mut command = Command::new(bin());
        command
            .args(["execute", "--scenario", "worlds/scenarios/2d/go/01.toml"])
            .arg(option)
            .arg(fixture())
            .args(["--deadline", "2"]);
        for (k, v) in settings(kind.kind, fault, at) {
            command.args(["--plugin-config", &format!("{k}={v}")]);
        }
        let (o, took) = run_limited(&mut command, &what);
        stopped_by_deadline(&o, took, &what, call);
    });
}

/// A go graph in which node `node` is the fixture, misbehaving as `settings` say, with a 2 s
/// deadline; the coordinator would wait 600 s for a step.
/// The fixture's settings as a TOML inline table's body.
fn inline_table(settings: &[(String, String); 3]) -> String {
    settings
        .iter()
        .map(|(k, v)| format!("{k} = \"{v}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

fn graph_with(dir: &Path, node: &str, settings: &[(String, String); 3]) -> PathBuf {
    let scenario = repo().join("worlds/scenarios/2d/go/01.toml");
    let table = inline_table(settings);
    let mut text = format!(
        "[run]\nscenario = \"{}\"\nseed = 5\nstep_timeout_s = 600\n",
        scenario.display()
    );
    for n in ["environment", "extractor", "tracker", "planner"] {
        text += &format!("[nodes.{n}]\nkind = \"{n}\"\n");
        if n == node {
            text += &format!(
                "plugin = \"{}\"\ndeadline_s = 2\nsettings = {{ {table} }}\n",
                fixture().display()
            );
        }
    }
    let path = dir.join(format!("{node}-{}-{}.toml", settings[1].1, settings[2].1));
    std::fs::write(&path, text).unwrap();
    path
}

fn graph_runs_stop_every_kind(transport: &str, all_faults: bool) {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<_> = KINDS
        .iter()
        .filter_map(|kind| Some((kind, kind.node?)))
        .flat_map(|(kind, node)| faults(kind).into_iter().map(move |f| (kind, node, f)))
        // Over the process transports: looping in the call and sleeping in `init`.
        .filter(|(_, _, (fault, at, _))| all_faults || (*fault == "loop") == (*at == "call"))
        .collect();
    // Each graph has its own file, so the nodes left behind are looked for by its path.
    each_at_once(&cases, |&(kind, node, (fault, at, call))| {
        let graph = graph_with(dir.path(), node, &settings(kind.kind, fault, at));
        let what = format!("run over {transport}: {} {fault} in {call}", kind.kind);
        let (o, took) = run_limited(
            Command::new(bin()).args(["run", graph.to_str().unwrap(), "--transport", transport]),
            &what,
        );
        stopped_by_deadline(&o, took, &what, call);
        common::wait_none_matching(
            &graph.display().to_string(),
            &format!("{what}: nodes left behind"),
        );
    });
}

#[test]
fn graph_runs_in_process_stop_every_kind_that_loops_or_sleeps() {
    graph_runs_stop_every_kind("inproc", true);
}

#[test]
fn graph_runs_over_iceoryx2_stop_every_kind_that_loops_or_sleeps() {
    graph_runs_stop_every_kind("iceoryx2", false);
}

#[test]
fn graph_runs_over_zenoh_stop_every_kind_that_loops_or_sleeps() {
    graph_runs_stop_every_kind("zenoh", false);
}

/// A teaching graph whose learner node loads the fixture as its verb learner (a file of its own
/// per transport and fault: they run at once).
fn teaching_graph_with(dir: &Path, transport: &str, settings: &[(String, String); 3]) -> PathBuf {
    let table = inline_table(settings);
    let mut text =
        "[run]\nseed = 5\nstep_timeout_s = 600\n[teach]\nverb = \"go\"\nworld = \"2d\"\n\
                    episodes = 1\n"
            .to_string();
    for n in [
        "environment",
        "extractor",
        "tracker",
        "planner",
        "teacher",
        "learner",
    ] {
        text += &format!("[nodes.{n}]\nkind = \"{n}\"\n");
    }
    text += &format!(
        "plugin = \"{}\"\ndeadline_s = 2\nsettings = {{ {table} }}\n",
        fixture().display()
    );
    let path = dir.join(format!(
        "teach-{transport}-{}-{}.toml",
        settings[1].1, settings[2].1
    ));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_teaching_graphs_learner_that_loops_or_sleeps_is_stopped_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let learner = &KINDS[2];
    let cases: Vec<_> = ["inproc", "zenoh"]
        .into_iter()
        .flat_map(|transport| faults(learner).into_iter().map(move |f| (transport, f)))
        // The learner node learns and saves, it does not track (the tracker node's tracking
        // is aimed at by the graph runs above).
        .filter(|(_, (_, at, _))| *at != "track")
        .filter(|(transport, (fault, at, _))| {
            *transport == "inproc" || (*fault == "loop") == (*at == "call")
        })
        .collect();
    each_at_once(&cases, |&(transport, (fault, at, call))| {
        let graph = teaching_graph_with(dir.path(), transport, &settings(learner.kind, fault, at));
        let what = format!("teaching run over {transport}: learner {fault} in {call}");
        let lexicon = dir.path().join(format!("lexicon-{transport}-{fault}-{at}"));
        let (o, took) = run_limited(
            Command::new(bin()).args([
                "run",
                graph.to_str().unwrap(),
                "--transport",
                transport,
                "--lexicon",
                lexicon.to_str().unwrap(),
            ]),
            &what,
        );
        stopped_by_deadline(&o, took, &what, call);
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("node `learner`"),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // Nothing was learned, so nothing was saved.
        assert!(!lexicon.join("go.verb.json").exists(), "{what}");
        common::wait_none_matching(
            &graph.display().to_string(),
            &format!("{what}: nodes left behind"),
        );
    });
}
