//! zenoh peers of one run link to each other directly: once linked, their messages no longer
//! need the router at all.

use enact_bus::transport::{Bus, ZenohBus, ZenohSettings};
use std::time::Duration;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// A router on a free loopback port, and its endpoint.
fn open_router() -> (zenoh::Session, String) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = ZenohSettings {
        router: true,
        listen: vec![endpoint.clone()],
        ..ZenohSettings::default()
    }
    .open()
    .expect("router");
    (router, endpoint)
}

#[test]
fn peers_keep_talking_after_their_router_is_gone() {
    let (router, endpoint) = open_router();
    let peer = || {
        ZenohSettings {
            peer: true,
            connect: vec![endpoint.clone()],
            ..ZenohSettings::default()
        }
        .open()
        .expect("peer")
    };
    let (a, b) = (peer(), peer());
    for session in [&a, &b] {
        assert!(
            ZenohBus::await_peer_links(session, 1, Duration::from_secs(30)),
            "the router told neither peer of the other"
        );
    }
    // Without the router, only the peers' own link is left.
    drop(router);
    std::thread::sleep(Duration::from_millis(300));
    let (mut a, mut b) = (ZenohBus::new("peers", a), ZenohBus::new("peers", b));
    let mut inbox = b.mailbox(&["state".to_string()]).expect("mailbox");
    let mut outlet = a.publisher("state").expect("publisher");
    let mut got = None;
    for _ in 0..100 {
        outlet.send(b"step 0").expect("send");
        if let Some(message) = inbox.recv(Duration::from_millis(100)).expect("recv") {
            got = Some(message);
            break;
        }
    }
    let (slot, bytes) = got.expect("a message from peer to peer with the router gone");
    assert_eq!((slot, bytes.as_slice()), (0, b"step 0".as_slice()));

    // Clients, by contrast, reach each other only through the router.
    let (router, endpoint) = open_router();
    let client = || {
        ZenohSettings {
            connect: vec![endpoint.clone()],
            ..ZenohSettings::default()
        }
        .open()
        .expect("client")
    };
    let (c, d) = (client(), client());
    assert!(!ZenohBus::await_peer_links(
        &c,
        1,
        Duration::from_millis(500)
    ));
    drop(router);
    std::thread::sleep(Duration::from_millis(300));
    let (mut c, mut d) = (ZenohBus::new("clients", c), ZenohBus::new("clients", d));
    let mut inbox = d.mailbox(&["state".to_string()]).expect("mailbox");
    let mut outlet = c.publisher("state").expect("publisher");
    for _ in 0..10 {
        let _ = outlet.send(b"step 0");
        assert!(inbox
            .recv(Duration::from_millis(50))
            .expect("recv")
            .is_none());
    }
}
