//! Builds the plugin workspace (`plugins/`) for `wasm32-wasip2` as part of the ordinary
//! `cargo build` / `cargo test`, the way wasmtime builds its own test programs: a nested cargo
//! with its own target folder (so it never waits on the outer build's lock), then the
//! components are copied into `OUT_DIR` for `include_bytes!`.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Components built from `plugins/`: (file stem, shipped in the binary).
const COMPONENTS: [(&str, bool); 10] = [
    ("enact_ml_learner", true),
    ("enact_irl_learner", true),
    ("enact_astar_planner", true),
    ("enact_uct_planner", true),
    ("enact_verb_learner", true),
    ("enact_worlds_component", true),
    ("enact_spatial_fluents", true),
    ("near_extractor", false),
    ("misbehaving_extractor", false),
    ("wrong_interface", false),
];

fn main() {
    let here =
        PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let repo = here.join("../..");
    let plugins = repo.join("plugins");
    for watched in [
        "plugins/Cargo.toml",
        "plugins/.cargo/config.toml",
        "plugins/Cargo.lock",
        "plugins/sdk",
        "plugins/verb-learner",
        "plugins/examples",
        "plugins/fixtures",
        "plugins/spatial-fluents",
        "plugins/planners",
        "plugins/baselines",
        "runtime/baselines/src",
        "runtime/baselines/Cargo.toml",
        "runtime/planning/src",
        "runtime/planning/Cargo.toml",
        "worlds/model/src",
        "worlds/model/Cargo.toml",
        "worlds/component",
        "wit",
        "runtime/vfsm/src",
        "runtime/vfsm/Cargo.toml",
    ] {
        println!("cargo:rerun-if-changed={}", repo.join(watched).display());
    }

    let outer_target = env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo.join("target"));
    let wasm_target = outer_target.join("wasm-plugins");
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--release",
        "--target",
        "wasm32-wasip2",
        "--manifest-path",
    ])
    .arg(plugins.join("Cargo.toml"))
    .arg("--target-dir")
    .arg(&wasm_target)
    // Cargo reads configuration from the working folder up: `plugins/.cargo/config.toml` holds
    // the components' compiler flags.
    .current_dir(&plugins);
    // The outer build's settings are for the host, not for wasm.
    for var in [
        "CARGO_ENCODED_RUSTFLAGS",
        "RUSTFLAGS",
        "CARGO_BUILD_RUSTFLAGS",
        "CARGO_TARGET_DIR",
        "CARGO_BUILD_TARGET",
        "CARGO_MAKEFLAGS",
        "MAKEFLAGS",
        "MFLAGS",
        "RUSTC_WORKSPACE_WRAPPER",
        "CARGO_LLVM_COV",
        "LLVM_PROFILE_FILE",
    ] {
        cmd.env_remove(var);
    }
    let status = cmd
        .status()
        .unwrap_or_else(|e| panic!("cannot run cargo to build the plugins: {e}"));
    if !status.success() {
        panic!(
            "building the plugin components in {} failed (see above). The wasm32-wasip2 target \
             comes with the pinned toolchain: run `rustup toolchain install` at the repository root.",
            plugins.display()
        );
    }

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let built = wasm_target.join("wasm32-wasip2/release");
    let mut generated = String::new();
    for (stem, _) in COMPONENTS {
        let from = built.join(format!("{stem}.wasm"));
        let to = out.join(format!("{stem}.wasm"));
        copy(&from, &to);
        generated.push_str(&format!(
            "/// The `{stem}` component, as built.\npub const {}: &[u8] = include_bytes!({:?});\n",
            stem.to_uppercase(),
            to.display().to_string()
        ));
    }
    generated.push_str(&format!(
        "/// Folder holding every built component as a file (examples and test fixtures included).\npub const COMPONENT_DIR: &str = {:?};\n",
        out.display().to_string()
    ));
    std::fs::write(out.join("components.rs"), generated).expect("write components.rs");
}

fn copy(from: &Path, to: &Path) {
    std::fs::copy(from, to)
        .unwrap_or_else(|e| panic!("cannot copy {} to {}: {e}", from.display(), to.display()));
}
