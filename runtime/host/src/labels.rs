//! The WIT contracts' three-valued labels converted to and from the one label type of the
//! system, [`enact_vfsm::Label`], at the host's edge.

use crate::learner::{Label as LearnerLabel, Outcome as LearnerOutcome};
use crate::policy::Verdict;
use enact_vfsm::Label;

/// One `From` each way between [`Label`] and a WIT enum of the same three cases.
macro_rules! same_three_cases {
    ($wit:ty) => {
        impl From<Label> for $wit {
            fn from(label: Label) -> Self {
                match label {
                    Label::Success => <$wit>::Success,
                    Label::Incomplete => <$wit>::Incomplete,
                    Label::Violation => <$wit>::Violation,
                }
            }
        }

        impl From<$wit> for Label {
            fn from(label: $wit) -> Self {
                match label {
                    <$wit>::Success => Label::Success,
                    <$wit>::Incomplete => Label::Incomplete,
                    <$wit>::Violation => Label::Violation,
                }
            }
        }
    };
}

same_three_cases!(LearnerLabel);
same_three_cases!(LearnerOutcome);
same_three_cases!(Verdict);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_label_survives_the_round_trip_through_each_contract() {
        for l in [Label::Success, Label::Incomplete, Label::Violation] {
            assert_eq!(Label::from(LearnerLabel::from(l)), l);
            assert_eq!(Label::from(LearnerOutcome::from(l)), l);
            assert_eq!(Label::from(Verdict::from(l)), l);
        }
    }
}
