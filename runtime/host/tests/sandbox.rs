//! A plugin cannot read a file, open a socket or read the clock unless the run grants it.

use enact_builtin_plugins::component_path;
use enact_host::{
    DirGrant, FluentExtractor, Grants, HostError, NetworkGrant, ObjectDecl, Runtime, Sandbox,
    WorldVocabulary,
};

fn probe(
    runtime: &Runtime,
    fault: &str,
    setting: (&str, String),
    grants: Grants,
) -> Result<Vec<u64>, HostError> {
    let loaded = runtime
        .load_file(&component_path("misbehaving_extractor"))
        .unwrap();
    let config = vec![
        ("fault".into(), fault.into()),
        (setting.0.into(), setting.1),
    ];
    let mut x = FluentExtractor::new(
        &loaded,
        Sandbox {
            grants,
            ..Sandbox::default()
        },
        config,
    )
    .unwrap();
    x.declare(&WorldVocabulary {
        objects: vec![ObjectDecl {
            name: "a".into(),
            class: "a".into(),
        }],
        attributes: vec![],
        actions: vec![],
    })
    .unwrap();
    x.extract(None, &[])
}

#[test]
fn files_are_invisible_unless_a_folder_is_granted() {
    let runtime = Runtime::new().unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("secret.txt"), "the host's data").unwrap();
    let host_path = dir.path().join("secret.txt").display().to_string();

    // Neither the host path nor a guest path is readable without a grant.
    for path in [host_path.clone(), "/data/secret.txt".to_string()] {
        let err = probe(&runtime, "read-file", ("path", path), Grants::default()).unwrap_err();
        assert!(matches!(err, HostError::Plugin { .. }), "{err:?}");
    }

    let grants = Grants {
        dirs: vec![DirGrant {
            host: dir.path().to_path_buf(),
            guest: "/data".into(),
            writable: false,
        }],
        ..Grants::default()
    };
    assert_eq!(
        probe(
            &runtime,
            "read-file",
            ("path", "/data/secret.txt".into()),
            grants.clone()
        )
        .unwrap(),
        vec![1]
    );
    // The grant is the folder, not the host's file system.
    assert!(probe(&runtime, "read-file", ("path", host_path), grants).is_err());
}

#[test]
fn sockets_are_closed_unless_the_network_is_granted() {
    let runtime = Runtime::new().unwrap();
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();

    let err = probe(
        &runtime,
        "connect",
        ("address", address.clone()),
        Grants::default(),
    )
    .unwrap_err();
    assert!(matches!(err, HostError::Plugin { .. }), "{err:?}");

    let loopback = Grants {
        network: NetworkGrant::Loopback,
        ..Grants::default()
    };
    assert_eq!(
        probe(&runtime, "connect", ("address", address), loopback).unwrap(),
        vec![1]
    );
}

#[test]
fn the_clock_is_frozen_unless_granted() {
    let runtime = Runtime::new().unwrap();
    assert_eq!(
        probe(
            &runtime,
            "clock",
            ("path", String::new()),
            Grants::default()
        )
        .unwrap(),
        Vec::<u64>::new()
    );
    let clock = Grants {
        clock: true,
        ..Grants::default()
    };
    assert_eq!(
        probe(&runtime, "clock", ("path", String::new()), clock).unwrap(),
        vec![1]
    );
}
