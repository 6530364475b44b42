//! Fault tests: plugins that trap, loop, exhaust memory, export the wrong interface, or are not
//! wasm at all. Each fails with an error naming the plugin, and the host carries on.

use enact_builtin_plugins::component_path;
use enact_host::{
    DiskCache, FluentExtractor, Grants, HostError, Kind, ObjectDecl, Runtime, Sandbox,
    WorldVocabulary,
};
use std::time::Duration;

fn vocabulary() -> WorldVocabulary {
    WorldVocabulary {
        objects: vec![ObjectDecl {
            name: "robot".into(),
            class: "robot".into(),
        }],
        attributes: vec!["x".into(), "y".into()],
        actions: vec!["stop".into()],
    }
}

fn misbehaving(runtime: &Runtime, fault: &str, sandbox: Sandbox) -> FluentExtractor {
    let loaded = runtime
        .load_file(&component_path("misbehaving_extractor"))
        .unwrap();
    FluentExtractor::new(&loaded, sandbox, vec![("fault".into(), fault.into())]).unwrap()
}

#[test]
fn a_trap_is_reported_with_the_panic_and_the_next_call_works() {
    let runtime = Runtime::new().unwrap();
    let mut x = misbehaving(&runtime, "trap", Sandbox::default());
    x.declare(&vocabulary()).unwrap();
    match x.extract(None, &[0.0, 0.0]) {
        Err(HostError::Trap {
            plugin,
            call,
            message,
        }) => {
            assert_eq!(plugin, "misbehaving_extractor.wasm");
            assert_eq!(call, "extract");
            assert!(message.contains("deliberate trap"), "{message}");
        }
        other => panic!("expected a trap, got {other:?}"),
    }
    // The instance is replaced: the next call runs on a fresh one.
    assert_eq!(x.declare(&vocabulary()).unwrap().len(), 1);
}

#[test]
fn an_endless_loop_is_stopped_at_its_deadline() {
    let runtime = Runtime::new().unwrap();
    let sandbox = Sandbox {
        call_deadline: Duration::from_millis(300),
        ..Sandbox::default()
    };
    let mut x = misbehaving(&runtime, "loop", sandbox);
    x.declare(&vocabulary()).unwrap();
    let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, HostError::Deadline { plugin, limit, .. } if plugin == "misbehaving_extractor.wasm" && *limit == Duration::from_millis(300)),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("within its deadline of 300ms"),
        "{err}"
    );
    assert_eq!(x.declare(&vocabulary()).unwrap().len(), 1);
}

#[test]
fn a_users_copy_of_bytes_loaded_as_a_built_in_keeps_its_deadline() {
    // Built-in components are compiled without deadline checks; a plugin a user brings, even
    // the same bytes, must never be handed that code: not from the runtime's map, nor from the
    // disk cache in the next process.
    within(Duration::from_secs(120), || {
        let dir = tempfile::tempdir().unwrap();
        let cached = || Runtime::with_cache(Some(DiskCache::at(dir.path().to_path_buf()))).unwrap();
        let bytes = std::fs::read(component_path("misbehaving_extractor")).unwrap();
        let first = cached();
        first
            .load_builtin("misbehaving_extractor.wasm", &bytes)
            .unwrap();
        for runtime in [&first, &cached()] {
            let loaded = runtime
                .load_bytes("misbehaving_extractor.wasm", &bytes)
                .unwrap();
            let sandbox = Sandbox {
                call_deadline: Duration::from_millis(300),
                ..Sandbox::default()
            };
            let config = vec![("fault".into(), "loop".into())];
            let mut x = FluentExtractor::new(&loaded, sandbox, config).unwrap();
            x.declare(&vocabulary()).unwrap();
            let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
            assert!(matches!(err, HostError::Deadline { .. }), "{err:?}");
        }
    });
}

#[test]
fn a_built_in_component_keeps_its_memory_limit_and_its_traps() {
    // Only the deadline checks are left out of the built-ins' code: the limiter and trap
    // handling are the store's, the same on both engines.
    let runtime = Runtime::new().unwrap();
    let bytes = std::fs::read(component_path("misbehaving_extractor")).unwrap();
    let loaded = runtime
        .load_builtin("misbehaving_extractor.wasm", &bytes)
        .unwrap();
    let sandbox = Sandbox {
        memory_limit: 64 << 20,
        ..Sandbox::default()
    };
    let config = vec![("fault".into(), "hog".into())];
    let mut x = FluentExtractor::new(&loaded, sandbox, config).unwrap();
    x.declare(&vocabulary()).unwrap();
    let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, HostError::OutOfMemory { limit_mib: 64, .. }),
        "{err:?}"
    );
    let config = vec![("fault".into(), "trap".into())];
    let mut x = FluentExtractor::new(&loaded, Sandbox::default(), config).unwrap();
    x.declare(&vocabulary()).unwrap();
    let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, HostError::Trap { message, .. } if message.contains("deliberate trap")),
        "{err:?}"
    );
}

