//! The 3D world is deterministic bit for bit; the 2D world is deterministic per seed, varies
//! across seeds, and its noise has the documented statistics.

mod common;
use enact_worlds::world2d::{HEADING_NOISE, SPEED, SPEED_NOISE, TICK, TICKS};
use enact_worlds::{reset, step};

fn bits(s: &[f64]) -> Vec<u64> {
    s.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_3d_world_repeats_bit_for_bit() {
    for path in common::shipped()
        .iter()
        .filter(|p| p.to_string_lossy().contains("/3d/"))
    {
        let s = common::load(path);
        let start = reset(&s, 1);
        let actions = [0u32, 0, 1, 0, 3, 0, 2, 4, 0, 5];
        let run = || {
            let mut state = start.clone();
            let mut trail = Vec::new();
            for (k, &a) in actions.iter().enumerate() {
                // The seed must not matter in the deterministic world.
                state = step(&s, &state, a, k as u64 * 7919).unwrap();
                trail.push(bits(&state));
            }
            trail
        };
        assert_eq!(run(), run(), "{}", path.display());
    }
}

#[test]
fn the_2d_world_repeats_per_seed_and_varies_across_seeds() {
    let s = common::load(&common::scenarios_dir().join("2d/go/01.toml"));
    let start = reset(&s, 0);
    let once = |seed| step(&s, &start, 1, seed).unwrap();
    assert_eq!(bits(&once(42)), bits(&once(42)));
    let distinct: std::collections::HashSet<Vec<u64>> =
        (0..50).map(|seed| bits(&once(seed))).collect();
    assert_eq!(distinct.len(), 50, "every seed gives its own outcome");
    // Ranges in a scenario are sampled from the reset seed.
    assert_eq!(bits(&reset(&s, 3)), bits(&reset(&s, 3)));
    assert_ne!(bits(&reset(&s, 3)), bits(&reset(&s, 4)));
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    (
        m,
        (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

#[test]
fn the_2d_noise_has_the_documented_statistics() {
    // One agent alone, heading along +x: a forward action moves it SPEED * 0.15 s on average,
    // with a relative spread of SPEED_NOISE, and turns it by N(0, HEADING_NOISE).
    let s = common::scenario(
        r#"world = "2d"
           [command]
           verb = "go"
           binding = { Robot = "agent" }
           [[object]]
           name = "agent"
           class = "agent"
           x = 0.0
           y = 0.0
           heading = 0.0"#,
    );
    let start = reset(&s, 0);
    let (mut dist, mut turn) = (Vec::new(), Vec::new());
    for seed in 0..2000 {
        let next = step(&s, &start, 1, seed).unwrap();
        dist.push(next[0].hypot(next[1]));
        turn.push(next[2]);
    }
    let nominal = SPEED * TICKS as f64 * TICK;
    let (m, sd) = mean_sd(&dist);
    assert!(
        (m - nominal).abs() < 0.01 * nominal,
        "mean distance {m} against {nominal}"
    );
    assert!(
        (sd / nominal - SPEED_NOISE).abs() < 0.15 * SPEED_NOISE,
        "relative spread {}",
        sd / nominal
    );
    let (m, sd) = mean_sd(&turn);
    assert!(m.abs() < 0.005, "mean heading change {m}");
    assert!(
        (sd - HEADING_NOISE).abs() < 0.15 * HEADING_NOISE,
        "heading spread {sd}"
    );
    // `none` has no noise.
    assert_eq!(bits(&step(&s, &start, 0, 5).unwrap()), bits(&start));
}
