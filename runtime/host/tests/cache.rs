//! The compiled-component cache: a component is compiled once, later loads map it, and a
//! changed plugin, a cached form from another engine configuration or a damaged file are
//! compiled afresh (issue 20).

use enact_host::{DiskCache, Kind, Origin, Runtime};
use std::path::Path;

fn builtin(name: &str) -> &'static [u8] {
    enact_builtin_plugins::builtin(name)
        .unwrap_or_else(|| panic!("built-in `{name}` missing"))
        .wasm
}

fn cached_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A runtime of its own per load, as each command is a process of its own.
fn load(dir: &Path, bytes: &[u8]) -> Origin {
    let runtime = Runtime::with_cache(Some(DiskCache::at(dir.to_path_buf()))).unwrap();
    let loaded = runtime.load_bytes("verb-learner", bytes).unwrap();
    assert_eq!(loaded.kinds(), [Kind::VerbLearner]);
    loaded.origin()
}

/// The same component with a custom section appended: another plugin to the cache, the same
/// code to wasmtime.
fn changed(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let name = b"enact-test";
    out.push(0); // custom section
    out.push(u8::try_from(1 + name.len() + 1).unwrap());
    out.push(u8::try_from(name.len()).unwrap());
    out.extend_from_slice(name);
    out.push(1);
    out
}

#[test]
fn a_component_is_compiled_once_and_mapped_afterwards() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("components");
    let wasm = builtin("vfsm-learner");
    assert_eq!(load(&cache, wasm), Origin::Compiled);
    let files = cached_files(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    assert!(files[0].ends_with(".cwasm"), "{files:?}");
    assert_eq!(load(&cache, wasm), Origin::Cache);
    assert_eq!(cached_files(&cache), files);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&cache).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o700, "the cache folder is private");
    }
}

#[test]
fn a_changed_plugin_is_compiled_again() {
    let dir = tempfile::tempdir().unwrap();
    let wasm = builtin("vfsm-learner");
    assert_eq!(load(dir.path(), wasm), Origin::Compiled);
    let other = changed(wasm);
    assert_eq!(load(dir.path(), &other), Origin::Compiled);
    assert_eq!(cached_files(dir.path()).len(), 2);
    assert_eq!(load(dir.path(), &other), Origin::Cache);
}

#[test]
fn a_cached_form_from_another_engine_configuration_is_compiled_over() {
    let dir = tempfile::tempdir().unwrap();
    let cache = DiskCache::at(dir.path().to_path_buf());
    let wasm = builtin("vfsm-learner");
    let ours = Runtime::with_cache(None).unwrap();
    let path = cache.path_for(ours.engine(), wasm);

    // Another configuration has another name in the cache ...
    let mut config = wasmtime::Config::new();
    config.wasm_component_model(true); // no epoch interruption: no deadlines
    let foreign = wasmtime::Engine::new(&config).unwrap();
    assert_ne!(cache.path_for(&foreign, wasm), path);
    // ... and its machine code, put under our name, is refused by the engine and compiled over.
    std::fs::write(&path, foreign.precompile_component(wasm).unwrap()).unwrap();
    assert_eq!(load(dir.path(), wasm), Origin::Compiled);
    assert_eq!(load(dir.path(), wasm), Origin::Cache);

    // So is a damaged file.
    std::fs::write(&path, b"not machine code").unwrap();
    assert_eq!(load(dir.path(), wasm), Origin::Compiled);
    assert_eq!(load(dir.path(), wasm), Origin::Cache);
}

#[cfg(unix)]
#[test]
fn a_folder_others_may_write_is_not_used() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
    let wasm = builtin("vfsm-learner");
    assert_eq!(load(dir.path(), wasm), Origin::Compiled);
    assert!(cached_files(dir.path()).is_empty());
    assert_eq!(load(dir.path(), wasm), Origin::Compiled);
}
