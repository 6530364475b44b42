//! The plugin kinds and the interface each must export.

use std::fmt;

/// A plugin kind: which WIT world a component implements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// Objects, actions and dynamics of a world.
    WorldModel,
    /// Relations between objects.
    FluentExtractor,
    /// Learns, tracks and composes verb models.
    VerbLearner,
    /// Chooses actions by searching the combined model.
    Planner,
    /// Learns a verb as a policy and acts by simulating (the baselines).
    PolicyLearner,
}

/// The version of the WIT package (`wit/*.wit`), in one place.
macro_rules! wit_version {
    () => {
        "0.2.0"
    };
}

/// The WIT package every interface belongs to, with its version.
pub const WIT_PACKAGE: &str = concat!("enact:plugin@", wit_version!());

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 5] = [
        Kind::WorldModel,
        Kind::FluentExtractor,
        Kind::VerbLearner,
        Kind::Planner,
        Kind::PolicyLearner,
    ];

    /// The kind's name as users write it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::WorldModel => "world-model",
            Kind::FluentExtractor => "fluent-extractor",
            Kind::VerbLearner => "verb-learner",
            Kind::Planner => "planner",
            Kind::PolicyLearner => "policy-learner",
        }
    }

    /// The WIT world a component of this kind targets.
    pub fn world(self) -> String {
        format!("enact:plugin/{}-plugin@{}", self.name(), wit_version!())
    }

    /// The interface a component of this kind exports.
    pub fn export(self) -> String {
        format!("enact:plugin/{}@{}", self.name(), wit_version!())
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
