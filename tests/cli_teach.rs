//! End-to-end tests of teaching: `enact teach` (automatic and interactive, the latter driven by
//! keystrokes through a pseudo-terminal), `enact define`, `enact lexicon list`, `enact
//! experiment figure2`, and the lexicon's crash safety under `kill -9` at random moments.

mod common;
use common::{bin, ok};

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn enact(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().unwrap()
}

fn entry(lexicon: &Path, verb: &str) -> Value {
    let text = std::fs::read_to_string(lexicon.join(format!("{verb}.verb.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// What must come out the same on every run with the same seed (not the planning times).
fn replayable(entry: &Value) -> Vec<(Value, Value, Value, Value, Value)> {
    entry["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["scenario"].clone(),
                e["seed"].clone(),
                e["label"].clone(),
                e["machine_size"].clone(),
                e["demonstration"].clone(),
            )
        })
        .collect()
}

/// `enact teach go --world WORLD [--episodes N] --lexicon DIR EXTRA...`.
fn teach_go(world: &str, episodes: Option<&str>, lexicon: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["teach", "go", "--world", world];
    if let Some(n) = episodes {
        args.extend(["--episodes", n]);
    }
    args.extend(["--lexicon", s(lexicon)]);
    args.extend(extra);
    enact(&args)
}

#[test]
fn teach_saves_every_episode_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let lex = dir.path().join("lexicon");
    let out = ok(teach_go("3d", Some("4"), &lex, &[]));
    assert_eq!(out.matches("episode ").count(), 4, "{out}");
    let e = entry(&lex, "go");
    assert_eq!(e["episodes"].as_array().unwrap().len(), 4);
    assert_eq!(e["progress"]["completed"], 4);
    // The first episode knows nothing: the agent does nothing, the teacher demonstrates.
    assert_eq!(e["episodes"][0]["label"], "incomplete");
    assert_eq!(e["episodes"][0]["demonstration"], "success");
    assert_eq!(e["traces"][1]["source"], "demonstration");
    // Resuming continues at episode 5 and ends where an uninterrupted run ends.
    let out = ok(teach_go("3d", Some("12"), &lex, &[]));
    assert!(out.contains("resuming at episode 5"), "{out}");
    let resumed = entry(&lex, "go");
    let whole = dir.path().join("whole");
    ok(teach_go("3d", None, &whole, &[]));
    assert_eq!(replayable(&resumed), replayable(&entry(&whole, "go")));
    // VFSM masters 3D go: the last episodes succeed, but for one at most (a plan that passes
    // over the target on its way and leaves it, which the teacher calls a violation).
    let labels: Vec<&str> = resumed["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["label"].as_str().unwrap())
        .collect();
    assert!(
        labels[6..].iter().filter(|l| **l != "success").count() <= 1,
        "{labels:?}"
    );
    let list = ok(enact(&["lexicon", "list", "--lexicon", s(&lex)]));
    assert!(
        list.contains("go(Robot,Target)") && list.contains("12 episodes"),
        "{list}"
    );
}

#[test]
fn define_composes_from_the_lexicon_and_improves_with_teaching() {
    let dir = tempfile::tempdir().unwrap();
    let lex = dir.path().join("lexicon");
    let def = "go-via(R,W,T) = go(R,W) then go(R,T)";
    // Nothing to compose from yet: refused, nothing written.
    let o = enact(&["define", def, "--lexicon", s(&lex)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("`go` is not in the lexicon"));
    assert!(!lex.join("go-via.verb.json").exists());

    ok(teach_go("2d", Some("1"), &lex, &[]));
    let out = ok(enact(&["define", def, "--lexicon", s(&lex)]));
    assert!(out.contains("defined go-via(R,W,T)"), "{out}");
    let size = |list: &str| -> u32 {
        let line = list.lines().find(|l| l.starts_with("go-via")).unwrap();
        line.split_whitespace().nth(2).unwrap().parse().unwrap()
    };
    let before = size(&ok(enact(&["lexicon", "list", "--lexicon", s(&lex)])));
    // A composed verb is taught through its parts.
    let o = enact(&["teach", "go-via", "--world", "2d", "--lexicon", s(&lex)]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("composed verb"));
    // Teaching go changes go-via, which is composed afresh from the current go.
    ok(teach_go("2d", Some("3"), &lex, &[]));
    let after = size(&ok(enact(&["lexicon", "list", "--lexicon", s(&lex)])));
    assert_ne!(before, after, "go-via did not change when go was taught");
    // The lexicon's own files are models to every command that reads one: the learned go,
    // and go-via composed from it.
    for (file, signature) in [
        ("go", "verb go(Robot,Target)"),
        ("go-via", "verb go-via(R,W,T)"),
    ] {
        let path = lex.join(format!("{file}.verb.json"));
        let shown = ok(enact(&["verb", "show", s(&path), "--engine", "native"]));
        assert!(shown.starts_with(signature), "{shown}");
    }
    let composed = dir.path().join("go-via-again.json");
    let go_file = lex.join("go.verb.json");
    ok(enact(&[
        "verb",
        "compose",
        def,
        "--with",
        s(&go_file),
        "-o",
        s(&composed),
    ]));
    assert!(composed.exists());
    // A bad definition leaves the saved one alone.
    let o = enact(&["define", "go-via(R,W,T) = go(R,W,T)", "--lexicon", s(&lex)]);
    assert!(!o.status.success());
    assert_eq!(entry(&lex, "go-via")["definition"], def);
}

/// `enact experiment figure2` with 2 trajectories of 3 episodes of `curves`, into `out`.
fn small_figure2(curves: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "experiment",
        "figure2",
        "--trajectories",
        "2",
        "--episodes",
        "3",
        "--curves",
        curves,
    ];
    args.extend(extra);
    args.extend(["--out", s(out)]);
    enact(&args)
}

#[test]
fn experiment_writes_csv_json_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("results");
    let o = small_figure2("go-3d-vfsm,go-3d-ml,go-3d-irl", &out_dir, &[]);
    // Off a terminal (a log, CI) progress still shows, as lines on stderr; the last one says
    // every trajectory is done.
    let progress = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        progress.contains("6/6 trajectories, ") && progress.contains("successful"),
        "{progress}"
    );
    let out = ok(o);
    assert!(out.contains("6 trajectories"), "{out}");
    let csv = std::fs::read_to_string(out_dir.join("figure2.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3 * 2 * 3, "{csv}");
    for curve in ["go-3d-vfsm", "go-3d-ml", "go-3d-irl"] {
        for t in 0..2 {
            for k in 1..=3 {
                let prefix = format!("{curve},");
                let found = rows.iter().filter(|r| {
                    let f: Vec<&str> = r.split(',').collect();
                    r.starts_with(&prefix) && f[4] == t.to_string() && f[5] == k.to_string()
                });
                assert_eq!(found.count(), 1, "{curve} trajectory {t} episode {k}");
            }
        }
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("figure2.json")).unwrap())
            .unwrap();
    assert_eq!(json["records"].as_array().unwrap().len(), 18);
    assert_eq!(json["points"].as_array().unwrap().len(), 9);
    let png = std::fs::read(out_dir.join("figure2.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out_dir.join("figure2.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("VFSM") && svg.contains("go (3D)"));
    assert!(std::fs::read_to_string(out_dir.join("planning-time.md"))
        .unwrap()
        .contains("| go-3d-ml |"));
    // The same seed gives the same results whatever the number of threads.
    let again = dir.path().join("again");
    ok(small_figure2(
        "go-3d-vfsm,go-3d-ml,go-3d-irl",
        &again,
        &["--threads", "1"],
    ));
    let strip = |text: String| -> Vec<String> {
        // Everything but the planning-time columns.
        text.lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                [&f[..10], &f[11..14]].concat().join(",")
            })
            .collect()
    };
    assert_eq!(
        strip(csv.clone()),
        strip(std::fs::read_to_string(again.join("figure2.csv")).unwrap())
    );
    // The baselines as their policy-learner components give the same results as native.
    let wasm = dir.path().join("wasm");
    ok(small_figure2(
        "go-3d-ml,go-3d-irl",
        &wasm,
        &["--engine", "wasm"],
    ));
    let native: Vec<String> = strip(csv)
        .into_iter()
        .filter(|l| !l.starts_with("go-3d-vfsm"))
        .collect();
    assert_eq!(
        native,
        strip(std::fs::read_to_string(wasm.join("figure2.csv")).unwrap())
    );
}

