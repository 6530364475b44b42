//! Fault tests of issue 18 through the real command line: what a hostile plugin says reaches the
//! terminal escaped. (The deadline faults are in `cli_cosim.rs`; the sandbox's own in
//! `runtime/host/tests/sandbox.rs`.)

mod common;
use common::bin;
use std::process::Command;

fn check_with_fault(fault: &str) -> std::process::Output {
    let fixture = enact_builtin_plugins::component_path("misbehaving_extractor");
    Command::new(bin())
        .args(["plugins", "check"])
        .arg(&fixture)
        .args(["--config", &format!("fault={fault}")])
        .output()
        .unwrap()
}

fn assert_no_escapes(text: &str) {
    for c in ['\x1b', '\x07', '\r'] {
        assert!(
            !text.contains(c),
            "a raw {c:?} reached the terminal: {text:?}"
        );
    }
}

#[test]
fn a_plugins_error_message_reaches_the_terminal_escaped() {
    let o = check_with_fault("escape");
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_no_escapes(&stderr);
    // Shown, so the user sees what the plugin tried.
    assert!(
        stderr.contains("\\u{1b}[2K\\u{d}all checks passed\\u{1b}]0;pwned\\u{7}"),
        "{stderr}"
    );
    assert!(stderr.contains("misbehaving_extractor"), "{stderr}");
}

#[test]
fn the_names_a_plugin_declares_reach_the_terminal_escaped() {
    let o = check_with_fault("escape-name");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_no_escapes(&stdout);
    assert!(stdout.contains("\\u{1b}]52;c;ZXZpbA=="), "{stdout}");
}

#[test]
fn plugins_check_refuses_a_huge_result_instead_of_listing_it() {
    let o = check_with_fault("huge");
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("but declared 1 fluents"), "{stderr}");
    // One line of error, not millions of names.
    assert!(o.stdout.len() + o.stderr.len() < 4096);
}

/// A plugin that sleeps an hour, in a call or in `init`, does not hold `plugins check`: without
/// the clock grant time is frozen and the sleep ends at once (issue 18, item 2).
#[test]
fn plugins_check_is_not_held_by_a_sleeping_plugin() {
    let fixture = enact_builtin_plugins::component_path("misbehaving_extractor");
    for fault in ["sleep", "sleep-init"] {
        let config = format!("fault={fault}");
        let o = run_bounded(&[
            "plugins",
            "check",
            fixture.to_str().unwrap(),
            "--config",
            &config,
        ]);
        assert!(
            o.status.success(),
            "{fault}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// Runs the binary with `args`, failing the test rather than hanging if it has not ended after
/// a minute.
fn run_bounded(args: &[&str]) -> std::process::Output {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let until = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > until {
            let _ = child.kill();
            panic!("{args:?} still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// `/dev/zero`, a FIFO or a folder given where a file is read is refused at once, and a file
/// that is not a component is not quoted (issue 18, item 10).
#[test]
fn devices_pipes_and_private_files_are_refused_without_being_read_or_shown() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.wasm");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let fifo = fifo.to_str().unwrap();
    for args in [
        vec!["plugins", "check", "/dev/zero"],
        vec!["plugins", "check", fifo],
        vec!["scenario", "show", fifo],
        vec!["scenario", "show", "/dev/zero"],
        vec!["run", fifo],
        vec!["experiment", fifo],
    ] {
        let o = run_bounded(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr.contains("not a regular file"), "{args:?}: {stderr}");
    }
    let secret = dir.path().join("secret.wasm");
    std::fs::write(&secret, "root:x:0:0:hunter2\n").unwrap();
    let o = run_bounded(&["plugins", "check", secret.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("wasm magic number"), "{stderr}");
    assert!(
        !stderr.contains("hunter2") && !stderr.contains("root:x"),
        "{stderr}"
    );
}

/// A reader that goes away (`enact … | head`) ends the command quietly with SIGPIPE's status,
/// not a panic; the process ignores SIGPIPE itself, so a socket closed under a co-simulation
/// (rustls writes TLS alerts with `writev`, which raises it) cannot kill a coordinator.
#[test]
fn a_closed_output_ends_the_command_quietly() {
    let mut child = Command::new(bin())
        .args(["plugins", "list"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader is gone before the command writes anything.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(141), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