#[test]
fn unbounded_allocation_hits_the_memory_limit() {
    let runtime = Runtime::new().unwrap();
    let sandbox = Sandbox {
        memory_limit: 64 << 20,
        ..Sandbox::default()
    };
    let mut x = misbehaving(&runtime, "hog", sandbox);
    x.declare(&vocabulary()).unwrap();
    let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, HostError::OutOfMemory { plugin, limit_mib: 64, .. } if plugin == "misbehaving_extractor.wasm"),
        "{err:?}"
    );
    assert_eq!(x.declare(&vocabulary()).unwrap().len(), 1);
}

#[test]
fn a_mistyped_export_is_refused_with_what_is_wrong() {
    let runtime = Runtime::new().unwrap();
    let loaded = runtime
        .load_file(&component_path("wrong_interface"))
        .unwrap();
    assert!(loaded.kinds().is_empty());
    let err = FluentExtractor::new(&loaded, Sandbox::default(), vec![])
        .err()
        .unwrap();
    let text = err.to_string();
    assert!(
        matches!(
            err,
            HostError::WrongKind {
                expected: Kind::FluentExtractor,
                ..
            }
        ),
        "{text}"
    );
    assert!(text.contains("wrong_interface.wasm"), "{text}");
    assert!(
        text.contains("init") || text.contains("declare") || text.contains("extract"),
        "{text}"
    );
    let all = loaded.no_kind_error().to_string();
    for kind in ["world-model", "fluent-extractor", "verb-learner", "planner"] {
        assert!(all.contains(&format!("not a {kind} plugin")), "{all}");
    }
}

#[test]
fn files_that_are_not_components_are_refused() {
    let runtime = Runtime::new().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.wasm");
    std::fs::write(&text, "this is not wasm").unwrap();
    let err = runtime.load_file(&text).err().unwrap();
    assert!(
        matches!(&err, HostError::NotWasm { plugin, .. } if plugin == "notes.wasm"),
        "{err:?}"
    );
    // What the file holds is not quoted: a path to a private file would show its first bytes.
    assert!(err.to_string().contains("wasm magic number"), "{err}");
    assert!(!err.to_string().contains("this is not"), "{err}");

    let core = dir.path().join("core.wasm");
    std::fs::write(&core, b"\0asm\x01\0\0\0").unwrap();
    let err = runtime.load_file(&core).err().unwrap();
    assert!(matches!(err, HostError::NotComponent { .. }), "{err:?}");
    assert!(err.to_string().contains("wasm32-wasip2"));

    let missing = runtime
        .load_file(&dir.path().join("missing.wasm"))
        .err()
        .unwrap();
    assert!(matches!(missing, HostError::Read { .. }));

    // A truncated component: the right header, then nothing.
    let cut = dir.path().join("cut.wasm");
    let bytes = std::fs::read(component_path("near_extractor")).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = runtime.load_file(&cut).err().unwrap();
    assert!(
        matches!(&err, HostError::Compile { plugin, .. } if plugin == "cut.wasm"),
        "{err:?}"
    );

    // The runtime still loads and runs a good plugin afterwards.
    let good = runtime
        .load_file(&component_path("near_extractor"))
        .unwrap();
    assert_eq!(good.kinds(), &[Kind::FluentExtractor]);
}

#[test]
fn a_bad_configuration_is_refused_at_instantiation() {
    let runtime = Runtime::new().unwrap();
    let loaded = runtime
        .load_file(&component_path("near_extractor"))
        .unwrap();
    let err = FluentExtractor::new(
        &loaded,
        Sandbox::default(),
        vec![("threshold".into(), "-1".into())],
    )
    .err()
    .unwrap();
    assert!(
        err.to_string()
            .contains("refused `init`: invalid configuration: `threshold` must be positive"),
        "{err}"
    );
    let err = FluentExtractor::new(
        &loaded,
        Sandbox::default(),
        vec![("treshold".into(), "1".into())],
    )
    .err()
    .unwrap();
    assert!(
        err.to_string().contains("unknown setting `treshold`"),
        "{err}"
    );
}

