//! One teaching episode of Algorithm 2: the agent executes the verb in a scenario, the teacher
//! labels the execution, the learner updates on it, and if it was not a success the teacher
//! demonstrates in the same scenario and the learner updates on the demonstration (or, in the
//! authors' experiments, after every episode: [`Demonstrations`]).

use enact_exec::Execution;
use enact_planning::seeds;
use enact_vfsm::Label;
use serde::{Deserialize, Serialize};

/// When the teacher demonstrates.
///
/// Algorithm 2 of the paper demonstrates after a failure; the authors' experimenter of 2011
/// demonstrated after every episode, successes included. The two give different curves where
/// the agent succeeds by detours: its own successes teach the detour, and only demonstrations
/// after them keep the direct way in the examples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Demonstrations {
    /// After a label other than `success` (Algorithm 2).
    #[default]
    AfterFailure,
    /// After every episode (the authors' experimenter).
    Always,
}

impl Demonstrations {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Demonstrations::AfterFailure => "after-failure",
            Demonstrations::Always => "always",
        }
    }

    /// Reads `after-failure` or `always`.
    pub fn parse(text: &str) -> Result<Demonstrations, String> {
        match text.trim() {
            "after-failure" => Ok(Demonstrations::AfterFailure),
            "always" => Ok(Demonstrations::Always),
            other => Err(format!(
                "`{other}`: the teacher demonstrates `after-failure` (Algorithm 2) or `always` \
                 (the authors' experiments)"
            )),
        }
    }

    /// Whether the teacher demonstrates after an execution labelled `label`.
    pub fn after(self, label: Label) -> bool {
        self == Demonstrations::Always || label != Label::Success
    }

    /// Whether this is the default (files leave it out).
    pub fn is_default(&self) -> bool {
        *self == Demonstrations::AfterFailure
    }
}

impl std::fmt::Display for Demonstrations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where a labelled trace came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EpisodeSource {
    /// The agent's own execution.
    Execution,
    /// The automatic teacher's demonstration.
    Demonstration,
    /// A demonstration a person typed.
    Person,
}

/// A labelled trace, as the lexicon keeps every one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledTrace {
    /// The teaching episode (1-based).
    pub episode: u32,
    /// Where it came from.
    pub source: EpisodeSource,
    /// The scenario.
    pub scenario: String,
    /// The run's seed.
    pub seed: u64,
    /// The label.
    pub label: Label,
    /// The role-level relational states, one per step.
    pub states: Vec<Vec<String>>,
}

/// What one episode gave: the numbers Figure 2 plots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// 1-based.
    pub episode: u32,
    /// The scenario.
    pub scenario: String,
    /// The execution's seed.
    pub seed: u64,
    /// The teacher's label of the agent's execution.
    pub label: Label,
    /// Planning time of the agent's execution (ms).
    pub planning_ms: f64,
    /// Steps the agent took.
    pub steps: u32,
    /// Size of what was learned after the episode (machine states for the VFSM).
    pub machine_size: usize,
    /// The label of the teacher's demonstration, if it demonstrated.
    pub demonstration: Option<Label>,
}

/// An episode and the traces it taught.
pub struct EpisodeResult {
    /// The numbers.
    pub episode: Episode,
    /// The labelled traces, in the order they were learned.
    pub traces: Vec<LabelledTrace>,
    /// The agent's execution.
    pub execution: Execution,
}

/// The seed of episode `k` (0-based) of a trajectory seeded with `seed`.
pub fn episode_seed(seed: u64, k: u32) -> u64 {
    seeds::EPISODE.seed(seed, u64::from(k))
}

/// The scenario of episode `k` (0-based): the set in a random order per pass, a new order for
/// each pass over the set.
pub fn scenario_index(seed: u64, k: u32, count: usize) -> usize {
    let count = count.max(1);
    let pass = k as usize / count;
    let mut order: Vec<usize> = (0..count).collect();
    // Fisher–Yates with SplitMix draws: the same order on every platform.
    for i in (1..count).rev() {
        let r = seeds::SCENARIO_ORDER.seed(seed, (pass as u64) << 32 | i as u64);
        order.swap(i, (r % (i as u64 + 1)) as usize);
    }
    order[k as usize % count]
}
