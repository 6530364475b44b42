//! End-to-end tests of the Rerun viewer: `--rerun save` on `execute`, `teach` and `experiment`,
//! each recording read back with Rerun's own reader (the pinned `rerun-sdk`, through
//! `viewer/tools/rrd_summary.py`) and checked against the run's own trace; and `enact view`'s
//! refusals.

mod common;
use common::{bin, free_port, ok, repo};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn enact(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The recording as Rerun's reader sees it.
fn summary(rrd: &Path) -> Value {
    let text = ok(read_recording(rrd));
    serde_json::from_str(&text).unwrap()
}

/// `viewer/tools/rrd_summary.py` on a recording.
fn read_recording(rrd: &Path) -> Output {
    Command::new("python3")
        .arg(repo().join("viewer/tools/rrd_summary.py"))
        .arg(rrd)
        .output()
        .expect("python3 runs (the set-up installs rerun-sdk: ./setup)")
}

fn entity<'a>(summary: &'a Value, path: &str) -> &'a Value {
    let e = &summary["entities"][path];
    assert!(
        !e.is_null(),
        "no entity {path}; the recording has {:?}",
        summary["entities"]
            .as_object()
            .unwrap()
            .keys()
            .collect::<Vec<_>>()
    );
    e
}

fn ints(v: &Value) -> Vec<i64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_i64().unwrap())
        .collect()
}

fn rows(summary: &Value, path: &str) -> usize {
    entity(summary, path)["rows"].as_u64().unwrap() as usize
}

/// The rerun entity path of a relation: Rerun escapes parentheses and commas.
fn relation_path(name: &str) -> String {
    let escaped: String = name
        .chars()
        .flat_map(|c| match c {
            '(' | ')' | ',' => vec!['\\', c],
            c => vec![c],
        })
        .collect();
    format!("/verb/relations/{escaped}")
}

