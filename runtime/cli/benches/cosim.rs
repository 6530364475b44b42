//! Co-simulation figures: the round-trip latency of one step's message on each transport
//! (small and 64 KiB), and distributed-experiment throughput with 1, 2 and 4 worker processes.
//!
//! `cargo bench -p enact --bench cosim` (`-- latency`: the round trips only). The iceoryx2 and
//! zenoh peers are separate processes (this binary, re-executed as an echo peer). zenoh runs on
//! the two threads `enact` gives it (`ZENOH_THREADS`); `ZENOH_RUNTIME='(rx: (worker_threads: 2))'`
//! measures zenoh's own six-thread layout instead.

use enact_cosim::transport::{Bus, Iceoryx2Bus, InprocBus, Mailbox, Outlet, ZenohBus};
use enact_cosim::{TransportKind, ZenohSettings};
use std::time::{Duration, Instant};

const PEER: &str = "ENACT_BENCH_ECHO";
/// Set in the process that takes one latency measurement.
const MEASURE: &str = "ENACT_BENCH_MEASURE";

/// The echo peer: every `ping` comes back on `pong`; an empty message ends it.
fn echo(bus: &mut dyn Bus) {
    let mut inbox = bus.mailbox(&["ping".to_string()]).expect("mailbox");
    let mut outlet = bus.publisher("pong").expect("publisher");
    while let Ok(Some((_, bytes))) = inbox.recv(Duration::from_secs(60)) {
        if bytes.is_empty() {
            return;
        }
        outlet.send(&bytes).expect("send");
    }
}

fn peer_main(spec: &str) {
    let parts: Vec<&str> = spec.splitn(3, ' ').collect();
    let (transport, run) = (parts[0], parts[1]);
    if transport == "iceoryx2" {
        echo(&mut Iceoryx2Bus::open(run, &format!("{run}-echo"), false).expect("iceoryx2"));
        return;
    }
    // zenoh: the router listens on the endpoint, a peer or a client connects to it.
    let endpoint = vec![parts[2].to_string()];
    let router = transport == "zenoh-router";
    let session = ZenohSettings {
        router,
        peer: transport == "zenoh-peer",
        listen: if router { endpoint.clone() } else { vec![] },
        connect: if router { vec![] } else { endpoint },
        ..ZenohSettings::default()
    }
    .open()
    .expect("zenoh");
    if router {
        // Until the bench kills it.
        std::thread::sleep(Duration::from_secs(600));
    } else {
        echo(&mut ZenohBus::new(run, session));
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p) as usize]
}

fn round_trips(
    outlet: &mut dyn Outlet,
    inbox: &mut dyn Mailbox,
    size: usize,
    n: usize,
) -> Vec<f64> {
    let message = vec![7u8; size];
    // Until the first echo comes back, the peer may still be connecting.
    loop {
        outlet.send(&[1]).expect("send");
        if inbox
            .recv(Duration::from_millis(200))
            .expect("recv")
            .is_some()
        {
            break;
        }
    }
    while inbox
        .recv(Duration::from_millis(50))
        .expect("recv")
        .is_some()
    {}
    let mut out = Vec::with_capacity(n);
    for i in 0..n + n / 10 {
        let clock = Instant::now();
        outlet.send(&message).expect("send");
        let got = inbox
            .recv(Duration::from_secs(10))
            .expect("recv")
            .expect("an echo");
        assert_eq!(got.1.len(), size);
        if i >= n / 10 {
            out.push(clock.elapsed().as_secs_f64() * 1e6);
        }
    }
    out
}

fn latency(transport: TransportKind) {
    let run = enact_cosim::transport::fresh_run_id();
    let mut peer = None;
    let mut thread = None;
    let mut bus: Box<dyn Bus> = match transport {
        TransportKind::Inproc => {
            let hub = InprocBus::new(&run);
            let mut theirs = hub.clone();
            thread = Some(std::thread::spawn(move || echo(&mut theirs)));
            Box::new(hub)
        }
        TransportKind::Iceoryx2 => {
            let bus = Iceoryx2Bus::open(&run, &format!("{run}-bench"), true).expect("iceoryx2");
            peer = Some(spawn_peer(&format!("iceoryx2 {run}")));
            Box::new(bus)
        }
        TransportKind::Zenoh => {
            let endpoint = format!(
                "tcp/127.0.0.1:{}",
                enact_cosim::run::free_loopback_port().expect("port")
            );
            let session = ZenohSettings {
                router: true,
                listen: vec![endpoint.clone()],
                ..ZenohSettings::default()
            }
            .open()
            .expect("zenoh");
            peer = Some(spawn_peer(&format!("zenoh {run} {endpoint}")));
            Box::new(ZenohBus::new(&run, session))
        }
    };
    print_round_trips(&format!("{transport:<8}"), bus.as_mut());
    if let Some(mut p) = peer {
        let _ = p.wait();
    }
    if let Some(t) = thread {
        let _ = t.join();
    }
}

