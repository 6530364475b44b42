//! Over zenoh's low-latency transport between peers, which does not fragment: messages larger
//! than a batch arrive whole (sent in pieces), from several publishers at once; and a zenoh
//! program on zenoh's defaults talks to a run both ways, large messages included (the router's
//! links keep the ordinary transport, which fragments).

use enact_bus::pieces::PIECE;
use enact_bus::transport::{Bus, Mailbox, Outlet, ZenohBus, ZenohSettings};
use std::time::Duration;
use zenoh::Wait;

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

fn joiner(endpoint: &str, peer: bool) -> zenoh::Session {
    ZenohSettings {
        peer,
        connect: vec![endpoint.to_string()],
        ..ZenohSettings::default()
    }
    .open()
    .expect("joiner")
}

/// Sends `probe` until `inbox` hears something (subscriptions take a moment to propagate);
/// then drains what is left.
fn until_heard(outlet: &mut dyn Outlet, inbox: &mut dyn Mailbox) {
    for _ in 0..200 {
        outlet.send(b"probe").expect("send");
        if inbox
            .recv(Duration::from_millis(50))
            .expect("recv")
            .is_some()
        {
            while inbox
                .recv(Duration::from_millis(100))
                .expect("recv")
                .is_some()
            {}
            return;
        }
    }
    panic!("no message came through");
}

fn message(len: usize, salt: u8) -> Vec<u8> {
    (0..len).map(|i| (i % 251) as u8 ^ salt).collect()
}

#[test]
fn large_messages_from_two_peers_arrive_whole_and_in_order() {
    let (_router, endpoint) = open_router();
    let (a, b, c) = (
        joiner(&endpoint, true),
        joiner(&endpoint, true),
        joiner(&endpoint, true),
    );
    // Linked directly, so that every message crosses a low-latency link.
    for session in [&a, &b, &c] {
        assert!(ZenohBus::await_peer_links(
            session,
            2,
            Duration::from_secs(30)
        ));
    }
    let mut receiver = ZenohBus::new("pieces", c);
    let mut inbox = receiver.mailbox(&["state".to_string()]).expect("mailbox");
    let (mut a, mut b) = (ZenohBus::new("pieces", a), ZenohBus::new("pieces", b));
    let mut from_a = a.publisher("state").expect("publisher");
    let mut from_b = b.publisher("state").expect("publisher");
    until_heard(from_a.as_mut(), inbox.as_mut());
    until_heard(from_b.as_mut(), inbox.as_mut());

    let sizes = [10, PIECE, PIECE + 1, 40_000, 3 * PIECE, 1 << 20, 200_000];
    // The two publishers' pieces interleave on the one topic.
    for (k, &len) in sizes.iter().enumerate() {
        from_a.send(&message(len, k as u8)).expect("send a");
        from_b
            .send(&message(len + 7, 100 + k as u8))
            .expect("send b");
    }
    let (mut got_a, mut got_b) = (Vec::new(), Vec::new());
    while got_a.len() + got_b.len() < 2 * sizes.len() {
        let (_, bytes) = inbox
            .recv(Duration::from_secs(10))
            .expect("recv")
            .expect("every message, whole");
        // Each message's first byte says whose it is (salt below 100: a's).
        if bytes[0] < 100 {
            got_a.push(bytes);
        } else {
            got_b.push(bytes);
        }
    }
    for (k, &len) in sizes.iter().enumerate() {
        assert_eq!(got_a[k], message(len, k as u8), "a's message {k}");
        assert_eq!(got_b[k], message(len + 7, 100 + k as u8), "b's message {k}");
    }
}

#[test]
fn a_program_on_zenohs_defaults_talks_to_a_run_both_ways() {
    let (_router, endpoint) = open_router();
    let node = joiner(&endpoint, true);
    // zenoh's own defaults: the ordinary transport, QoS on, as another program (the Python
    // client) has them.
    let mut plain = zenoh::Config::default();
    plain.insert_json5("mode", "\"client\"").expect("mode");
    plain
        .insert_json5("connect/endpoints", &format!("[\"{endpoint}\"]"))
        .expect("endpoints");
    plain
        .insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    let plain = zenoh::open(plain).wait().expect("a plain zenoh client");

    let (heard, hear) = std::sync::mpsc::channel();
    let _sub = plain
        .declare_subscriber("enact/plain/state")
        .callback(move |s| {
            let _ = heard.send(s.payload().to_bytes().to_vec());
        })
        .wait()
        .expect("subscriber");
    let mut node_bus = ZenohBus::new("plain", node);
    let mut node_out = node_bus.publisher("state").expect("publisher");
    let mut node_in = node_bus.mailbox(&["action".to_string()]).expect("mailbox");
    let mut got = None;
    for _ in 0..200 {
        node_out.send(b"step 1").expect("send");
        if let Ok(bytes) = hear.recv_timeout(Duration::from_millis(50)) {
            got = Some(bytes);
            break;
        }
    }
    assert_eq!(got.as_deref(), Some(b"step 1".as_slice()));

    // The plain client's messages reach the node, a large one whole (zenoh fragments it on
    // the router's ordinary links).
    let plain_put = |bytes: Vec<u8>| {
        plain
            .put("enact/plain/action", bytes)
            .wait()
            .expect("plain put")
    };
    let mut first = None;
    for _ in 0..200 {
        plain_put(b"go".to_vec());
        if let Some(m) = node_in.recv(Duration::from_millis(50)).expect("recv") {
            first = Some(m.1);
            break;
        }
    }
    assert_eq!(first.as_deref(), Some(b"go".as_slice()));
    while node_in
        .recv(Duration::from_millis(100))
        .expect("recv")
        .is_some()
    {}
    let large = message(300_000, 1);
    plain_put(large.clone());
    plain_put(b"after".to_vec());
    for expected in [large, b"after".to_vec()] {
        let (_, bytes) = node_in
            .recv(Duration::from_secs(10))
            .expect("recv")
            .expect("the plain client's messages");
        assert_eq!(bytes, expected);
    }
}