#[test]
fn a_recorded_deliver_execution_reads_back_as_its_trace() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("deliver.rrd");
    let scenario = "worlds/scenarios/3d/deliver/01.toml";
    let out = ok(enact(&[
        "execute",
        "--scenario",
        scenario,
        "--json",
        "--rerun",
        "save",
        s(&rrd),
    ]));
    let execution: Value = serde_json::from_str(&out).unwrap();
    let steps = execution["steps"].as_array().unwrap();
    let n = steps.len();
    assert!(n >= 3, "deliver takes several steps: {out}");
    assert_eq!(execution["outcome"], "success");

    let sum = summary(&rrd);
    assert_eq!(sum["rerun_version"], "0.36.3");
    assert_eq!(sum["recordings"], serde_json::json!(["enact-execute"]));
    assert_eq!(sum["blueprints"], 1, "the recording carries its layout");

    // Every object of the scenario, once at the start and once per step, on the step timeline.
    let text = std::fs::read_to_string(repo().join(scenario)).unwrap();
    let scenario: toml::Value = toml::from_str(&text).unwrap();
    let all_steps: Vec<i64> = (0..=n as i64).collect();
    for object in scenario["object"].as_array().unwrap() {
        let name = object["name"].as_str().unwrap();
        let e = entity(&sum, &format!("/world/objects/{name}"));
        assert_eq!(e["rows"], n + 1, "{name}");
        assert_eq!(ints(&e["times"]["step"]), all_steps, "{name}");
    }
    for path in [
        "/world/trails/robot",
        "/world/headings/robot",
        "/fluents/world",
        "/fluents/verb",
    ] {
        assert_eq!(
            ints(&entity(&sum, path)["times"]["step"]),
            all_steps,
            "{path}"
        );
    }

    // The planner's rows sit at the step each decision was made from.
    let decided: Vec<i64> = (0..n as i64).collect();
    let actions: Vec<Value> = steps.iter().map(|st| st["action"].clone()).collect();
    let action_log = entity(&sum, "/planner/action");
    assert_eq!(ints(&action_log["times"]["step"]), decided);
    assert_eq!(action_log["values"]["texts"], Value::Array(actions));
    let expanded: Vec<f64> = steps
        .iter()
        .map(|st| st["expanded"].as_f64().unwrap())
        .collect();
    assert_eq!(
        entity(&sum, "/planner/expanded")["values"]["scalars"],
        serde_json::json!(expanded)
    );
    assert_eq!(ints(&entity(&sum, "/world/plan")["times"]["step"]), decided);
    let heuristic: Vec<f64> = steps
        .iter()
        .filter_map(|st| st["heuristic"].as_f64())
        .collect();
    assert_eq!(
        entity(&sum, "/verb/heuristic")["values"]["scalars"],
        serde_json::json!(heuristic)
    );

    // The outcome lane ends in the execution's outcome; the active states' lane in the last
    // step's active set.
    let outcome = &entity(&sum, "/verb/outcome")["values"]["states"];
    assert_eq!(outcome.as_array().unwrap().last().unwrap(), "success");
    let active = &entity(&sum, "/verb/active")["values"]["states"];
    let last_active: Vec<String> = steps[n - 1]["active"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| format!("s{a}"))
        .collect();
    assert_eq!(
        active.as_array().unwrap().last().unwrap(),
        &Value::String(last_active.join(" "))
    );

    // The machine: drawn once, then its active states lit at every step.
    let machine = entity(&sum, "/verb/machine");
    assert_eq!(
        machine["rows"],
        2 + n + 1,
        "nodes, edges, then one update per step"
    );
    let nodes = machine["values"]["node_ids"].as_array().unwrap();
    assert!(nodes[0].as_array().unwrap().contains(&Value::from("s0")));

    // Each relation's lane changes where the trace says it does.
    let mut relational: Vec<Vec<String>> = vec![execution["start_relational"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()];
    for st in steps {
        relational.push(
            st["relational"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().to_string())
                .collect(),
        );
    }
    let mut names: Vec<&String> = relational.iter().flatten().collect();
    names.sort();
    names.dedup();
    assert!(!names.is_empty());
    for name in names {
        let mut expected_steps = Vec::new();
        let mut expected_states = Vec::new();
        let mut last: Option<bool> = None;
        for (t, state) in relational.iter().enumerate() {
            let now = state.contains(name);
            let changed = match last {
                None => now,
                Some(l) => l != now,
            };
            if changed {
                expected_steps.push(t as i64);
                expected_states.push(if now { "true" } else { "false" });
            }
            if now || last.is_some() {
                last = Some(now);
            }
        }
        let e = entity(&sum, &relation_path(name));
        assert_eq!(ints(&e["times"]["step"]), expected_steps, "{name}");
        assert_eq!(
            e["values"]["states"],
            serde_json::json!(expected_states),
            "{name}"
        );
    }
}

#[test]
fn a_recorded_teaching_run_has_one_row_per_episode_and_each_execution_step_by_step() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("teach.rrd");
    let lexicon = dir.path().join("lexicon");
    ok(enact(&[
        "teach",
        "go",
        "--world",
        "3d",
        "--episodes",
        "4",
        "--lexicon",
        s(&lexicon),
        "--rerun",
        "save",
        s(&rrd),
    ]));
    let entry: Value =
        serde_json::from_str(&std::fs::read_to_string(lexicon.join("go.verb.json")).unwrap())
            .unwrap();
    let episodes = entry["episodes"].as_array().unwrap();
    assert_eq!(episodes.len(), 4);

    let sum = summary(&rrd);
    assert_eq!(sum["recordings"], serde_json::json!(["enact-teach"]));
    assert_eq!(sum["blueprints"], 1);
    let numbered: Vec<i64> = (1..=4).collect();
    let labels: Vec<Value> = episodes.iter().map(|e| e["label"].clone()).collect();
    let label = entity(&sum, "/teaching/label");
    assert_eq!(ints(&label["times"]["episode"]), numbered);
    assert_eq!(label["values"]["states"], Value::Array(labels));
    let sizes: Vec<f64> = episodes
        .iter()
        .map(|e| e["machine_size"].as_f64().unwrap())
        .collect();
    assert_eq!(
        entity(&sum, "/teaching/machine_states")["values"]["scalars"],
        serde_json::json!(sizes)
    );
    assert_eq!(rows(&sum, "/teaching/log"), 4);

    // Every episode's execution, step by step, on both timelines.
    let robot = entity(&sum, "/world/objects/robot");
    let mut expected_episode = Vec::new();
    let mut expected_step = Vec::new();
    for e in episodes {
        let k = e["episode"].as_i64().unwrap();
        for t in 0..=e["steps"].as_i64().unwrap() {
            expected_episode.push(k);
            expected_step.push(t);
        }
    }
    assert_eq!(ints(&robot["times"]["episode"]), expected_episode);
    assert_eq!(ints(&robot["times"]["step"]), expected_step);
}

