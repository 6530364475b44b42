//! End-to-end tests of `enact verb`, `enact recognize` and `enact demo`: the real binary on real
//! files.

mod common;
use common::{repo, stderr, stdout};

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn enact(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_enact"))
        .args(args)
        .current_dir(cwd)
        .env_remove("RUST_LOG")
        .output()
        .expect("the enact binary runs")
}

fn last_line(o: &Output) -> String {
    stdout(o).lines().last().unwrap_or_default().to_string()
}

/// A scratch folder with the shipped `go` traces in it.
fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    fs::copy(
        repo().join("worlds/traces/go.jsonl"),
        dir.path().join("go.jsonl"),
    )
    .unwrap();
    dir
}

fn write_trace(dir: &Path, name: &str, states: &[&[&str]]) {
    let json = serde_json::json!({ "states": states });
    fs::write(dir.join(name), json.to_string()).unwrap();
}

fn learn_go(dir: &Path) {
    let o = enact(
        &[
            "verb",
            "learn",
            "go.jsonl",
            "--signature",
            "go(Robot,Target)",
            "-o",
            "go.json",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("2 positive and 1 negative core path(s)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn learn_show_and_check() {
    let dir = workspace();
    let d = dir.path();
    learn_go(d);

    let show = enact(&["verb", "show", "go.json"], d);
    assert!(show.status.success());
    let text = stdout(&show);
    assert!(text.contains("verb go(Robot,Target)"));
    assert!(text.contains("positive core paths (2):"));
    assert!(text.contains("accepting"));

    let dot = enact(&["verb", "show", "go.json", "--dot"], d);
    let dot = stdout(&dot);
    assert!(dot.starts_with("digraph \"go(Robot,Target)\""));
    assert!(dot.contains("shape=diamond") && dot.contains("doubleoctagon"));
    assert!(dot.contains("Collision(Robot,Target)"));

    let approach = ["InFrontOf(Robot,Target)", "DistanceDecreased(Robot,Target)"];
    let arrive = ["Collision(Robot,Target)", "DistanceConstant(Robot,Target)"];
    let leave = ["Collision(Robot,Target)", "DistanceIncreased(Robot,Target)"];
    let aside = ["LeftOf(Robot,Target)", "DistanceConstant(Robot,Target)"];
    write_trace(d, "ok.json", &[&aside, &approach, &approach, &arrive]);
    write_trace(d, "left.json", &[&approach, &arrive, &leave]);
    write_trace(d, "half.json", &[&aside, &approach]);
    for (file, want) in [
        ("ok.json", "success"),
        ("left.json", "violation"),
        ("half.json", "incomplete"),
    ] {
        let o = enact(&["verb", "check", "go.json", file], d);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(last_line(&o), want, "{file}");
    }

    let o = enact(&["verb", "check", "go.json", "ok.json", "--json"], d);
    let report: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(report["outcome"], "success");
    let steps = report["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 4);
    let phis: Vec<_> = steps.iter().map(|s| s["heuristic"].as_u64()).collect();
    assert_eq!(phis, vec![Some(2), Some(1), Some(1), Some(0)]);
    assert!(steps[1]["active"].as_array().unwrap().len() >= 2);
}

#[test]
fn learning_continues_from_a_saved_model() {
    let dir = workspace();
    let d = dir.path();
    learn_go(d);
    fs::write(
        d.join("more.jsonl"),
        r#"{"label": "success", "states": [["Behind(Robot,Target)"], ["Collision(Robot,Target)"]]}"#,
    )
    .unwrap();
    let o = enact(
        &[
            "verb",
            "learn",
            "more.jsonl",
            "--from",
            "go.json",
            "-o",
            "go2.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("3 positive"), "{}", stdout(&o));
}

#[test]
fn compose_go_via_and_check() {
    let dir = workspace();
    let d = dir.path();
    learn_go(d);
    let o = enact(
        &[
            "verb",
            "compose",
            "go-via(R,W,T) = go(R,W) then go(R,T)",
            "--with",
            "go.json",
            "-o",
            "go-via.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let show = stdout(&enact(&["verb", "show", "go-via.json"], d));
    assert!(
        show.contains("defined as go-via(R,W,T) = go(R,W) then go(R,T)"),
        "{show}"
    );
    assert!(show.contains("stage (entry)"), "{show}");

    let at_w = [
        "Collision(R,W)",
        "DistanceConstant(R,W)",
        "InFrontOf(R,T)",
        "DistanceDecreased(R,T)",
    ];
    write_trace(
        d,
        "via.json",
        &[
            &["InFrontOf(R,W)", "DistanceDecreased(R,W)"],
            &at_w,
            &[
                "Collision(R,W)",
                "DistanceIncreased(R,W)",
                "InFrontOf(R,T)",
                "DistanceDecreased(R,T)",
            ],
            &["Collision(R,T)", "DistanceConstant(R,T)"],
        ],
    );
    write_trace(
        d,
        "direct.json",
        &[
            &["InFrontOf(R,T)", "DistanceDecreased(R,T)"],
            &["Collision(R,T)", "DistanceConstant(R,T)"],
        ],
    );
    assert_eq!(
        last_line(&enact(&["verb", "check", "go-via.json", "via.json"], d)),
        "success"
    );
    assert_eq!(
        last_line(&enact(&["verb", "check", "go-via.json", "direct.json"], d)),
        "incomplete"
    );

    // `or` and `while` compose too, and a composed verb composes again.
    let o = enact(
        &[
            "verb",
            "compose",
            "either(R,A,B) = go(R,A) or go(R,B)",
            "--with",
            "go.json",
            "-o",
            "either.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = enact(
        &[
            "verb",
            "compose",
            "tour(R,A,B,C) = go-via(R,A,B) then go(R,C) while go(R,A)",
            "--with",
            "go.json",
            "--with",
            "go-via.json",
            "-o",
            "tour.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn recognize_names_verbs_bindings_and_steps() {
    let dir = workspace();
    let d = dir.path();
    learn_go(d);
    fs::create_dir(d.join("models")).unwrap();
    let o = enact(
        &[
            "verb",
            "compose",
            "go-via(R,W,T) = go(R,W) then go(R,T)",
            "--with",
            "go.json",
            "-o",
            "models/go-via.json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    fs::copy(d.join("go.json"), d.join("models/go.json")).unwrap();
    let journey = repo().join("worlds/traces/visit-place1-then-place2.json");
    let journey = journey.to_str().unwrap();
    let o = enact(&["recognize", "--models", "models", journey], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<String> = stdout(&o)
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect();
    assert_eq!(
        lines,
        vec![
            "go success step 7 Robot=robot,Target=place2",
            "go-via success step 7 R=robot,W=place1,T=place2"
        ]
    );
    let o = enact(&["recognize", "--models", "models", journey, "--all"], d);
    assert!(
        stdout(&o).contains("violation  step 4    Robot=robot,Target=place1"),
        "{}",
        stdout(&o)
    );
    let o = enact(
        &[
            "recognize",
            "--models",
            "models",
            journey,
            "--bind",
            "Robot=robot,Target=place1",
        ],
        d,
    );
    assert!(!o.status.success(), "go-via has no role Robot");
    assert!(
        stderr(&o).contains("unknown role `Robot`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn demo_teaches_composes_and_recognises() {
    let out = tempfile::tempdir().unwrap();
    let o = enact(&["demo", "--out", out.path().to_str().unwrap()], &repo());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("new core path, replaces 2 that contain it"),
        "{text}"
    );
    assert!(
        text.contains("go-via       success    step 7    R=robot,W=place1,T=place2"),
        "{text}"
    );
    assert!(
        text.contains("go-via       incomplete under every binding"),
        "{text}"
    );
    assert!(
        text.contains("== Carrying out the learned go in worlds/scenarios/2d/go/06.toml"),
        "{text}"
    );
    assert!(text.contains("  success in "), "{text}");
    for f in ["go.json", "go-via.json", "go.dot", "go-via.dot"] {
        assert!(out.path().join(f).exists(), "{f}");
    }
    assert!(
        text.contains("A state's distance to acceptance is"),
        "{text}"
    );

    // The demo's last hint is a command that works as written (issue 21), and draws the machine
    // without Graphviz: run in a folder of its own, with no `dot` on the PATH.
    let hint = last_line(&o);
    let command = hint
        .split('`')
        .nth(1)
        .unwrap_or_else(|| panic!("no command in {hint:?}"));
    let words: Vec<&str> = command.split_whitespace().collect();
    assert_eq!(words[..3], ["enact", "verb", "show"], "{hint}");
    let drawn = Command::new(common::bin())
        .args(&words[1..])
        .current_dir(out.path())
        .env("PATH", "")
        .output()
        .unwrap();
    assert!(drawn.status.success(), "{hint}: {}", stderr(&drawn));
    let svg = fs::read_to_string(out.path().join("go.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("</svg>"), "{svg}");
    assert!(
        svg.contains("DistanceDecreased"),
        "the edges' labels are drawn"
    );
}

fn fails_with(o: &Output, needle: &str) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "exit status; stderr: {}",
        stderr(o)
    );
    assert!(
        stderr(o).contains(needle),
        "expected `{needle}` in: {}",
        stderr(o)
    );
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

#[test]
fn malformed_input_names_file_and_line_and_exits_2() {
    let dir = workspace();
    let d = dir.path();
    learn_go(d);
    let saved = fs::read_to_string(d.join("go.json")).unwrap();
    let good = r#"{"label": "success", "states": [["At(Robot,Target)"]]}"#;
    let cases = [
        (
            "bad-json.jsonl",
            format!("{good}\n\n{{\"label\": \"success\", \"states\": [[\"At(Robot\"]\n"),
            "bad-json.jsonl:3",
        ),
        (
            "bad-role.jsonl",
            format!(
                "{good}\n{}\n",
                r#"{"label": "success", "states": [["At(Robot,Ghost)"]]}"#
            ),
            "bad-role.jsonl:2: unknown role `Ghost`",
        ),
        (
            "bad-arity.jsonl",
            format!(
                "{good}\n{}\n",
                r#"{"label": "violation", "states": [["At(Robot)"]]}"#
            ),
            "bad-arity.jsonl:2: predicate `At` takes 2",
        ),
        (
            "bad-label.jsonl",
            format!("{}\n", r#"{"label": "great", "states": []}"#),
            "bad-label.jsonl:1",
        ),
        (
            "no-label.jsonl",
            format!("{}\n", r#"{"states": [["At(Robot,Target)"]]}"#),
            "no-label.jsonl:1: a trace for learning needs a \"label\"",
        ),
        (
            "bad-atom.jsonl",
            format!(
                "{}\n",
                r#"{"label": "success", "states": [["At(Robot,,)"]]}"#
            ),
            "bad-atom.jsonl:1: cannot parse",
        ),
    ];
    let mut cases: Vec<(&str, Vec<u8>, &str)> = cases
        .into_iter()
        .map(|(name, text, needle)| (name, text.into_bytes(), needle))
        .collect();
    // Not UTF-8 on line 2 (a Latin-1 `é` in a role name); no trace at all.
    let mut latin1 =
        format!("{good}\n{{\"label\": \"success\", \"states\": [[\"At(Robot,Caf").into_bytes();
    latin1.extend([0xE9]);
    latin1.extend(b")\"]]}\n");
    cases.push((
        "bad-utf8.jsonl",
        latin1,
        "bad-utf8.jsonl:2:47: not valid UTF-8 (byte 0xe9)",
    ));
    cases.push((
        "empty.jsonl",
        Vec::new(),
        "empty.jsonl: no trace in the file",
    ));
    cases.push((
        "comments.jsonl",
        b"# recorded on the 3rd\n\n   \n# nothing else\n".to_vec(),
        "comments.jsonl: no trace in the file",
    ));
    for (name, text, needle) in cases {
        fs::write(d.join(name), text).unwrap();
        let o = enact(
            &["verb", "learn", name, "--from", "go.json", "-o", "go.json"],
            d,
        );
        fails_with(&o, needle);
        // The model saved before is untouched.
        assert_eq!(
            fs::read_to_string(d.join("go.json")).unwrap(),
            saved,
            "{name}"
        );
    }

    // A model of another format version, a JSON file that is not a model, a file that is not JSON.
    let v99 = saved.replacen("\"version\": 1", "\"version\": 99", 1);
    fs::write(d.join("v99.json"), v99).unwrap();
    write_trace(d, "t.json", &[&["At(Robot,Target)"]]);
    for engine in ["wasm", "native"] {
        let o = enact(
            &["verb", "check", "v99.json", "t.json", "--engine", engine],
            d,
        );
        fails_with(&o, "v99.json: ");
        fails_with(
            &o,
            "verb model format version 99 is not supported (this release reads version 1)",
        );
    }
    fails_with(
        &enact(&["verb", "show", "t.json"], d),
        "t.json: malformed verb model JSON: not a verb model",
    );
    fs::write(d.join("junk.json"), "not json at all").unwrap();
    fails_with(
        &enact(&["verb", "show", "junk.json"], d),
        "junk.json: malformed verb model JSON",
    );
    fails_with(
        &enact(&["verb", "check", "go.json", "junk.json"], d),
        "junk.json:1",
    );
    fails_with(
        &enact(&["verb", "check", "go.json", "missing.json"], d),
        "cannot read missing.json",
    );

    // A trace with an unknown role, bad definitions.
    write_trace(d, "ghost.json", &[&["At(Robot,Ghost)"]]);
    fails_with(
        &enact(&["verb", "check", "go.json", "ghost.json"], d),
        "ghost.json: step 1: unknown role `Ghost`",
    );
    fails_with(
        &enact(
            &[
                "verb",
                "compose",
                "v(R,T) = go(R,T,T)",
                "--with",
                "go.json",
                "-o",
                "v.json",
            ],
            d,
        ),
        "`go` takes 2 role(s)",
    );
    fails_with(
        &enact(
            &[
                "verb",
                "compose",
                "v(R,T) = go(R,X)",
                "--with",
                "go.json",
                "-o",
                "v.json",
            ],
            d,
        ),
        "`X` is not a role of v(R,T)",
    );
    fails_with(
        &enact(
            &[
                "verb",
                "compose",
                "v(R,T) = fly(R,T)",
                "--with",
                "go.json",
                "-o",
                "v.json",
            ],
            d,
        ),
        "uses verb `fly`",
    );
    fails_with(
        &enact(
            &[
                "verb",
                "compose",
                "v(R,T) go(R,T)",
                "--with",
                "go.json",
                "-o",
                "v.json",
            ],
            d,
        ),
        "cannot parse",
    );
    assert!(!d.join("v.json").exists());
}

#[test]
fn the_plugin_and_the_native_engine_learn_the_same_model() {
    let dir = workspace();
    let d = dir.path();
    for engine in ["wasm", "native"] {
        let out = format!("go-{engine}.json");
        let o = enact(
            &[
                "verb",
                "learn",
                "go.jsonl",
                "--signature",
                "go(Robot,Target)",
                "-o",
                &out,
                "--engine",
                engine,
            ],
            d,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let o = enact(
            &[
                "verb",
                "compose",
                "go-via(R,W,T) = go(R,W) then go(R,T)",
                "--with",
                &out,
                "-o",
                &format!("via-{engine}.json"),
                "--engine",
                engine,
            ],
            d,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for name in ["go", "via"] {
        let wasm = fs::read_to_string(d.join(format!("{name}-wasm.json"))).unwrap();
        let native = fs::read_to_string(d.join(format!("{name}-native.json"))).unwrap();
        assert_eq!(wasm, native, "{name}: the saved forms differ");
    }
    let journey = repo().join("worlds/traces/visit-place1-then-place2.json");
    fs::create_dir(d.join("models")).unwrap();
    fs::copy(d.join("go-wasm.json"), d.join("models/go.json")).unwrap();
    let outputs: Vec<String> = ["wasm", "native"]
        .iter()
        .map(|e| {
            stdout(&enact(
                &[
                    "recognize",
                    "--models",
                    "models",
                    journey.to_str().unwrap(),
                    "--all",
                    "--engine",
                    e,
                ],
                d,
            ))
        })
        .collect();
    assert_eq!(outputs[0], outputs[1]);
    assert!(
        outputs[0].contains("go           violation  step 4"),
        "{}",
        outputs[0]
    );
}

#[test]
fn a_users_own_learner_component_is_used_and_a_wrong_one_refused() {
    let dir = workspace();
    let d = dir.path();
    let own = enact_builtin_plugins::component_path("enact_verb_learner");
    let o = enact(
        &[
            "verb",
            "learn",
            "go.jsonl",
            "--signature",
            "go(Robot,Target)",
            "-o",
            "go.json",
            "--learner-plugin",
            own.to_str().unwrap(),
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let wrong = enact_builtin_plugins::component_path("near_extractor");
    let o = enact(
        &[
            "verb",
            "learn",
            "go.jsonl",
            "--signature",
            "go(Robot,Target)",
            "-o",
            "go2.json",
            "--learner-plugin",
            wrong.to_str().unwrap(),
        ],
        d,
    );
    fails_with(&o, "plugin `near_extractor.wasm` is not a verb-learner plugin: no exported instance named `enact:plugin/verb-learner@0.2.0`");
    assert!(!d.join("go2.json").exists());
}

#[test]
fn plugins_list_and_check() {
    let dir = workspace();
    let d = dir.path();
    let o = enact(&["plugins", "list"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let list = stdout(&o);
    assert!(
        list.lines().any(|l| l.starts_with("vfsm-learner")
            && l.contains("verb-learner")
            && l.contains("enact:plugin@0.2.0")),
        "{list}"
    );

    let near = enact_builtin_plugins::component_path("near_extractor");
    let o = enact(
        &[
            "plugins",
            "check",
            near.to_str().unwrap(),
            "--config",
            "threshold=0.7",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("a fluent-extractor plugin"),
        "{}",
        stdout(&o)
    );
    assert!(
        stdout(&o).contains("Near(robot,block), Near(block,robot)"),
        "{}",
        stdout(&o)
    );

    let wrong = enact_builtin_plugins::component_path("wrong_interface");
    let o = enact(&["plugins", "check", wrong.to_str().unwrap()], d);
    fails_with(&o, "implements no plugin kind");
    fails_with(
        &o,
        "instance export `enact:plugin/fluent-extractor@0.2.0` does not have export `init`",
    );

    fs::write(d.join("notes.wasm"), "hello").unwrap();
    fails_with(
        &enact(&["plugins", "check", "notes.wasm"], d),
        "plugin `notes.wasm` is not a WebAssembly file",
    );
    let o = enact(
        &[
            "plugins",
            "check",
            near.to_str().unwrap(),
            "--config",
            "threshold=zero",
        ],
        d,
    );
    fails_with(&o, "setting `threshold` = `zero`");
}

/// `verb learn --learner signature` gives the same bytes in the verb-learner component as
/// natively, and the model says how it learns.
#[test]
fn the_signature_learner_gives_identical_models_natively_and_in_its_component() {
    let d = workspace();
    let traces = repo().join("worlds/traces/go.jsonl");
    let learn = |out: &str, engine: &str| {
        let o = enact(
            &[
                "verb",
                "learn",
                traces.to_str().unwrap(),
                "--signature",
                "go(Robot,Target)",
                "--learner",
                "signature",
                "--engine",
                engine,
                "-o",
                out,
            ],
            d.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        fs::read(d.path().join(out)).unwrap()
    };
    let native = learn("native.json", "native");
    let wasm = learn("wasm.json", "wasm");
    assert_eq!(native, wasm);
    let model: serde_json::Value = serde_json::from_slice(&native).unwrap();
    assert_eq!(model["learner"]["kind"], "signature");
    assert_eq!(model["learner"]["threshold"], 0.8);
    let bad = enact(
        &[
            "verb",
            "learn",
            "x.jsonl",
            "--signature",
            "go(R,T)",
            "--learner",
            "cave",
            "-o",
            "x.json",
        ],
        d.path(),
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("unknown learner `cave`"),
        "{}",
        stderr(&bad)
    );
}
