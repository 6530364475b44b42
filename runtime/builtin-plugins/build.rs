//! Builds the plugin workspace (`plugins/`) for `wasm32-wasip2` as part of the ordinary
//! `cargo build` / `cargo test`, the way wasmtime builds its own test programs: a nested cargo
//! with its own target folder (so it never waits on the outer build's lock), then the
//! components are copied into `OUT_DIR` for `include_bytes!`.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One row of `components.toml`.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Component {
    stem: String,
    #[serde(default)]
    builtin: Option<String>,
    #[serde(default)]
    description: Option<String>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    component: Vec<Component>,
}

/// Every folder the plugins workspace builds from: its members and, recursively, their path
/// dependencies (so editing `runtime/vfsm` or `worlds/model` rebuilds the components), read from
/// the manifests rather than listed by hand.
fn source_folders(plugins: &Path) -> Vec<PathBuf> {
    let read = |dir: &Path| -> toml::Table {
        let manifest = dir.join("Cargo.toml");
        let text = std::fs::read_to_string(&manifest)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", manifest.display()));
        text.parse()
            .unwrap_or_else(|e| panic!("{}: {e}", manifest.display()))
    };
    let paths_in = |dir: &Path, table: &toml::Table| -> Vec<PathBuf> {
        let mut out = Vec::new();
        let mut tables: Vec<&toml::Table> = Vec::new();
        for key in ["dependencies", "build-dependencies", "dev-dependencies"] {
            if let Some(t) = table.get(key).and_then(|v| v.as_table()) {
                tables.push(t);
            }
        }
        if let Some(t) = table
            .get("workspace")
            .and_then(|w| w.get("dependencies"))
            .and_then(|v| v.as_table())
        {
            tables.push(t);
        }
        for t in tables {
            for dep in t.values() {
                if let Some(p) = dep.get("path").and_then(|p| p.as_str()) {
                    out.push(dir.join(p));
                }
            }
        }
        out
    };
    let root = read(plugins);
    let mut queue: Vec<PathBuf> = root
        .get("workspace")
        .and_then(|w| w.get("members"))
        .and_then(|m| m.as_array())
        .map(|members| {
            members
                .iter()
                .filter_map(|m| m.as_str())
                .map(|m| plugins.join(m))
                .collect()
        })
        .unwrap_or_default();
    queue.extend(paths_in(plugins, &root));
    let mut seen: Vec<PathBuf> = Vec::new();
    while let Some(dir) = queue.pop() {
        let dir = dir
            .canonicalize()
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        if seen.contains(&dir) {
            continue;
        }
        let table = read(&dir);
        queue.extend(paths_in(&dir, &table));
        seen.push(dir);
    }
    seen
}

fn main() {
    let here =
        PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let repo = here.join("../..");
    let plugins = repo.join("plugins");
    let table_path = here.join("components.toml");
    println!("cargo:rerun-if-changed={}", table_path.display());
    let table: Table = toml::from_str(
        &std::fs::read_to_string(&table_path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", table_path.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", table_path.display()));
    for watched in [
        "plugins/Cargo.toml",
        "plugins/Cargo.lock",
        "plugins/.cargo",
        "wit",
    ] {
        println!("cargo:rerun-if-changed={}", repo.join(watched).display());
    }
    for folder in source_folders(&plugins) {
        println!("cargo:rerun-if-changed={}", folder.display());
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
        // The components' lock file is part of the repository, as the host's is.
        "--locked",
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
    let mut builtin = String::from("/// The built-in plugins, as `components.toml` lists them.\npub static BUILTIN: &[Builtin] = &[\n");
    for c in &table.component {
        let from = built.join(format!("{}.wasm", c.stem));
        let to = out.join(format!("{}.wasm", c.stem));
        copy(&from, &to);
        let constant = c.stem.to_uppercase();
        generated.push_str(&format!(
            "/// The `{}` component, as built.\npub const {constant}: &[u8] = include_bytes!({:?});\n",
            c.stem,
            to.display().to_string()
        ));
        if let Some(name) = &c.builtin {
            let description = c.description.as_deref().unwrap_or_else(|| {
                panic!("components.toml: built-in `{name}` needs a description")
            });
            builtin.push_str(&format!(
                "    Builtin {{ name: {name:?}, description: {description:?}, wasm: {constant} }},\n"
            ));
        }
    }
    builtin.push_str("];\n");
    generated.push_str(&builtin);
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