#[test]
fn a_recorded_experiment_streams_each_trajectory_and_the_curves() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("experiment.rrd");
    let out_dir = dir.path().join("results");
    ok(enact(&[
        "experiment",
        "figure2",
        "--trajectories",
        "2",
        "--episodes",
        "3",
        "--curves",
        "go-3d-vfsm",
        "--out",
        s(&out_dir),
        "--rerun",
        "save",
        s(&rrd),
    ]));
    let sum = summary(&rrd);
    assert_eq!(sum["recordings"], serde_json::json!(["enact-experiment"]));
    for t in 0..2 {
        let e = entity(&sum, &format!("/experiment/go-3d-vfsm/trajectory-{t}"));
        assert_eq!(ints(&e["times"]["episode"]), vec![1, 2, 3]);
    }
    // The curve's points are the ones the experiment wrote.
    let curves = std::fs::read_to_string(out_dir.join("figure2-curves.csv")).unwrap();
    let header: Vec<&str> = curves.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "success").unwrap();
    let written: Vec<f64> = curves
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    let curve = entity(&sum, "/curves/success/go-3d-vfsm");
    assert_eq!(ints(&curve["times"]["episode"]), vec![1, 2, 3]);
    let logged: Vec<f64> = curve["values"]["scalars"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, b) in logged.iter().zip(&written) {
        assert!((a - b).abs() < 1e-6, "{logged:?} against {written:?}");
    }
}

