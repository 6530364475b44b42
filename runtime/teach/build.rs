//! Embeds the built-in scenario sets (`worlds/scenarios/<world>/<verb>/*.toml`), so the teacher
//! and the experiments run from any directory.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    // The folder as cargo names it when the script runs, not when it was compiled: clones that
    // share a target folder share this script's binary (cargo's unit hashes leave the workspace
    // path out), and a compile-time path would read another clone's scenarios, or none once
    // that clone is gone.
    let manifest_dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&manifest_dir).join("../../worlds/scenarios");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut entries = Vec::new();
    for world in ["2d", "3d"] {
        // A missing world folder fails the build: an empty built-in set would only show at run
        // time, as "no built-in scenario set".
        let folder = root.join(world);
        let verbs = std::fs::read_dir(&folder)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", folder.display()));
        for verb in verbs.flatten() {
            println!("cargo:rerun-if-changed={}", verb.path().display());
            let Ok(files) = std::fs::read_dir(verb.path()) else {
                continue;
            };
            for file in files.flatten() {
                let path = file.path();
                if path.extension().is_some_and(|e| e == "toml") {
                    entries.push((
                        world.to_string(),
                        verb.file_name().to_string_lossy().into_owned(),
                        path.file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default(),
                        path,
                    ));
                }
            }
        }
    }
    entries.sort();
    let mut out = String::from("/// (world, verb, name, text) of every built-in scenario, sorted.\npub const BUILTIN: &[(&str, &str, &str, &str)] = &[\n");
    for (world, verb, name, path) in entries {
        let _ = writeln!(
            out,
            "    ({world:?}, {verb:?}, {name:?}, include_str!({:?})),",
            path.display().to_string()
        );
    }
    out.push_str("];\n");
    let dest =
        Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("scenarios.rs");
    std::fs::write(dest, out).expect("OUT_DIR is writable");
}
