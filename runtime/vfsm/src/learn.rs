//! Algorithm 1 (UpdateVerb): core paths by containment; and the choice of learner.

use crate::trace::{Label, Trace};
use serde::{Deserialize, Serialize};

/// How a verb learns from its labelled traces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Learner {
    /// Algorithm 1: the minimal traces of each label, by containment (the default).
    #[default]
    Corepath,
    /// The original's second learner ([`crate::signature`]): every trace is kept, and the
    /// machine is built from what the examples of a label share.
    Signature {
        /// The pruning threshold: a symbol survives when its weight is above
        /// `⌊threshold·n⌋` of the `n` examples (0.8 by default; 0 keeps everything).
        threshold: f64,
    },
}

impl Learner {
    /// The signature learner with the original's threshold.
    pub fn signature() -> Learner {
        Learner::Signature {
            threshold: crate::signature::DEFAULT_THRESHOLD,
        }
    }

    /// Parses `corepath`, `signature` or `signature:THRESHOLD` (a threshold in [0, 1]).
    pub fn parse(text: &str) -> Result<Learner, String> {
        let bad = || {
            format!(
                "unknown learner `{text}` (corepath, signature or signature:THRESHOLD with a \
                 threshold from 0 to 1)"
            )
        };
        match text.split_once(':') {
            None if text == "corepath" => Ok(Learner::Corepath),
            None if text == "signature" => Ok(Learner::signature()),
            Some(("signature", t)) => {
                let threshold: f64 = t.parse().map_err(|_| bad())?;
                if (0.0..=1.0).contains(&threshold) {
                    Ok(Learner::Signature { threshold })
                } else {
                    Err(bad())
                }
            }
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for Learner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Learner::Corepath => f.write_str("corepath"),
            Learner::Signature { threshold } => write!(f, "signature:{threshold}"),
        }
    }
}

/// What one update did to the example sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpdateEffect {
    /// A stored core path equals or is contained in the trace: nothing changed.
    Explained,
    /// The trace became a core path, replacing the given number of longer ones that contain it.
    Added {
        /// How many stored core paths it replaced.
        replaced: usize,
    },
    /// An incomplete trace, stored for the record only.
    StoredIncomplete,
    /// An empty trace carries no stages and is ignored.
    IgnoredEmpty,
}

impl UpdateEffect {
    /// Whether the machine must be rebuilt.
    pub fn changed_machine(self) -> bool {
        matches!(self, UpdateEffect::Added { .. })
    }
}

/// The three example sets of a verb: positive core paths `I+`, negative core paths `I-` and the
/// incomplete traces `Iinc`.
///
/// The core paths of one label always form an antichain under containment: the final set is the
/// set of minimal traces seen with that label, whatever the order they came in.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExampleSets {
    /// Positive core paths.
    pub positive: Vec<Trace>,
    /// Negative core paths.
    pub negative: Vec<Trace>,
    /// Incomplete traces (never used to build the machine).
    pub incomplete: Vec<Trace>,
}

impl ExampleSets {
    /// Empty example sets.
    pub fn new() -> Self {
        Self::default()
    }

    /// The set a success or violation trace goes to, with the trace; an incomplete trace is
    /// stored here and an empty one ignored (an empty trace is contained in every trace and
    /// would wipe out all stages), with what was done.
    fn set_for(
        &mut self,
        trace: Trace,
        label: Label,
    ) -> Result<(&mut Vec<Trace>, Trace), UpdateEffect> {
        let set = match label {
            Label::Success => &mut self.positive,
            Label::Violation => &mut self.negative,
            Label::Incomplete => {
                self.incomplete.push(trace);
                return Err(UpdateEffect::StoredIncomplete);
            }
        };
        if trace.is_empty() {
            return Err(UpdateEffect::IgnoredEmpty);
        }
        Ok((set, trace))
    }

    /// Algorithm 1 on one labelled trace (without the rebuild).
    pub fn update(&mut self, trace: Trace, label: Label) -> UpdateEffect {
        let (set, trace) = match self.set_for(trace, label) {
            Ok(found) => found,
            Err(effect) => return effect,
        };
        if set.iter().any(|core| trace.is_explained_by(core)) {
            return UpdateEffect::Explained;
        }
        let before = set.len();
        set.retain(|core| !core.contains(&trace));
        let replaced = before - set.len();
        set.push(trace);
        UpdateEffect::Added { replaced }
    }

    /// The signature learner's update: every non-empty trace of a label is kept.
    pub fn keep(&mut self, trace: Trace, label: Label) -> UpdateEffect {
        let (set, trace) = match self.set_for(trace, label) {
            Ok(found) => found,
            Err(effect) => return effect,
        };
        set.push(trace);
        UpdateEffect::Added { replaced: 0 }
    }

    /// Total number of core paths.
    pub fn core_path_count(&self) -> usize {
        self.positive.len() + self.negative.len()
    }
}