#[test]
fn bad_rerun_requests_and_viewers_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = "worlds/scenarios/3d/go/01.toml";
    let o = enact(&[
        "execute",
        "--scenario",
        scenario,
        "--rerun",
        "save",
        "run.txt",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("an .rrd file"), "{err}");
    let o = enact(&["execute", "--scenario", scenario, "--rerun", "serve"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("expected `save FILE.rrd`, `spawn [PORT]` or `connect"),
        "{err}"
    );
    let missing = dir.path().join("no/such/folder/run.rrd");
    let o = enact(&[
        "execute",
        "--scenario",
        scenario,
        "--rerun",
        "save",
        s(&missing),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a folder"));

    // `enact view`: a missing file, then a viewer of the wrong version, are named.
    let o = enact(&["view", s(&dir.path().join("none.rrd"))]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such recording"));
    let rrd = dir.path().join("go.rrd");
    ok(enact(&[
        "execute",
        "--scenario",
        scenario,
        "--rerun",
        "save",
        s(&rrd),
    ]));
    let fake = dir.path().join("old-rerun");
    std::fs::write(&fake, "#!/bin/sh\necho 'rerun-cli 0.20.0 (base)'\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let o = Command::new(bin())
        .args(["view", s(&rrd)])
        .env("RERUN_CLI_PATH", &fake)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("is Rerun 0.20.0; Enact records with Rerun 0.36.3"),
        "{err}"
    );
    let o = Command::new(bin())
        .args(["view", s(&rrd)])
        .env("RERUN_CLI_PATH", dir.path().join("not-installed"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("./setup"));
}

/// Row counts per entity, without Rerun's own bookkeeping entities.
fn row_counts(summary: &Value) -> Vec<(String, u64)> {
    summary["entities"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(path, _)| !path.starts_with("/__"))
        .map(|(path, e)| (path.clone(), e["rows"].as_u64().unwrap()))
        .collect()
}

/// The row counts of a recording a viewer is still writing, or `None` while it cannot be read.
fn row_counts_so_far(rrd: &Path) -> Option<Vec<(String, u64)>> {
    let out = read_recording(rrd);
    if !out.status.success() {
        return None;
    }
    Some(row_counts(&serde_json::from_slice(&out.stdout).ok()?))
}

/// Waits until the recording a viewer writes holds exactly the rows expected: the condition
/// that it received everything, not a time. Fails naming what it last read.
fn wait_for_rows(rrd: &Path, expected: &[(String, u64)]) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(90);
    let mut last = None;
    while std::time::Instant::now() < deadline {
        last = row_counts_so_far(rrd);
        if last.as_deref() == Some(expected) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    panic!(
        "{} never held the expected rows within 90 s.\nexpected: {expected:?}\nlast read: {last:?}",
        rrd.display()
    );
}

/// The processes (other than zombies) whose command line mentions `marker`: a viewer left
/// behind by a test is found by the temporary folder in its arguments.
fn processes_mentioning(marker: &Path) -> Vec<(u32, String)> {
    let marker = marker.to_string_lossy().into_owned();
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        let state = stat
            .rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next());
        if state == Some("Z") {
            continue;
        }
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        if cmdline.contains(&marker) {
            found.push((pid, cmdline));
        }
    }
    found
}

/// Kills, when the test ends (passed or failed), every process group it names and anything
/// still mentioning its folder, so that a failing test leaves no viewer running.
struct Cleanup {
    folder: PathBuf,
    groups: Vec<u32>,
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        for &group in &self.groups {
            if enact_viewer::process_group_alive(group) {
                let _ = Command::new("kill")
                    .args(["-KILL", "--", &format!("-{group}")])
                    .status();
            }
        }
        for (pid, _) in processes_mentioning(&self.folder) {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
    }
}

/// Asserts that nothing of `group` and nothing mentioning the test's folder is left running.
fn assert_nothing_left(group: u32, folder: &Path) {
    assert!(
        !enact_viewer::process_group_alive(group),
        "the viewer's process group {group} is still alive"
    );
    let left = processes_mentioning(folder);
    assert!(left.is_empty(), "processes left behind: {left:?}");
}

/// A viewer program that runs the real viewer headless, saving what it receives to `rrd` on
/// `port` (when enact does not name one), under the arguments enact gives it; `exec` keeps the
/// pid, the process group and the signal dispositions enact set up. It notes its pid, as a
/// viewer outliving enact is found so.
fn saving_viewer(dir: &Path, rrd: &Path, port: Option<u16>, pid_file: &Path) -> PathBuf {
    let real = enact_viewer::viewer_program().expect("the Rerun viewer is installed (./setup)");
    let wrapper = dir.join("rerun-saving");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\n[ \"$1\" = --version ] && exec '{real}' --version\necho $$ > '{pid}'\n\
             exec '{real}' --save '{rrd}' {port} \"$@\"\n",
            port = port.map(|p| format!("--port {p}")).unwrap_or_default(),
            real = real.display(),
            pid = pid_file.display(),
            rrd = rrd.display(),
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    wrapper
}

/// Waits for a wrapper's pid file.
fn read_pid(pid_file: &Path) -> u32 {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        if let Some(pid) = std::fs::read_to_string(pid_file)
            .ok()
            .and_then(|t| t.trim().parse().ok())
        {
            return pid;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the viewer never wrote {}",
            pid_file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// `sh -c` that ignores SIGINT, then runs the command: as `nohup`, `cmd &` in a script and some
/// CI runners start the test command. What it starts inherits the ignored signal.
fn with_sigint_ignored(program: &str) -> Command {
    let mut command = Command::new("sh");
    command.args(["-c", "trap '' INT; exec \"$0\" \"$@\"", program]);
    command
}

#[test]
fn connect_and_spawn_stream_the_same_rows_as_a_saved_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut cleanup = Cleanup {
        folder: dir.path().to_path_buf(),
        groups: Vec::new(),
    };
    let scenario = "worlds/scenarios/3d/deliver/01.toml";
    let saved = dir.path().join("saved.rrd");
    ok(enact(&[
        "execute",
        "--scenario",
        scenario,
        "--rerun",
        "save",
        s(&saved),
    ]));
    let expected = row_counts(&summary(&saved));
    assert!(expected.len() > 20, "{expected:?}");

    // `connect`: a viewer already running (headless here: it saves what it receives), started
    // and stopped as enact starts and stops its own.
    let port = free_port();
    let received = dir.path().join("received.rrd");
    let mut viewer = enact_viewer::ViewerProcess::start(
        ["--port", &port.to_string(), "--save", s(&received)],
        enact_viewer::ViewerOutput::Discard,
    )
    .expect("the rerun viewer is installed (./setup)");
    cleanup.groups.push(viewer.pid());
    viewer
        .wait_listening(port, std::time::Duration::from_secs(60))
        .unwrap();
    ok(enact(&[
        "execute",
        "--scenario",
        scenario,
        "--rerun",
        "connect",
        &format!("127.0.0.1:{port}"),
    ]));
    wait_for_rows(&received, &expected);
    let group = viewer.pid();
    assert_eq!(
        viewer.stop(enact_viewer::STOP_GRACE).unwrap(),
        enact_viewer::Stopped::Interrupted,
        "the viewer ends on SIGINT, whatever the test command inherited"
    );
    assert_nothing_left(group, dir.path());

    // `spawn`: enact starts the viewer itself, here with SIGINT ignored as a background script
    // would have it; the viewer outlives enact and is stopped by its process group.
    let port = free_port();
    let spawned = dir.path().join("spawned.rrd");
    let pid_file = dir.path().join("viewer.pid");
    let wrapper = saving_viewer(dir.path(), &spawned, None, &pid_file);
    let o = with_sigint_ignored(bin())
        .args(["execute", "--scenario", scenario, "--rerun", "spawn"])
        .arg(port.to_string())
        .current_dir(repo())
        .env("RERUN_CLI_PATH", &wrapper)
        .output()
        .unwrap();
    let pid = read_pid(&pid_file);
    cleanup.groups.push(pid);
    ok(o);
    wait_for_rows(&spawned, &expected);
    assert_eq!(
        enact_viewer::stop_process_group(pid, enact_viewer::STOP_GRACE).unwrap(),
        enact_viewer::Stopped::Interrupted
    );
    assert_eq!(row_counts(&summary(&spawned)), expected);
    assert_nothing_left(pid, dir.path());
}

#[test]
fn enact_view_stops_its_viewer_on_ctrl_c_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let mut cleanup = Cleanup {
        folder: dir.path().to_path_buf(),
        groups: Vec::new(),
    };
    let recording = dir.path().join("go.rrd");
    ok(enact(&[
        "execute",
        "--scenario",
        "worlds/scenarios/3d/go/01.toml",
        "--rerun",
        "save",
        s(&recording),
    ]));
    let expected = row_counts(&summary(&recording));

    // The viewer `enact view` starts: headless, it copies the recording it opens to another
    // file (which ends once the file is read), then stays up as a viewer window does, until it
    // is stopped. SIGINT is ignored in enact, as a background script would have it.
    let copy = dir.path().join("copy.rrd");
    let pid_file = dir.path().join("viewer.pid");
    let port = free_port();
    let real = enact_viewer::viewer_program().expect("the Rerun viewer is installed (./setup)");
    let wrapper = dir.path().join("rerun-viewing");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\n[ \"$1\" = --version ] && exec '{real}' --version\necho $$ > '{pid}'\n\
             '{real}' --save '{copy}' --port {port} \"$@\" >/dev/null 2>&1\n\
             exec '{real}' --save '{idle}' --port {port} >/dev/null 2>&1\n",
            real = real.display(),
            pid = pid_file.display(),
            copy = copy.display(),
            idle = dir.path().join("idle.rrd").display(),
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    let mut view = with_sigint_ignored(bin())
        .args(["view", s(&recording)])
        .env("RERUN_CLI_PATH", &wrapper)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = read_pid(&pid_file);
    cleanup.groups.push(pid);
    wait_for_rows(&copy, &expected);
    let start = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(60),
            "the viewer never stayed up on port {port}"
        );
        assert!(
            view.try_wait().unwrap().is_none(),
            "enact view ended while its viewer ran"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(
        view.try_wait().unwrap().is_none(),
        "enact view waits for its viewer"
    );

    // Ctrl-C, as the terminal sends it to enact alone (the viewer has a group of its own).
    let status = Command::new("kill")
        .args(["-INT", &view.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = view.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(err.contains("interrupted; the viewer was stopped"), "{err}");
    assert_nothing_left(pid, dir.path());
    assert_eq!(row_counts(&summary(&copy)), expected);
}
