//! Every random stream of a run, named: a stream draws `mix(run ^ salt, index)`, so two streams
//! of one run never share draws, and each stream is reproducible on its own. A new stream is a
//! new constant here with a salt of its own (the test below checks that they are distinct).
//!
//! The worlds' noise (`enact_worlds::step_seed`) is the unsalted stream of the run.

/// SplitMix64: the `i`-th draw of the stream seeded with `seed`.
pub fn mix(seed: u64, i: u64) -> u64 {
    let mut z = seed ^ i.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A named random stream of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stream {
    /// What the stream's draws are for.
    pub name: &'static str,
    salt: u64,
}

impl Stream {
    /// The `index`-th draw of this stream in the run seeded `run`.
    pub fn seed(&self, run: u64, index: u64) -> u64 {
        mix(self.salted(run), index)
    }

    /// The run's seed as this stream sees it, for code that draws its own sub-streams from it.
    pub fn salted(&self, run: u64) -> u64 {
        run ^ self.salt
    }
}

/// The planner's search at step `t` of an execution.
pub const SEARCH: Stream = Stream {
    name: "search",
    salt: 0x5EED_0F91_A4A4,
};
/// The world's noise at step `t` as the baselines simulate it.
pub const BASELINE_STEP_NOISE: Stream = Stream {
    name: "baseline step noise",
    salt: 0x57E9_5EED,
};
/// IRL's rollouts of the idle policy (salting the run; its steps then draw step noise).
pub const IRL_IDLE_ROLLOUT: Stream = Stream {
    name: "IRL idle rollout",
    salt: 0x9AD,
};
/// ML's tie-breaking noise per step and decision.
pub const ML_NOISE: Stream = Stream {
    name: "ML noise",
    salt: 0x4D4C_0000,
};
/// The seed of learning trajectory `i` of an experiment.
pub const TRAJECTORY: Stream = Stream {
    name: "trajectory",
    salt: 0x7A1E_C708,
};
/// The episodes of a verb defined from the taught one (salting the run; its episodes then draw
/// from [`EPISODE`] and [`SCENARIO_ORDER`]).
pub const DEFINED_VERB_EPISODES: Stream = Stream {
    name: "defined verb episodes",
    salt: 0xB007,
};
/// The seed of teaching episode `k`.
pub const EPISODE: Stream = Stream {
    name: "episode",
    salt: 0xE915_0DE5,
};
/// The order of the scenarios in each pass over the set.
pub const SCENARIO_ORDER: Stream = Stream {
    name: "scenario order",
    salt: 0x0DE7,
};

/// The teacher's further attempts at a demonstration, after its first (with the episode's seed)
/// failed.
pub const DEMONSTRATION_RETRY: Stream = Stream {
    name: "demonstration retry",
    salt: 0xDE40_0A77,
};

/// Every stream.
pub const STREAMS: [Stream; 9] = [
    SEARCH,
    BASELINE_STEP_NOISE,
    IRL_IDLE_ROLLOUT,
    ML_NOISE,
    TRAJECTORY,
    DEFINED_VERB_EPISODES,
    EPISODE,
    SCENARIO_ORDER,
    DEMONSTRATION_RETRY,
];

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn the_streams_of_a_run_share_no_salt_and_no_draw() {
        let salts: HashSet<u64> = STREAMS.iter().map(|s| s.salt).collect();
        assert_eq!(salts.len(), STREAMS.len());
        // Nor does any stream coincide with the worlds' unsalted one.
        assert!(!salts.contains(&0));
        for run in [0, 1, 42, u64::MAX] {
            let mut draws = HashSet::new();
            for stream in STREAMS.iter() {
                for i in 0..512 {
                    assert!(
                        draws.insert(stream.seed(run, i)),
                        "{} repeats a draw of run {run}",
                        stream.name
                    );
                }
            }
            for i in 0..512 {
                assert!(draws.insert(mix(run, i)), "the worlds' stream, run {run}");
            }
        }
    }
}
