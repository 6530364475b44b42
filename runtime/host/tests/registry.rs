//! The registry of built-in components: what a process that registered none is told, and what
//! one that did finds.

use enact_host::{HostError, Runtime};

#[test]
fn built_in_components_load_by_name_once_registered() {
    let runtime = Runtime::with_cache(None).expect("runtime");
    // Nothing registered yet in this test process: the error says what to do.
    let err = runtime.load_registered("worlds").err().expect("refused");
    assert!(
        matches!(err, HostError::NoBuiltins(ref name) if name == "worlds"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("enact_builtin_plugins::register()"),
        "{err}"
    );

    enact_builtin_plugins::register();
    assert_eq!(
        enact_host::builtin::registered().len(),
        enact_builtin_plugins::BUILTIN.len()
    );
    let loaded = runtime.load_registered("worlds").expect("worlds");
    assert!(loaded
        .kinds()
        .iter()
        .any(|k| k.to_string() == "world-model"));
    let err = runtime
        .load_registered("no-such-plugin")
        .err()
        .expect("refused");
    assert!(
        matches!(err, HostError::UnknownBuiltin(ref name) if name == "no-such-plugin"),
        "{err}"
    );
    assert!(err.to_string().contains("enact plugins list"), "{err}");
}