/// Prints the round trips to the echo peer on `bus` (32 B and 64 KiB), then ends the peer.
fn print_round_trips(label: &str, bus: &mut dyn Bus) {
    let mut inbox = bus.mailbox(&["pong".to_string()]).expect("mailbox");
    let mut outlet = bus.publisher("ping").expect("publisher");
    for (size_label, size, n) in [("32 B", 32, 5000), ("64 KiB", 64 * 1024, 1000)] {
        let t = round_trips(outlet.as_mut(), inbox.as_mut(), size, n);
        println!(
            "round trip  {label} {size_label:>6}: median {:>8.1} µs, p99 {:>8.1} µs ({n} trips)",
            median(t.clone()),
            percentile(t, 0.99)
        );
    }
    outlet.send(&[]).expect("send");
}

/// A round trip between two joiners of a zenoh run, neither of them its router (as between two
/// nodes of a graph): clients relayed by the router, or peers linked directly.
fn latency_between_joiners(peer: bool) {
    let run = enact_cosim::transport::fresh_run_id();
    let endpoint = format!(
        "tcp/127.0.0.1:{}",
        enact_cosim::run::free_loopback_port().expect("port")
    );
    // The router in a process of its own, as a run's coordinator is.
    let mut router = spawn_peer(&format!("zenoh-router {run} {endpoint}"));
    std::thread::sleep(Duration::from_millis(500));
    let session = ZenohSettings {
        peer,
        connect: vec![endpoint.clone()],
        ..ZenohSettings::default()
    }
    .open()
    .expect("zenoh");
    let kind = if peer { "zenoh-peer" } else { "zenoh" };
    let mut echo_peer = spawn_peer(&format!("{kind} {run} {endpoint}"));
    let label = if peer {
        "zenoh, peers linked directly"
    } else {
        "zenoh, clients through the router"
    };
    print_round_trips(label, &mut ZenohBus::new(&run, session));
    let _ = echo_peer.wait();
    let _ = router.kill();
    let _ = router.wait();
}

fn spawn_peer(spec: &str) -> std::process::Child {
    std::process::Command::new(std::env::current_exe().expect("exe"))
        .env(PEER, spec)
        .spawn()
        .expect("peer")
}

fn throughput() {
    use enact_teach::experiment::{self, Settings};
    let curves: Vec<_> = experiment::quick_curves()
        .into_iter()
        .filter(|c| c.id == "go-2d-vfsm" || c.id == "go-3d-vfsm")
        .collect();
    let settings = Settings {
        trajectories: 8,
        seed: 0,
        episodes: Some(6),
        threads: 1,
        engine: enact_teach::baselines::Engine::Native,
    };
    let jobs = curves.len() as f64 * f64::from(settings.trajectories);
    let clock = Instant::now();
    let reference = experiment::run(&curves, &settings, &|_, _, _| {}).expect("experiment");
    let one_thread = clock.elapsed().as_secs_f64();
    println!(
        "experiment  1 thread, in process: {one_thread:>6.2} s, {:>5.2} trajectories/s ({jobs} trajectories of {} episodes)",
        jobs / one_thread,
        settings.episodes.unwrap_or(0)
    );
    for workers in [1usize, 2, 4] {
        let options = enact_cosim::distributed::CoordinatorOptions {
            listen: format!(
                "tcp/127.0.0.1:{}",
                enact_cosim::run::free_loopback_port().expect("port")
            ),
            local_workers: workers,
            program: env!("CARGO_BIN_EXE_enact").into(),
            users: None,
            idle_limit: Duration::from_secs(120),
            tls: None,
        };
        let clock = Instant::now();
        let records = enact_cosim::distributed::run(&curves, &settings, &options, &|_, _, _| {})
            .expect("distributed experiment");
        let wall = clock.elapsed().as_secs_f64();
        let same = records.len() == reference.len()
            && records.iter().zip(&reference).all(|(a, b)| {
                a.label == b.label && a.steps == b.steps && a.machine_size == b.machine_size
            });
        println!(
            "experiment  {workers} worker process{}:    {wall:>6.2} s, {:>5.2} trajectories/s, {:.2}× one thread; same records: {same}",
            if workers == 1 { "  " } else { "es" },
            jobs / wall,
            one_thread / wall
        );
    }
}

fn main() {
    // As the `enact` binary does: the bench measures the layout the nodes run with.
    enact_cosim::transport::prefer_two_zenoh_threads();
    if let Ok(spec) = std::env::var(PEER) {
        peer_main(&spec);
        return;
    }
    let measurements: [(&str, fn()); 5] = [
        ("inproc", || latency(TransportKind::Inproc)),
        ("iceoryx2", || latency(TransportKind::Iceoryx2)),
        ("zenoh", || latency(TransportKind::Zenoh)),
        ("zenoh-clients", || latency_between_joiners(false)),
        ("zenoh-peers", || latency_between_joiners(true)),
    ];
    if let Ok(measure) = std::env::var(MEASURE) {
        let (_, take) = measurements
            .iter()
            .find(|(name, _)| *name == measure)
            .expect("a known measurement");
        take();
        return;
    }
    // Each in a fresh process, as a node has its one session: measured after the others in
    // one process, a round trip came out up to twice as long (peers on zenoh's low-latency
    // transport, tried on 2026-12-22: 95–109 µs instead of 46–66 µs).
    for (measure, _) in measurements {
        let status = std::process::Command::new(std::env::current_exe().expect("exe"))
            .env(MEASURE, measure)
            .status()
            .expect("a measurement");
        assert!(status.success(), "{measure}: {status}");
    }
    if !std::env::args().any(|a| a == "latency") {
        throughput();
    }
}
