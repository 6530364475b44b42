//! End-to-end tests of co-simulation: `enact run` on every transport (nodes as separate
//! `enact node` processes over iceoryx2 and zenoh), a node killed mid-run, distributed
//! experiments with a worker killed mid-experiment, and zenoh credentials.

mod common;
use common::{free_port, kill, pids_matching, repo, wait_none_matching};

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn enact() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_enact"));
    c.current_dir(repo()).env("RUST_LOG", "warn");
    c
}

fn run(args: &[&str]) -> Output {
    enact().args(args).output().unwrap()
}

/// An execution without its wall-clock fields (the only ones that may differ between runs).
fn without_timing(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for s in v["steps"].as_array_mut().unwrap() {
        s["planning_ms"] = 0.into();
    }
    v
}

#[test]
fn the_same_graph_and_seed_give_the_same_trace_on_every_transport() {
    for (graph, scenario, seed) in [
        (
            "worlds/graphs/deliver-3d.toml",
            "worlds/scenarios/3d/deliver/01.toml",
            "1",
        ),
        (
            "worlds/graphs/go-2d.toml",
            "worlds/scenarios/2d/go/01.toml",
            "3",
        ),
    ] {
        let inproc = without_timing(&run(&["run", graph, "--json"]));
        assert!(!inproc["steps"].as_array().unwrap().is_empty(), "{graph}");
        for transport in ["iceoryx2", "zenoh"] {
            let other = without_timing(&run(&["run", graph, "--transport", transport, "--json"]));
            assert_eq!(inproc, other, "{graph}: inproc against {transport}");
        }
        // And the same as Algorithm 2 in one loop, with the same components.
        let plain = without_timing(&run(&[
            "execute",
            "--scenario",
            scenario,
            "--seed",
            seed,
            "--json",
        ]));
        assert_eq!(inproc, plain, "{graph}: graph against `enact execute`");
    }
}