#[test]
fn randomness_comes_from_the_seed_unless_entropy_is_granted() {
    let runtime = Runtime::new().unwrap();
    let draw = |sandbox: Sandbox| {
        let mut x = misbehaving(&runtime, "random", sandbox);
        x.declare(&vocabulary()).unwrap();
        x.extract(None, &[0.0, 0.0]).unwrap()
    };
    let seeded = |seed| Sandbox {
        random_seed: seed,
        ..Sandbox::default()
    };
    // The same seed, the same draws: a run is reproducible from its seed.
    assert_eq!(draw(seeded(7)), draw(seeded(7)));
    assert_ne!(draw(seeded(7)), draw(seeded(8)));
    let entropy = || Sandbox {
        grants: Grants {
            entropy: true,
            ..Grants::default()
        },
        ..Sandbox::default()
    };
    assert_ne!(draw(entropy()), draw(entropy()));
}

#[test]
fn a_chatty_plugin_keeps_running() {
    let runtime = Runtime::new().unwrap();
    let mut x = misbehaving(&runtime, "chatty", Sandbox::default());
    x.declare(&vocabulary()).unwrap();
    // 3 KB per call: 200 calls are 600 KB, far beyond the kept tail.
    for call in 0..200 {
        assert_eq!(
            x.extract(None, &[0.0, 0.0]).unwrap(),
            vec![1],
            "call {call}"
        );
    }
}

#[test]
fn a_result_beyond_what_was_declared_is_refused() {
    let runtime = Runtime::new().unwrap();
    let mut x = misbehaving(&runtime, "huge", Sandbox::default());
    x.declare(&vocabulary()).unwrap();
    match x.extract(None, &[0.0, 0.0]) {
        Err(HostError::Plugin { call, message, .. }) => {
            assert_eq!(call, "extract");
            assert!(
                message
                    .contains("returned 1048576 words, with fluent 1 true, but declared 1 fluents"),
                "{message}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Runs `f` on its own thread and fails the test, rather than hang it, if `f` has not returned
/// after `limit` (an hour's sleep that was not cut short).
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit).unwrap_or_else(|e| match e {
        std::sync::mpsc::RecvTimeoutError::Timeout => panic!("still running after {limit:?}"),
        std::sync::mpsc::RecvTimeoutError::Disconnected => panic!("failed (see above)"),
    })
}

fn clock_granted(deadline: Duration) -> Sandbox {
    Sandbox {
        call_deadline: deadline,
        grants: Grants {
            clock: true,
            ..Grants::default()
        },
        ..Sandbox::default()
    }
}

#[test]
fn a_sleep_under_the_frozen_clock_takes_no_time() {
    // Without the clock grant time does not pass, so an hour's sleep ends at once, in a call
    // and in `init`.
    within(Duration::from_secs(60), || {
        let runtime = Runtime::new().unwrap();
        let mut x = misbehaving(&runtime, "sleep", Sandbox::default());
        x.declare(&vocabulary()).unwrap();
        assert_eq!(x.extract(None, &[0.0, 0.0]).unwrap(), vec![1]);
        let mut y = misbehaving(&runtime, "sleep-init", Sandbox::default());
        assert_eq!(y.declare(&vocabulary()).unwrap().len(), 1);
    });
}

#[test]
fn a_sleep_with_the_real_clock_ends_at_the_deadline() {
    within(Duration::from_secs(60), || {
        let runtime = Runtime::new().unwrap();
        let mut x = misbehaving(&runtime, "sleep", clock_granted(Duration::from_millis(500)));
        x.declare(&vocabulary()).unwrap();
        let err = x.extract(None, &[0.0, 0.0]).unwrap_err();
        assert!(
            matches!(&err, HostError::Deadline { call, .. } if call == "extract"),
            "{err:?}"
        );
        // In `init`, instantiation itself is refused at the deadline.
        let loaded = runtime
            .load_file(&component_path("misbehaving_extractor"))
            .unwrap();
        let err = FluentExtractor::new(
            &loaded,
            clock_granted(Duration::from_millis(500)),
            vec![("fault".into(), "sleep-init".into())],
        )
        .err()
        .expect("an hour's sleep in init is stopped");
        assert!(
            matches!(&err, HostError::Deadline { call, .. } if call == "init"),
            "{err:?}"
        );
    });
}
