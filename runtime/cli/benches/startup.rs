//! Start-up figures as a user meets them: whole commands of the real binary, from a cold
//! component cache (an empty folder: every component is compiled) and a warm one (every
//! component mapped from the cache), against the targets of issue 20.
//!
//! `cargo bench -p enact --bench startup` (the release binary; `-- N` sets the runs per
//! figure, 5 by default). Prints the median wall time of each command.

use std::process::{Command, Stdio};
use std::time::Instant;

fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Median wall time (s) of `runs` runs of `enact args` with the cache in `cache`.
fn median_s(args: &[&str], cache: &std::path::Path, runs: usize, cold: bool) -> f64 {
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            if cold {
                let _ = std::fs::remove_dir_all(cache);
            }
            let start = Instant::now();
            let status = Command::new(env!("CARGO_BIN_EXE_enact"))
                .args(args)
                .current_dir(repo())
                .env("ENACT_CACHE_DIR", cache)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .expect("enact runs");
            assert!(status.success(), "enact {args:?} failed");
            start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(5);
    let dir = tempfile::tempdir().expect("temporary folder");
    let cache = dir.path().join("components");
    let cases: [(&str, &[&str], f64); 5] = [
        (
            "execute 3D deliver",
            &[
                "execute",
                "--scenario",
                "worlds/scenarios/3d/deliver/01.toml",
            ],
            0.3,
        ),
        ("plugins list", &["plugins", "list"], 0.2),
        (
            "run go-2d inproc",
            &["run", "worlds/graphs/go-2d.toml"],
            2.0,
        ),
        (
            "run go-2d iceoryx2",
            &["run", "worlds/graphs/go-2d.toml", "--transport", "iceoryx2"],
            2.0,
        ),
        (
            "run go-2d zenoh",
            &["run", "worlds/graphs/go-2d.toml", "--transport", "zenoh"],
            2.0,
        ),
    ];
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>12}",
        "command", "cold (s)", "warm (s)", "target (s)", "warm/target"
    );
    for (name, args, target) in cases {
        let cold = median_s(args, &cache, runs.min(3), true);
        median_s(args, &cache, 1, false); // fill the cache
        let warm = median_s(args, &cache, runs, false);
        println!(
            "{name:<20} {cold:>10.2} {warm:>10.2} {target:>10.2} {:>12.2}",
            warm / target
        );
    }
}