/// Kills the teaching process at random moments, many times; after each kill the lexicon
/// loads, holds exactly the completed episodes (a prefix of an uninterrupted run), and
/// teaching resumes; in the end it equals the uninterrupted run.
#[test]
fn lexicon_survives_kill_at_random_moments() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let clock = std::time::Instant::now();
    ok(teach_go("3d", None, &whole, &[]));
    let full_run = clock.elapsed();
    let reference = replayable(&entry(&whole, "go"));
    let lex = dir.path().join("killed");
    // A fixed pseudo-random sequence of kill times across the whole run.
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    let mut kills = 0;
    let mut seen_partial = false;
    for _ in 0..25 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let delay = full_run.mul_f64((x % 1000) as f64 / 1000.0 * 1.1);
        let mut child = Command::new(bin())
            .args(["teach", "go", "--world", "3d", "--lexicon", s(&lex)])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(delay);
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        child.wait().unwrap();
        // The lexicon loads with every completed step, and nothing else.
        let listed = enact(&["lexicon", "list", "--lexicon", s(&lex)]);
        assert!(
            listed.status.success(),
            "{}",
            String::from_utf8_lossy(&listed.stderr)
        );
        if !lex.join("go.verb.json").exists() {
            continue;
        }
        let e = entry(&lex, "go");
        let done = replayable(&e);
        assert_eq!(
            e["progress"]["completed"].as_u64().unwrap() as usize,
            done.len()
        );
        assert_eq!(
            done[..],
            reference[..done.len()],
            "not a prefix of the uninterrupted run"
        );
        let max_episode = e["traces"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["episode"].as_u64().unwrap())
            .max()
            .unwrap_or(0);
        assert_eq!(max_episode as usize, done.len());
        seen_partial |= !done.is_empty() && done.len() < reference.len();
        if done.len() == reference.len() {
            // Start again so that later kills land mid-run too.
            std::fs::remove_dir_all(&lex).unwrap();
        }
    }
    assert!(kills >= 5, "only {kills} runs were killed");
    assert!(seen_partial, "no kill landed between episodes");
    ok(teach_go("3d", None, &lex, &[]));
    assert_eq!(replayable(&entry(&lex, "go")), reference);
}

