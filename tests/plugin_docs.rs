//! Follows `docs/plugins.md` literally: writes the files it shows, runs the commands it gives,
//! and compares the output with what it promises. So the page cannot drift from what works.

mod common;

use common::blocks;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

#[test]
fn docs_plugins_md_builds_checks_and_loads_the_example() {
    let repo = repo();
    let doc = fs::read_to_string(repo.join("docs/plugins.md")).unwrap();
    let blocks = blocks(&doc);

    // A stable folder, so a second run reuses the first one's build.
    let dir = repo.join("target/docs-plugin-walkthrough");
    fs::create_dir_all(dir.join("src")).unwrap();
    let mut files = 0;
    for (info, body) in &blocks {
        if let Some(name) = info
            .split_whitespace()
            .find_map(|w| w.strip_prefix("file="))
        {
            let body = body.replace("ENACT", repo.to_str().unwrap());
            fs::write(dir.join(name), body).unwrap();
            files += 1;
        }
    }
    assert_eq!(files, 2, "the page shows Cargo.toml and src/lib.rs");
    // The page shows the repository's example plugin, unchanged.
    assert_eq!(
        fs::read_to_string(dir.join("src/lib.rs")).unwrap(),
        fs::read_to_string(repo.join("plugins/examples/near-extractor/src/lib.rs")).unwrap()
    );

    let commands: Vec<&str> = blocks
        .iter()
        .filter(|(info, _)| info == "sh")
        .flat_map(|(_, body)| body.lines())
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    let expected_output = &blocks.iter().find(|(info, _)| info == "text").unwrap().1;

    let mut outputs = Vec::new();
    for line in commands {
        let words: Vec<&str> = line.split_whitespace().collect();
        let program = match words[0] {
            "cargo" => std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()),
            "enact" => env!("CARGO_BIN_EXE_enact").to_string(),
            other => panic!("the page runs an unexpected program `{other}`"),
        };
        let mut cmd = Command::new(program);
        cmd.args(&words[1..]).current_dir(&dir);
        for var in [
            "CARGO_TARGET_DIR",
            "RUSTFLAGS",
            "CARGO_ENCODED_RUSTFLAGS",
            "CARGO_BUILD_TARGET",
        ] {
            cmd.env_remove(var);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "`{line}` failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        outputs.push(String::from_utf8_lossy(&out.stdout).into_owned());
    }
    assert!(dir
        .join("target/wasm32-wasip2/release/near_extractor.wasm")
        .exists());
    assert_eq!(outputs[1].trim(), expected_output.trim());
}
