//! Algorithm 1 (UpdateVerb): core paths by containment.

use crate::trace::{Label, Trace};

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

    /// Algorithm 1 on one labelled trace (without the rebuild).
    pub fn update(&mut self, trace: Trace, label: Label) -> UpdateEffect {
        let set = match label {
            Label::Success => &mut self.positive,
            Label::Violation => &mut self.negative,
            Label::Incomplete => {
                self.incomplete.push(trace);
                return UpdateEffect::StoredIncomplete;
            }
        };
        // An empty trace is contained in every trace and would wipe out all stages.
        if trace.is_empty() {
            return UpdateEffect::IgnoredEmpty;
        }
        if set.iter().any(|core| trace.is_explained_by(core)) {
            return UpdateEffect::Explained;
        }
        let before = set.len();
        set.retain(|core| !core.contains(&trace));
        let replaced = before - set.len();
        set.push(trace);
        UpdateEffect::Added { replaced }
    }

    /// Total number of core paths.
    pub fn core_path_count(&self) -> usize {
        self.positive.len() + self.negative.len()
    }
}