/// Presses one key (no Enter).
fn key(p: &mut rexpect::session::PtySession, k: &str) {
    p.send(k).unwrap();
    p.flush().unwrap();
}

/// A person teaches through a terminal: one key per label, actions typed as a demonstration.
#[test]
fn interactive_teaching_by_keystrokes() {
    let dir = tempfile::tempdir().unwrap();
    let lex = dir.path().join("lexicon");
    let command = format!(
        "{} teach go --world 3d --interactive --lexicon {}",
        bin(),
        s(&lex)
    );
    let mut p = rexpect::spawn(&command, Some(120_000)).unwrap();
    p.exp_string("episode 1: go/11").unwrap();
    p.exp_string("the agent did nothing").unwrap();
    p.exp_string("How did it do?").unwrap();
    key(&mut p, "x");
    p.exp_string("not one of").unwrap();
    key(&mut p, "i");
    p.exp_string("Show it?").unwrap();
    p.send_line("fly").unwrap();
    p.exp_string("unknown action `fly`").unwrap();
    p.send_line("turn-left turn-left turn-left turn-left forward forward forward forward")
        .unwrap();
    p.exp_string("learned from your demonstration").unwrap();
    p.exp_string("episode 2:").unwrap();
    p.exp_string("How did it do?").unwrap();
    key(&mut p, "s");
    p.exp_string("episode 3:").unwrap();
    p.exp_string("How did it do?").unwrap();
    key(&mut p, "q");
    p.exp_string("bye").unwrap();
    p.exp_eof().unwrap();

    let e = entry(&lex, "go");
    let sources: Vec<&str> = e["traces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["source"].as_str().unwrap())
        .collect();
    assert_eq!(sources, ["execution", "person", "execution"]);
    let labels: Vec<&str> = e["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["incomplete", "success"]);
    // Learned from the person's demonstration: the agent acted in episode 2.
    assert!(e["episodes"][1]["steps"].as_u64().unwrap() > 0);
    assert!(e["model"]["machine"]["states"].as_array().unwrap().len() > 1);
}

/// Bad requests and broken lexicon files are refused with a clear message, and nothing saved is
/// touched.
#[test]
fn bad_input_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let lex = dir.path().join("lexicon");
    let err = |o: Output| {
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = err(enact(&[
        "teach",
        "fly",
        "--world",
        "2d",
        "--lexicon",
        s(&lex),
    ]));
    assert!(e.contains("cannot teach `fly`"), "{e}");
    let e = err(enact(&[
        "teach",
        "go",
        "--world",
        "4d",
        "--lexicon",
        s(&lex),
    ]));
    assert!(e.contains("unknown world `4d`"), "{e}");
    ok(teach_go("2d", Some("1"), &lex, &[]));
    let e = err(teach_go("3d", None, &lex, &[]));
    assert!(e.contains("taught in the 2d world"), "{e}");
    // A damaged file is named with its line, and left as it is.
    let file = lex.join("go.verb.json");
    let damaged = "{\n  \"format\": \"enact.lexicon-verb\",\n  oops\n}\n";
    std::fs::write(&file, damaged).unwrap();
    let e = err(teach_go("2d", Some("2"), &lex, &[]));
    assert!(e.contains("go.verb.json") && e.contains("line 3"), "{e}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), damaged);
    let e = err(enact(&["lexicon", "list", "--lexicon", s(&lex)]));
    assert!(e.contains("go.verb.json"), "{e}");
    let e = err(enact(&[
        "experiment",
        "figure2",
        "--curves",
        "go-4d-vfsm",
        "--out",
        s(&dir.path().join("r")),
    ]));
    assert!(
        e.contains("unknown curve `go-4d-vfsm`") && e.contains("go-2d-vfsm"),
        "{e}"
    );
}

/// Teaching with the VFSM inside the verb-learner component gives exactly the native episodes
/// and the same saved model.
#[test]
fn teaching_through_the_verb_learner_component_matches_native() {
    let dir = tempfile::tempdir().unwrap();
    let (native, wasm) = (dir.path().join("native"), dir.path().join("wasm"));
    for world in ["3d", "2d"] {
        ok(teach_go(world, Some("3"), &native, &[]));
        ok(teach_go(world, Some("3"), &wasm, &["--engine", "wasm"]));
        let (a, b) = (entry(&native, "go"), entry(&wasm, "go"));
        assert_eq!(replayable(&a), replayable(&b), "{world}");
        assert_eq!(a["model"], b["model"], "{world}");
        assert_eq!(a["traces"], b["traces"], "{world}");
        std::fs::remove_dir_all(&native).unwrap();
        std::fs::remove_dir_all(&wasm).unwrap();
    }
}

#[test]
fn the_demonstration_survey_reports_every_scenario() {
    let text = ok(enact(&[
        "experiment",
        "demonstrations",
        "--verbs",
        "go-via-2d,deliver-3d",
        "--episodes",
        "2",
    ]));
    for n in 1..=6 {
        assert!(
            text.contains(&format!("| go-via | 2d | go-via/0{n} | 2/2 |")),
            "{text}"
        );
    }
    assert!(
        text.contains("| **go-via** | 2d | all | **12/12 (100%)** |"),
        "{text}"
    );
    assert!(
        text.contains("| **deliver** | 3d | all | **12/12 (100%)** |"),
        "{text}"
    );
    let bad = enact(&["experiment", "demonstrations", "--verbs", "go"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`go` is not VERB-WORLD"));
}

/// The signature learner teaches intercept where the core-path learner cannot (issue 17), in
/// the verb-learner component exactly as natively; a stored verb keeps its learner.
#[test]
fn the_signature_learner_teaches_intercept_natively_and_in_its_component() {
    let dir = tempfile::tempdir().unwrap();
    let teach = |lexicon: &Path, extra: &[&str]| {
        let mut args = vec![
            "teach",
            "intercept",
            "--world",
            "2d",
            "--episodes",
            "6",
            "--lexicon",
            s(lexicon),
            "--learner",
            "signature",
        ];
        args.extend_from_slice(extra);
        ok(enact(&args))
    };
    let (native, wasm) = (dir.path().join("native"), dir.path().join("wasm"));
    teach(&native, &[]);
    teach(&wasm, &["--engine", "wasm"]);
    let (a, b) = (entry(&native, "intercept"), entry(&wasm, "intercept"));
    assert_eq!(a["model"], b["model"]);
    assert_eq!(replayable(&a), replayable(&b));
    assert_eq!(a["model"]["learner"]["kind"], "signature");
    // In the run of the tests' seed, the verb is carried out in unseen scenarios once three
    // demonstrations are in (the core-path learner: none of the six episodes).
    let successes = a["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["label"] == "success")
        .count();
    assert!(successes >= 2, "{}", a["episodes"]);
    let refused = enact(&[
        "teach",
        "intercept",
        "--world",
        "2d",
        "--lexicon",
        s(&native),
        "--learner",
        "corepath",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr)
        .contains("learns with signature:0.8, not corepath"));
}

/// A go scenario of the 2D world with the target at (x, y) and a distractor place.
fn go_layout(x: f64, y: f64) -> String {
    format!(
        "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = {{ Robot = \"agent\", Target = \"goal\" }}\n\
         [[object]]\nname = \"agent\"\nclass = \"agent\"\nx = 0.0\ny = 0.0\nheading = 0.0\n\
         [[object]]\nname = \"goal\"\nclass = \"place\"\nx = {x}\ny = {y}\n\
         [[object]]\nname = \"other\"\nclass = \"place\"\nx = {}\ny = {}\n",
        -y,
        x
    )
}

/// A go-via scenario of the 2D world through (wx, wy) to (tx, ty).
fn go_via_layout(wx: f64, wy: f64, tx: f64, ty: f64) -> String {
    format!(
        "world = \"2d\"\n[command]\nverb = \"go-via\"\n\
         binding = {{ Robot = \"agent\", Waypoint = \"via\", Target = \"goal\" }}\n\
         [[object]]\nname = \"agent\"\nclass = \"agent\"\nx = 0.0\ny = 0.0\nheading = 0.0\n\
         [[object]]\nname = \"via\"\nclass = \"place\"\nx = {wx}\ny = {wy}\n\
         [[object]]\nname = \"goal\"\nclass = \"place\"\nx = {tx}\ny = {ty}\n"
    )
}

/// `enact experiment FILE.toml` over a scenario folder written here: each curve's own
/// trajectories and episodes, a bootstrapped curve, outputs named after the experiment, and
/// every scored execution in one of the folder's scenarios.
#[test]
fn an_experiment_file_runs_its_curves_over_a_users_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let layouts = dir.path().join("layouts");
    for (verb, files) in [
        (
            "go",
            vec![
                go_layout(1.8, 0.4),
                go_layout(-0.6, 1.7),
                go_layout(1.2, -1.5),
            ],
        ),
        (
            "go-via",
            vec![
                go_via_layout(1.0, 0.6, 2.2, -0.4),
                go_via_layout(0.4, -1.1, -1.2, -1.6),
            ],
        ),
    ] {
        let folder = layouts.join(verb);
        std::fs::create_dir_all(&folder).unwrap();
        for (i, text) in files.iter().enumerate() {
            std::fs::write(folder.join(format!("l{i}.toml")), text).unwrap();
        }
    }
    let file = dir.path().join("mine.toml");
    std::fs::write(
        &file,
        r#"
description = "go on layouts nobody tuned for"
trajectories = 2
seed = 7
episodes = 3

[[curve]]
verb = "go"
world = "2d"
method = "vfsm"
scenarios = "layouts/go"

[[curve]]
verb = "go"
world = "2d"
method = "ml"
scenarios = "layouts/go"
trajectories = 1

[[curve]]
id = "via-from-go"
verb = "go-via"
world = "2d"
method = "vfsm-signature"
taught = "go"
definition = "go-via(Robot,Waypoint,Target) = go(Robot,Waypoint) then go(Robot,Target)"
scenarios = "layouts/go"
scored-scenarios = "layouts/go-via"
episodes = 2
"#,
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let out = ok(enact(&[
        "experiment",
        s(&file),
        "--out",
        s(&out_dir),
        "--threads",
        "2",
    ]));
    assert!(
        out.contains("5 trajectories") && out.contains("mine.csv"),
        "{out}"
    );
    // Both terminal tables say what they hold (issue 21).
    assert!(
        out.contains("success rate by episode") && out.contains("curve \\ episode"),
        "{out}"
    );
    assert!(
        out.contains("mean planning time per episode, in seconds"),
        "{out}"
    );
    let csv = std::fs::read_to_string(out_dir.join("mine.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let count = |curve: &str| rows.iter().filter(|r| r[0] == curve).count();
    assert_eq!(
        (count("go-2d-vfsm"), count("go-2d-ml"), count("via-from-go")),
        (2 * 3, 3, 2 * 2),
        "{csv}"
    );
    for r in &rows {
        let folder = if r[0] == "via-from-go" {
            "go-via"
        } else {
            "go"
        };
        assert!(
            r[6].contains(&format!("layouts/{folder}/l")),
            "a scenario not from the folder: {r:?}"
        );
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("mine.json")).unwrap()).unwrap();
    assert_eq!(json["experiment"], "mine");
    assert_eq!(json["settings"]["seed"], 7);
    assert_eq!(json["records"].as_array().unwrap().len(), 13);
    // The curve records the scenarios it ran, text and all.
    assert_eq!(
        json["curves"][0]["scenarios"]["files"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert_eq!(
        &std::fs::read(out_dir.join("mine.png")).unwrap()[1..4],
        b"PNG"
    );
    assert!(std::fs::read_to_string(out_dir.join("mine.svg"))
        .unwrap()
        .contains("go-via (2D)"));
    assert!(std::fs::read_to_string(out_dir.join("planning-time.md"))
        .unwrap()
        .contains("| via-from-go |"));
    let points = std::fs::read_to_string(out_dir.join("mine-curves.csv")).unwrap();
    assert!(points.contains("success_ci95_low"), "{points}");

    // Figure 2's own file runs the same way as `experiment figure2`.
    let figure = ok(enact(&[
        "experiment",
        s(&common::repo().join("experiments/figure2.toml")),
        "--curves",
        "go-3d-vfsm",
        "--trajectories",
        "1",
        "--episodes",
        "2",
        "--out",
        s(&dir.path().join("f")),
    ]));
    let short = ok(small_figure2("go-3d-vfsm", &dir.path().join("g"), &[]));
    assert!(figure.contains("figure2.csv") && short.contains("figure2.csv"));
    let first = |d: &str| -> Vec<String> {
        std::fs::read_to_string(dir.path().join(d).join("figure2.csv"))
            .unwrap()
            .lines()
            .take(3)
            .map(|l| l.split(',').take(10).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(first("f"), first("g"));

    // Bad files are named, with the curve and what is allowed.
    let bad = dir.path().join("bad.toml");
    for (text, expected) in [
        (
            "[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"svm\"\n",
            "curve 1 (go): unknown method `svm`",
        ),
        (
            "[[curve]]\nverb = \"go-via\"\nworld = \"2d\"\nmethod = \"vfsm\"\ntaught = \"go\"\n",
            "needs the `definition`",
        ),
        (
            "trajectories = 0\n[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\n",
            "trajectories = 0: it must be between 1 and",
        ),
        (
            "[[curve]]\nverb = \"go\"\nworld = \"3d\"\nmethod = \"vfsm\"\nscenarios = \"layouts/go\"\n",
            "a scenario of the 2d world, not the 3d world",
        ),
        (
            "[[curve]]\nverb = \"go\"\nworld = \"2d\"\nmethod = \"vfsm\"\nscenario = \"x\"\n",
            "unknown field `scenario`",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let o = enact(&["experiment", s(&bad), "--out", s(&dir.path().join("b"))]);
        let e = common::stderr(&o);
        assert!(!o.status.success() && e.contains("bad.toml") && e.contains(expected), "{e}");
    }
    assert!(
        !dir.path().join("b").exists(),
        "a refused file wrote outputs"
    );
}