#[test]
fn the_teacher_node_labels_the_run() {
    let o = run(&[
        "run",
        "worlds/graphs/deliver-3d.toml",
        "--transport",
        "zenoh",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        out.lines().last(),
        Some("success (teacher: success)"),
        "{out}"
    );
}

/// Waits until a socket of this host listens on the port of a zenoh `tcp/HOST:PORT` endpoint,
/// or fails naming it. It reads the kernel's socket table rather than connecting: a bare TCP
/// connection that never speaks zenoh stalled an authenticated coordinator (see the session
/// notes of issue 18).
fn wait_listening(endpoint: &str) {
    let port = endpoint
        .rsplit(':')
        .next()
        .and_then(|p| p.parse::<u16>().ok())
        .unwrap_or_else(|| panic!("no port in {endpoint}"));
    let listening = || {
        ["/proc/net/tcp", "/proc/net/tcp6"].iter().any(|table| {
            std::fs::read_to_string(table)
                .unwrap_or_default()
                .lines()
                .skip(1)
                .any(|line| {
                    let fields: Vec<&str> = line.split_whitespace().collect();
                    // `local_address` is HEXIP:HEXPORT; state 0A is LISTEN.
                    fields.len() > 3
                        && fields[3] == "0A"
                        && fields[1].rsplit(':').next() == Some(format!("{port:04X}").as_str())
                })
        })
    };
    let start = Instant::now();
    while !listening() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "nothing listened on {endpoint} within 60 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `enact run GRAPH --transport TRANSPORT`, started with its output captured.
fn spawn_run(graph: &Path, transport: &str) -> Child {
    enact()
        .args(["run", graph.to_str().unwrap(), "--transport", transport])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Asserts that a run failed with every one of `needles` in its error, and that none of the
/// graph's nodes is left running.
fn fails_naming(o: &Output, transport: &str, needles: &[&str], graph: &Path) {
    assert!(!o.status.success(), "{transport}: the run should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        needles.iter().all(|n| err.contains(n)),
        "{transport}: expected {needles:?} in: {err}"
    );
    wait_none_matching(
        &graph.display().to_string(),
        &format!("{transport}: nodes left behind"),
    );
}

/// Kills a child that outlived `limit` and fails with what it wrote to stderr.
fn kill_past_limit(mut child: Child, limit: Duration) -> ! {
    let _ = child.kill();
    let o = child.wait_with_output().unwrap();
    panic!(
        "still running after {limit:?}; its stderr:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn wait_with_limit(mut child: Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            kill_past_limit(child, limit);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// A graph file `name` over the 2D go scenario 01 (seed 5): the four nodes, `run_extra` lines in
/// its `[run]` table, and lines of the extractor's and the planner's own tables.
fn go_graph(dir: &Path, name: &str, run_extra: &str, extractor: &str, planner: &str) -> PathBuf {
    let scenario = repo().join("worlds/scenarios/2d/go/01.toml");
    let graph = dir.join(name);
    std::fs::write(
        &graph,
        format!(
            "[run]\nscenario = \"{}\"\nseed = 5\n{run_extra}\n\
             [nodes.environment]\nkind = \"environment\"\n\
             [nodes.extractor]\nkind = \"extractor\"\n{extractor}\n\
             [nodes.tracker]\nkind = \"tracker\"\n\
             [nodes.planner]\nkind = \"planner\"\n{planner}\n",
            scenario.display()
        ),
    )
    .unwrap();
    graph
}

/// A go graph whose UCT planner runs many simulations per decision (seconds a step), with
/// `run_extra` lines in its `[run]` table.
fn slow_graph(dir: &Path, run_extra: &str) -> PathBuf {
    go_graph(
        dir,
        "slow.toml",
        run_extra,
        "",
        "plugin = \"builtin:uct\"\nsettings = { iterations = \"200000\" }",
    )
}

#[test]
fn killing_a_node_stops_the_run_with_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    // A slow planner (many simulations per decision), so the run is still going when killed.
    let graph = slow_graph(dir.path(), "step_timeout_s = 600");
    for transport in ["iceoryx2", "zenoh"] {
        let child = spawn_run(&graph, transport);
        let pattern = format!("{}.*--name planner", graph.display());
        let start = Instant::now();
        let planner = loop {
            if let Some(&pid) = pids_matching(&pattern).first() {
                break pid;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "the planner never started"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        // Let it load its plugins and start searching.
        std::thread::sleep(Duration::from_secs(3));
        kill(planner);
        let o = wait_with_limit(child, Duration::from_secs(60));
        // Its other nodes went with it.
        fails_naming(
            &o,
            transport,
            &["node `planner` stopped", "signal 9"],
            &graph,
        );
    }
}

#[test]
fn a_bad_graph_is_refused_with_a_message_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("bad.toml");
    std::fs::write(
        &graph,
        "[run]\nscenario = \"x.toml\"\n[nodes.environment]\nkind = \"environment\"\n[nodes.planner]\nkind = \"planner\"\n",
    )
    .unwrap();
    let o = run(&["run", graph.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("which no node publishes"),
        "{err}"
    );
    // A value out of range is named by line and column.
    std::fs::write(
        &graph,
        "[run]\nscenario = \"x.toml\"\n[nodes.environment]\nkind = \"environment\"\ndeadline_s = inf\n",
    )
    .unwrap();
    let o = run(&["run", graph.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml: line 5, column 14: node `environment`: `deadline_s` = inf"),
        "{err}"
    );
    let o = run(&[
        "run",
        "worlds/graphs/deliver-3d.toml",
        "--transport",
        "carrier-pigeon",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown transport"));
}

/// The CSV's rows without the wall-clock columns.
fn rows(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("figure2.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !h.ends_with("_ms"))
                .map(|(v, _)| v.to_string())
                .collect()
        })
        .collect()
}

const EXPERIMENT: [&str; 9] = [
    "experiment",
    "figure2",
    "--curves",
    "go-2d-vfsm,go-3d-ml",
    "--trajectories",
    "3",
    "--episodes",
    "4",
    "--out",
];

#[test]
fn a_worker_killed_mid_experiment_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (alone, spread) = (dir.path().join("alone"), dir.path().join("spread"));
    let mut args = EXPERIMENT.to_vec();
    args.push(alone.to_str().unwrap());
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut args = EXPERIMENT.to_vec();
    args.push(spread.to_str().unwrap());
    args.extend(["--workers", "2", "--listen", &endpoint]);
    let mut child = enact()
        .args(&args)
        .env("RUST_LOG", "enact_cosim=info")
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The coordinator's log, read as it comes: kill a worker only once both have work.
    let log = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let reader = {
        let (log, stderr) = (log.clone(), child.stderr.take().unwrap());
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                log.lock().unwrap().push_str(&(line + "\n"));
            }
        })
    };
    let pattern = format!("worker --connect {endpoint}");
    let start = Instant::now();
    while log.lock().unwrap().matches("assigned").count() < 2 {
        let so_far = log.lock().unwrap().clone();
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no work handed out: {so_far}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    kill(pids_matching(&pattern)[0]);
    let o = wait_with_limit(child, Duration::from_secs(600));
    reader.join().unwrap();
    let err = log.lock().unwrap().clone();
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("worker left; re-issuing its trajectory"),
        "the coordinator re-issued the killed worker's trajectory: {err}"
    );

    let (a, b) = (rows(&alone), rows(&spread));
    assert_eq!(a.len(), 2 * 3 * 4, "every episode of every trajectory");
    let mut keys: Vec<_> = b
        .iter()
        .map(|r| (r[0].clone(), r[4].clone(), r[5].clone()))
        .collect();
    keys.dedup();
    assert_eq!(keys.len(), b.len(), "each result exactly once");
    assert_eq!(a, b, "the same records as a single-process run");
}

#[test]
fn a_worker_with_wrong_credentials_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let users = dir.path().join("users.txt");
    std::fs::write(&users, "alice:correct-horse\n").unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let out = dir.path().join("out");
    let mut args = EXPERIMENT.to_vec();
    args[5] = "1";
    args[7] = "2";
    args.push(out.to_str().unwrap());
    args.extend([
        "--workers",
        "0",
        "--listen",
        &endpoint,
        "--users",
        users.to_str().unwrap(),
    ]);
    let coordinator = enact()
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_listening(&endpoint);
    for credentials in [
        vec!["--user", "alice", "--password", "wrong"],
        vec![],
        vec!["--user", "mallory", "--password", "correct-horse"],
    ] {
        let mut worker = enact();
        worker
            .args(["worker", "--connect", &endpoint])
            .args(&credentials);
        let o = wait_with_limit(
            worker
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap(),
            Duration::from_secs(60),
        );
        assert!(!o.status.success(), "{credentials:?} joined");
        let err = String::from_utf8_lossy(&o.stderr);
        // Told it was refused, not that nothing listens.
        assert!(
            err.contains("cannot open a session") && err.contains("refused this peer"),
            "{err}"
        );
    }
    assert!(
        !out.join("figure2.csv").exists(),
        "nothing ran without a worker"
    );
    let o = wait_with_limit(
        enact()
            .args(["worker", "--connect", &endpoint, "--user", "alice"])
            .env("ENACT_ZENOH_PASSWORD", "correct-horse")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        Duration::from_secs(300),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = wait_with_limit(coordinator, Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rows(&out).len(), 2 * 2);
}

/// Rows of one entity in a recording, read back with Rerun's own reader.
fn recorded_rows(rrd: &Path, entity: &str) -> u64 {
    let o = Command::new("python3")
        .arg(repo().join("viewer/tools/rrd_summary.py"))
        .arg(rrd)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    summary["entities"][entity]["rows"].as_u64().unwrap_or(0)
}

#[test]
fn a_viewer_node_and_rerun_on_run_record_every_step() {
    let dir = tempfile::tempdir().unwrap();
    let (by_node, by_flag) = (dir.path().join("node.rrd"), dir.path().join("flag.rrd"));
    let graph = dir.path().join("viewed.toml");
    let text = std::fs::read_to_string(repo().join("worlds/graphs/deliver-3d.toml")).unwrap();
    std::fs::write(
        &graph,
        format!(
            "{}\n[nodes.viewer]\nkind = \"viewer\"\nsink = \"save {}\"\n",
            text.replace(
                "../scenarios",
                &repo().join("worlds/scenarios").display().to_string()
            ),
            by_node.display()
        ),
    )
    .unwrap();
    let o = run(&[
        "run",
        graph.to_str().unwrap(),
        "--transport",
        "iceoryx2",
        "--json",
        "--rerun",
        "save",
        by_flag.to_str().unwrap(),
    ]);
    let steps = without_timing(&o)["steps"].as_array().unwrap().len() as u64;
    for rrd in [&by_node, &by_flag] {
        assert_eq!(
            recorded_rows(rrd, "/fluents/verb"),
            steps + 1,
            "{}",
            rrd.display()
        );
    }
}

#[test]
fn a_hand_started_node_that_dies_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let graph = slow_graph(dir.path(), "step_timeout_s = 5\nstartup_timeout_s = 20");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let g = graph.to_str().unwrap();
    let coordinator = enact()
        .args(["run", g, "--transport", "zenoh", "--listen", &endpoint])
        .args(["--external", "planner", "--run-id", "handmade"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_listening(&endpoint);
    let mut node = enact()
        .args(["node", g, "--name", "planner", "--run", "handmade"])
        .args(["--transport", "zenoh", "--connect", &endpoint])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(4));
    kill(node.id() as i32);
    let _ = node.wait();
    let o = wait_with_limit(coordinator, Duration::from_secs(60));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    // Killed while searching or loading its plugins (its liveliness token goes with it), or
    // on a loaded machine before it had even connected.
    assert!(
        err.contains("node `planner` stopped")
            && err.contains("its zenoh liveliness token was withdrawn")
            || err.contains("nodes never became ready: `planner`"),
        "{err}"
    );
}

/// A second experiment on a port already taken says so in one line (issue 18, item 12).
#[test]
fn a_port_in_use_is_reported_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let endpoint = format!("tcp/{}", taken.local_addr().unwrap());
    let out = dir.path().join("out");
    let mut args = EXPERIMENT.to_vec();
    args.push(out.to_str().unwrap());
    args.extend(["--workers", "0", "--listen", &endpoint]);
    let o = enact().args(&args).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(&format!(
            "{endpoint} is in use: another run or experiment listens there (give another with --listen)"
        )),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
}

/// The resident memory of a process (kB), from /proc; 0 once it is gone.
fn resident_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Waits for a run like [`wait_with_limit`], sampling its resident memory; returns the output
/// and the most memory it was seen to hold (kB).
fn wait_sampling_memory(mut child: Child, limit: Duration) -> (Output, u64) {
    let (start, mut peak) = (Instant::now(), 0);
    while child.try_wait().unwrap().is_none() {
        peak = peak.max(resident_kib(child.id()));
        if start.elapsed() > limit {
            kill_past_limit(child, limit);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), peak)
}

/// A planner that steps the combined model without end (issue 18, item 4): keeping every node,
/// it is stopped by the host's node budget with the host's memory bounded (it used to take the
/// host to 4 GiB); releasing each node, the host's memory stays flat and the deadline stops it.
#[test]
fn a_planner_that_steps_forever_is_stopped_with_host_memory_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = enact_builtin_plugins::component_path("greedy_planner");
    for (release, deadline, needles) in [
        (
            "false",
            120,
            vec!["greedy_planner.wasm", "one decision may hold at most"],
        ),
        ("true", 3, vec!["greedy_planner.wasm", "deadline"]),
    ] {
        let graph = go_graph(
            dir.path(),
            &format!("greedy-{release}.toml"),
            "step_timeout_s = 600",
            "",
            &format!(
                "plugin = \"{}\"\ndeadline_s = {deadline}\nsettings = {{ release = \"{release}\" }}",
                fixture.display()
            ),
        );
        let child = spawn_run(&graph, "inproc");
        let (o, peak_kib) = wait_sampling_memory(child, Duration::from_secs(300));
        fails_naming(&o, "inproc", &needles, &graph);
        assert!(
            peak_kib < 3 << 20,
            "release = {release}: the run held {} MiB",
            peak_kib >> 10
        );
    }
}

/// A second run under a live run's id is refused at once, naming the first (issue 18, item 12):
/// on iceoryx2 the two used to read each other's messages.
#[test]
fn a_run_id_already_live_on_this_host_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let graph = slow_graph(dir.path(), "step_timeout_s = 600");
    let id = format!("shared{}", std::process::id());
    let start = |transport: &str| {
        enact()
            .args(["run", graph.to_str().unwrap(), "--transport", transport])
            .args(["--run-id", &id])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut first = start("iceoryx2");
    let pattern = format!("{}.*--name planner", graph.display());
    let began = Instant::now();
    while pids_matching(&pattern).is_empty() {
        assert!(
            began.elapsed() < Duration::from_secs(60),
            "the first run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    for transport in ["iceoryx2", "zenoh"] {
        let o = wait_with_limit(start(transport), Duration::from_secs(60));
        assert!(!o.status.success(), "{transport}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!(
                "run `{id}` is already live on this host (process {})",
                first.id()
            )),
            "{transport}: {err}"
        );
    }
    let _ = first.kill();
    let _ = first.wait();
    wait_none_matching(&graph.display().to_string(), "nodes left behind");
}

/// `enact run GRAPH --transport zenoh --listen ENDPOINT --json` with `extra` arguments,
/// started with its output captured, once it listens.
fn zenoh_coordinator(graph: &str, endpoint: &str, extra: &[&str]) -> Child {
    let child = enact()
        .args([
            "run",
            graph,
            "--transport",
            "zenoh",
            "--listen",
            endpoint,
            "--json",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_listening(endpoint);
    child
}

/// `enact run --users` over zenoh (issue 18, item 11): a hand-started node without the right
/// credentials is refused, the run's own nodes get theirs, and the trace is the one a run
/// without credentials gives.
#[test]
fn a_zenoh_run_with_users_refuses_peers_without_credentials() {
    let dir = tempfile::tempdir().unwrap();
    let users = dir.path().join("users.txt");
    std::fs::write(&users, "alice:correct-horse\n").unwrap();
    let graph = "worlds/graphs/go-2d.toml";
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let coordinator = zenoh_coordinator(
        graph,
        &endpoint,
        &[
            "--users",
            users.to_str().unwrap(),
            "--external",
            "planner",
            "--run-id",
            &format!("secured{}", std::process::id()),
        ],
    );
    let node = |credentials: &[&str], password: Option<&str>| {
        let mut c = enact();
        c.args(["node", graph, "--name", "planner", "--transport", "zenoh"])
            .args(["--run", &format!("secured{}", std::process::id())])
            .args(["--connect", &endpoint])
            .args(credentials)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(p) = password {
            c.env("ENACT_ZENOH_PASSWORD", p);
        }
        wait_with_limit(c.spawn().unwrap(), Duration::from_secs(120))
    };
    for (credentials, password) in [
        (vec![], None),
        (vec!["--user", "alice"], Some("wrong")),
        (vec!["--user", "mallory"], Some("correct-horse")),
    ] {
        let o = node(&credentials, password);
        assert!(!o.status.success(), "{credentials:?} joined");
        let err = String::from_utf8_lossy(&o.stderr);
        // Told it was refused, not that nothing listens.
        assert!(
            err.contains("cannot open a session") && err.contains("refused this peer"),
            "{err}"
        );
    }
    let o = node(&["--user", "alice"], Some("correct-horse"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let secured = without_timing(&wait_with_limit(coordinator, Duration::from_secs(120)));
    let open = without_timing(&run(&["run", graph, "--json"]));
    assert_eq!(secured, open);
}

/// The names of a process's threads (zenoh names its runtimes' workers `app-0`, `rx-1`, ...).
fn thread_names(pid: u32) -> Vec<String> {
    let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).unwrap();
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .map(|name| name.trim().to_string())
        .collect()
}

/// A zenoh run's processes keep zenoh's tasks on two threads, one of them the links' writer
/// (`ZENOH_THREADS` in runtime/bus: a lockstep hop then wakes fewer threads), and a layout the
/// user gives in `ZENOH_RUNTIME` stands.
#[test]
fn a_zenoh_run_keeps_zenoh_on_two_threads_unless_the_user_says_otherwise() {
    let graph = "worlds/graphs/go-2d.toml";
    for (user_layout, wanted_acceptor_thread) in
        [(None, false), (Some("(acc: (worker_threads: 1))"), true)]
    {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        let mut c = enact();
        c.args([
            "run",
            graph,
            "--transport",
            "zenoh",
            "--listen",
            &endpoint,
            "--external",
            "planner",
        ])
        .args([
            "--run-id",
            &format!("threads{}{}", std::process::id(), wanted_acceptor_thread),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        match user_layout {
            Some(layout) => c.env("ZENOH_RUNTIME", layout),
            None => c.env_remove("ZENOH_RUNTIME"),
        };
        let mut coordinator = c.spawn().unwrap();
        wait_listening(&endpoint);
        // zenoh starts a runtime's threads on its first task: wait for the ones looked for.
        let start = Instant::now();
        let mut names = thread_names(coordinator.id());
        let has = |names: &[String], prefix: &str| names.iter().any(|n| n.starts_with(prefix));
        while !(has(&names, "app-") && (has(&names, "acc-") || !wanted_acceptor_thread))
            && start.elapsed() < Duration::from_secs(30)
        {
            std::thread::sleep(Duration::from_millis(50));
            names = thread_names(coordinator.id());
        }
        let _ = coordinator.kill();
        let _ = coordinator.wait();
        let zenoh_thread = |prefix: &str| has(&names, prefix);
        assert!(zenoh_thread("app-"), "no zenoh worker among {names:?}");
        assert_eq!(
            zenoh_thread("acc-"),
            wanted_acceptor_thread,
            "{user_layout:?}: {names:?}"
        );
        if user_layout.is_none() {
            for other in ["rx-", "net-"] {
                assert!(
                    !zenoh_thread(other),
                    "a zenoh `{other}` thread among {names:?}"
                );
            }
        }
    }
}

/// A `ZENOH_RUNTIME` zenoh cannot use (it would panic at its first task) stops a zenoh run and a
/// hand-started node with a message saying what is wrong, before any session opens.
#[test]
fn a_bad_zenoh_runtime_layout_is_refused_with_a_message() {
    let graph = "worlds/graphs/go-2d.toml";
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    for words in [
        vec!["run", graph, "--transport", "zenoh"],
        vec![
            "node",
            graph,
            "--name",
            "planner",
            "--transport",
            "zenoh",
            "--run",
            "nothere",
            "--connect",
            &endpoint,
        ],
    ] {
        let o = enact()
            .args(&words)
            .env("ZENOH_RUNTIME", "(rx: (worker_threads: 0))")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{words:?}: {err}");
        assert!(
            err.contains("ZENOH_RUNTIME is not a zenoh runtime layout (a runtime with no threads)"),
            "{words:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{words:?}: {err}");
    }
}

/// `Go` reaches a node that missed it (seen once over TLS: a node whose subscription had not yet
/// reached the router when `Go` was sent waited for it while the run waited for the node): a
/// node still announcing `ready` after the run started is answered with `Go` again. Here the
/// hand-started planner is the test itself, announcing until it has heard `Go` twice.
#[test]
fn a_node_that_missed_go_is_told_again() {
    use enact_cosim::message::{decode, encode, Control};
    use enact_cosim::transport::{Bus, ZenohBus};
    let graph = "worlds/graphs/go-2d.toml";
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let run_id = format!("missedgo{}", std::process::id());
    let mut coordinator = zenoh_coordinator(
        graph,
        &endpoint,
        &["--external", "planner", "--run-id", &run_id],
    );
    let session = enact_cosim::ZenohSettings {
        connect: vec![endpoint.clone()],
        ..enact_cosim::ZenohSettings::default()
    }
    .open()
    .unwrap();
    let mut bus = ZenohBus::new(&run_id, session);
    let mut control = bus.mailbox(&["control".to_string()]).unwrap();
    let mut outlet = bus.publisher("control").unwrap();
    let ready = encode(&Control::Ready {
        node: "planner".into(),
    })
    .unwrap();
    let (mut gos, start) = (0, Instant::now());
    while gos < 2 && start.elapsed() < Duration::from_secs(60) {
        outlet.send(&ready).unwrap();
        while let Some((_, bytes)) = control.recv(Duration::from_millis(100)).unwrap() {
            if matches!(decode::<Control>(&bytes, "control"), Ok(Control::Go)) {
                gos += 1;
            }
        }
    }
    let _ = coordinator.kill();
    let _ = coordinator.wait();
    assert!(gos >= 2, "`Go` heard {gos} times in 60 s of announcing");
}

/// Garbage and spoofed messages on a live zenoh run (issue 18, item 11) are dropped with a log
/// line: the run completes with the trace it gives alone.
#[test]
fn garbage_and_spoofed_zenoh_messages_are_dropped_and_the_run_completes() {
    use enact_cosim::message::{encode, Control};
    use enact_cosim::transport::{Bus, ZenohBus};
    let graph = "worlds/graphs/go-2d.toml";
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let run_id = format!("spoofed{}", std::process::id());
    let coordinator = zenoh_coordinator(graph, &endpoint, &["--run-id", &run_id]);
    let session = enact_cosim::ZenohSettings {
        connect: vec![endpoint.clone()],
        ..enact_cosim::ZenohSettings::default()
    }
    .open()
    .unwrap();
    let spoofed = encode(&Control::Failed {
        node: "mallory".into(),
        error: "spoofed".into(),
    })
    .unwrap();
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let attacker = {
        let (done, run_id) = (done.clone(), run_id.clone());
        std::thread::spawn(move || {
            let mut bus = ZenohBus::new(&run_id, session);
            let mut outlets: Vec<_> = ["state", "fluents", "action", "control"]
                .iter()
                .map(|t| bus.publisher(t).unwrap())
                .collect();
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                for o in outlets.iter_mut() {
                    let _ = o.send(&[0xff, 0x13, 0x37, 0x00, 0x42]);
                }
                let _ = outlets[3].send(&spoofed);
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    let o = wait_with_limit(coordinator, Duration::from_secs(120));
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = attacker.join();
    let attacked = without_timing(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("dropped a malformed message"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(attacked, without_timing(&run(&["run", graph, "--json"])));
}

/// A certificate authority (`ca.pem`), and a coordinator certificate for 127.0.0.1 and
/// localhost signed by it (`coordinator.pem`, `coordinator.key`), written to `dir`; with
/// `name`, the authority's file is called `{name}.pem`.
fn certificates(dir: &Path, name: &str) -> [PathBuf; 3] {
    use rcgen::{BasicConstraints, CertificateParams, CertifiedIssuer, IsCa, KeyPair};
    let mut ca = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    let ca = CertifiedIssuer::self_signed(ca, KeyPair::generate().unwrap()).unwrap();
    let key = KeyPair::generate().unwrap();
    let cert = CertificateParams::new(vec!["127.0.0.1".to_string(), "localhost".to_string()])
        .unwrap()
        .signed_by(&key, &ca)
        .unwrap();
    let paths = [
        dir.join(format!("{name}.pem")),
        dir.join(format!("{name}-coordinator.pem")),
        dir.join(format!("{name}-coordinator.key")),
    ];
    std::fs::write(&paths[0], ca.pem()).unwrap();
    std::fs::write(&paths[1], cert.pem()).unwrap();
    std::fs::write(&paths[2], key.serialize_pem()).unwrap();
    paths
}

/// zenoh over TLS (issue 18): the run, its nodes on `tls/` links, gives the same trace as in
/// process; a node that trusts another authority cannot join it.
#[test]
fn a_zenoh_run_over_tls_gives_the_same_trace_and_refuses_an_untrusted_node() {
    let dir = tempfile::tempdir().unwrap();
    let [ca, cert, key] = certificates(dir.path(), "ca");
    let tls = |args: &mut Command| {
        args.arg("--tls-ca")
            .arg(&ca)
            .arg("--tls-cert")
            .arg(&cert)
            .arg("--tls-key")
            .arg(&key);
    };
    let graph = "worlds/graphs/go-2d.toml";
    let inproc = without_timing(&run(&["run", graph, "--json"]));
    let mut command = enact();
    command.args(["run", graph, "--transport", "zenoh", "--json"]);
    tls(&mut command);
    assert_eq!(without_timing(&command.output().unwrap()), inproc);

    // A hand-started planner that trusts another authority is refused at the TLS handshake.
    let [other_ca, _, _] = certificates(dir.path(), "other");
    let endpoint = format!("tls/127.0.0.1:{}", free_port());
    let mut coordinator = enact();
    coordinator
        .args(["run", graph, "--transport", "zenoh", "--listen", &endpoint])
        .args(["--external", "planner", "--run-id", "tls-untrusted"])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    tls(&mut coordinator);
    let mut coordinator = coordinator.spawn().unwrap();
    wait_listening(&endpoint);
    let node = enact()
        .args(["node", graph, "--name", "planner", "--run", "tls-untrusted"])
        .args(["--transport", "zenoh", "--connect", &endpoint])
        .arg("--tls-ca")
        .arg(&other_ca)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = wait_with_limit(node, Duration::from_secs(60));
    let _ = coordinator.kill();
    let _ = coordinator.wait();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("refused this peer: the TLS handshake or the credentials failed"),
        "{err}"
    );
}

/// `enact run --external` prints the run id and the exact command a node started by hand
/// needs, and then each step as soon as it is complete, while the run goes on (issue 21).
/// A go graph whose planner takes seconds a step, so a run is still going when its first step
/// is printed, and whose step timeout (ten minutes) no test waits for.
fn steady_graph(dir: &Path) -> PathBuf {
    go_graph(
        dir,
        "steady.toml",
        "step_timeout_s = 600",
        "",
        "plugin = \"builtin:uct\"\nsettings = { iterations = \"20000\" }",
    )
}

type Lines = std::io::Lines<std::io::BufReader<std::process::ChildStdout>>;

/// `enact run GRAPH --transport zenoh --external planner EXTRA...`: the coordinator, the lines
/// of its standard output after the two it starts with, and the words of the `enact node`
/// command it prints for the planner (checked to connect over loopback).
fn run_awaiting_planner(
    graph: &Path,
    extra: &[&str],
    stderr: Stdio,
) -> (Child, Lines, Vec<String>) {
    use std::io::BufRead;
    let mut coordinator = enact()
        .args(["run", graph.to_str().unwrap(), "--transport", "zenoh"])
        .args(["--external", "planner"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(coordinator.stdout.take().unwrap()).lines();
    let header = lines.next().unwrap().unwrap();
    assert!(
        header.starts_with("run ") && header.contains(" over zenoh: go(Robot,Target)"),
        "{header}"
    );
    let waiting = lines.next().unwrap().unwrap();
    let command = waiting
        .split('`')
        .nth(3)
        .unwrap_or_else(|| panic!("no command in {waiting:?}"));
    let words: Vec<String> = command.split_whitespace().map(str::to_string).collect();
    assert_eq!(words[..2], ["enact", "node"], "{waiting}");
    assert!(command.contains("--connect tcp/127.0.0.1:"), "{waiting}");
    (coordinator, lines, words)
}

/// Starts the node a coordinator asked for (`words`: its `enact node ...` command).
fn start_node(words: &[String]) -> Child {
    enact()
        .args(&words[1..])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn a_run_prints_what_a_hand_started_node_needs_and_each_step_as_it_happens() {
    let dir = tempfile::tempdir().unwrap();
    let graph = steady_graph(dir.path());
    let (mut coordinator, mut lines, words) = run_awaiting_planner(&graph, &[], Stdio::null());
    let mut next = || lines.next().unwrap().unwrap();
    let mut node = start_node(&words);
    let step = next();
    assert!(step.starts_with("step  1: "), "{step}");
    assert!(
        coordinator.try_wait().unwrap().is_none(),
        "the first step is printed while the run goes on"
    );
    let _ = coordinator.kill();
    let _ = coordinator.wait();
    let _ = node.kill();
    let _ = node.wait();
}

/// Issue 21: a node started by hand that dies is named at once (its zenoh liveliness token goes
/// with it), not after the step timeout, which is ten minutes here.
#[test]
fn a_killed_hand_started_node_is_named_at_once_not_after_the_step_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let graph = steady_graph(dir.path());
    let (coordinator, mut lines, words) = run_awaiting_planner(&graph, &[], Stdio::piped());
    let mut node = start_node(&words);
    let step = lines.next().unwrap().unwrap();
    assert!(step.starts_with("step  1: "), "{step}");
    // Killed mid-run, as a crash would: no goodbye on the bus.
    node.kill().unwrap();
    let killed = std::time::Instant::now();
    node.wait().unwrap();
    let out = coordinator.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("node `planner` stopped after step")
            && stderr.contains("zenoh liveliness token was withdrawn"),
        "{stderr}"
    );
    assert!(!stderr.contains("no message for"), "{stderr}");
    eprintln!(
        "the coordinator named the killed node {:.2} s after the kill",
        killed.elapsed().as_secs_f64()
    );
}

/// Issue 21: a Python client with only the official zenoh bindings follows a live run over
/// zenoh by the documented wire format (`docs/cosim.md`, `clients/python/follow_run.py`), and
/// what it decodes is the coordinator's own trace, step for step.
#[test]
fn a_python_zenoh_client_decodes_a_live_run_exactly_as_the_coordinator_records_it() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let graph = go_graph(dir.path(), "followed.toml", "", "", "");
    let saved = dir.path().join("execution.json");
    let (mut coordinator, _lines, words) =
        run_awaiting_planner(&graph, &["--save", saved.to_str().unwrap()], Stdio::null());
    let after = |flag: &str| {
        let i = words.iter().position(|w| *w == flag).unwrap();
        words[i + 1].to_string()
    };
    let (run, endpoint) = (after("--run"), after("--connect"));
    // The client subscribes before the run can start: the run waits for its planner.
    let followed = dir.path().join("followed.json");
    let mut client = Command::new("python3")
        .arg(repo().join("clients/python/follow_run.py"))
        .args(["--connect", &endpoint, "--run", &run])
        .arg("--json")
        .arg(&followed)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut client_lines = std::io::BufReader::new(client.stdout.take().unwrap()).lines();
    let hello = client_lines.next().unwrap().unwrap();
    assert!(hello.starts_with("following run "), "{hello}");
    // Let the subscription reach the router before the first message is sent.
    std::thread::sleep(std::time::Duration::from_millis(500));
    let mut node = start_node(&words);
    let status = coordinator.wait().unwrap();
    let _ = node.wait();
    assert!(status.success());
    let printed: Vec<String> = client_lines.map(Result::unwrap).collect();
    assert!(client.wait().unwrap().success(), "{printed:?}");
    assert!(
        printed.iter().any(|l| l.starts_with("step  1: ")),
        "{printed:?}"
    );

    let ours: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&saved).unwrap()).unwrap();
    let theirs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&followed).unwrap()).unwrap();
    for field in [
        "outcome",
        "start_state",
        "start_fluents",
        "start_relational",
    ] {
        assert_eq!(theirs[field], ours[field], "{field}");
    }
    let (a, b) = (
        theirs["steps"].as_array().unwrap(),
        ours["steps"].as_array().unwrap(),
    );
    assert!(!b.is_empty());
    assert_eq!(a.len(), b.len(), "steps");
    for (s, t) in a.iter().zip(b) {
        for field in [
            "step",
            "action",
            "planning_ms",
            "state",
            "fluents",
            "relational",
            "active",
            "outcome",
            "heuristic",
        ] {
            assert_eq!(s[field], t[field], "step {}: {field}", t["step"]);
        }
    }
}

/// A lexicon entry without its wall-clock fields (the only ones that may differ between runs).
fn lexicon_entry(dir: &Path, verb: &str) -> serde_json::Value {
    let path = dir.join(format!("{verb}.verb.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for e in v["episodes"].as_array_mut().unwrap() {
        e["planning_ms"] = 0.into();
    }
    v
}

#[test]
fn a_teaching_graph_gives_the_lexicon_of_enact_teach_on_every_transport() {
    let dir = tempfile::tempdir().unwrap();
    let lexicon = |name: &str| dir.path().join(name).display().to_string();
    let graph = "worlds/graphs/teach-go-2d.toml";
    // Four episodes: two incomplete (both demonstrated), then two successes (seed 0).
    let episodes = "4";
    let out = run(&[
        "teach",
        "go",
        "--world",
        "2d",
        "--seed",
        "0",
        "--episodes",
        episodes,
        "--lexicon",
        &lexicon("teach"),
    ]);
    common::ok(out);
    let taught = lexicon_entry(&dir.path().join("teach"), "go");
    let labels: Vec<&str> = taught["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["label"].as_str().unwrap())
        .collect();
    // A run that taught nothing would compare equal too: this one learned and demonstrated.
    assert_eq!(labels.len(), 4);
    assert!(
        labels.contains(&"success") && labels.contains(&"incomplete"),
        "{labels:?}"
    );
    for transport in ["inproc", "iceoryx2", "zenoh"] {
        let out = run(&[
            "run",
            graph,
            "--transport",
            transport,
            "--episodes",
            episodes,
            "--lexicon",
            &lexicon(transport),
        ]);
        let text = common::ok(out);
        assert!(
            text.contains("episode   4") && text.contains("taught `go` for 4 episodes"),
            "{transport}: {text}"
        );
        assert_eq!(
            lexicon_entry(&dir.path().join(transport), "go"),
            taught,
            "{transport}: the teaching graph's lexicon against `enact teach`'s"
        );
    }
    // Either one resumes what the other began: two episodes by `enact teach`, two more by the
    // graph, give the same lexicon as four by either.
    let half = lexicon("half");
    common::ok(run(&[
        "teach",
        "go",
        "--world",
        "2d",
        "--seed",
        "0",
        "--episodes",
        "2",
        "--lexicon",
        &half,
    ]));
    let text = common::ok(run(&[
        "run",
        graph,
        "--episodes",
        episodes,
        "--lexicon",
        &half,
    ]));
    assert!(text.contains("episodes 3 to 4"), "{text}");
    assert_eq!(lexicon_entry(&dir.path().join("half"), "go"), taught);
    // A verb taught with another protocol is not silently resumed with this one.
    let always = lexicon("always");
    common::ok(run(&[
        "teach",
        "go",
        "--world",
        "2d",
        "--episodes",
        "1",
        "--demonstrate",
        "always",
        "--lexicon",
        &always,
    ]));
    let out = run(&["run", graph, "--episodes", "2", "--lexicon", &always]);
    assert!(!out.status.success());
    assert!(
        common::stderr(&out).contains("taught with demonstrations always, not after-failure"),
        "{}",
        common::stderr(&out)
    );
}

#[test]
fn a_peer_with_credentials_is_refused_before_it_connects() {
    let graph = repo().join("worlds/graphs/go-2d.toml");
    let graph = graph.to_str().unwrap();
    let node = |extra: &[&str]| {
        let mut args = vec![
            "node",
            graph,
            "--name",
            "planner",
            "--run",
            "r1",
            "--transport",
            "zenoh",
            "--connect",
            "tcp/127.0.0.1:9",
        ];
        args.extend(extra);
        enact()
            .args(&args)
            .env("ENACT_ZENOH_PASSWORD", "secret")
            .output()
            .unwrap()
    };
    let o = node(&["--peer", "--user", "alice"]);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--peer works without --user and TLS only"),
        "{stderr}"
    );
    // `--peers` and `--listen` belong to a peer.
    let o = node(&["--peers", "4"]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--peer"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
