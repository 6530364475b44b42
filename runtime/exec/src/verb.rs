//! The verb as the combined model sees it: anything that numbers role-level propositions and
//! tracks relational states. The VFSM natively ([`VerbModel`]), or any verb-learner component
//! (`enact_components::ComponentVerb`): the built-in VFSM learner, or a baseline's.

use crate::ExecError;
use enact_vfsm::{ActiveSet, BitSet, Outcome, Proposition, Signature, VerbModel};

/// A verb machine that the combined model can track.
pub trait VerbMachine: Send + Sync {
    /// The verb's signature.
    fn signature(&self) -> &Signature;
    /// The index of a role-level proposition in the relational states this verb reads;
    /// `None` when the verb ignores it.
    fn proposition(&self, p: &Proposition) -> Option<u32>;
    /// A relational state as proposition strings.
    fn render(&self, relational: &BitSet) -> Vec<String>;
    /// The active set before any observation.
    fn initial(&self) -> Result<ActiveSet, ExecError>;
    /// The active set after observing `observed`.
    fn step(&self, active: &[u32], observed: &BitSet) -> Result<ActiveSet, ExecError>;
    /// The outcome of an active set.
    fn outcome(&self, active: &[u32]) -> Result<Outcome, ExecError>;
    /// Φ of an active set.
    fn heuristic(&self, active: &[u32]) -> Result<Option<u32>, ExecError>;
    /// [`step`](Self::step), then the [`outcome`](Self::outcome) and
    /// [`heuristic`](Self::heuristic) of its result: what a planner's every simulated step
    /// needs, which a component answers in one call.
    fn advance(
        &self,
        active: &[u32],
        observed: &BitSet,
    ) -> Result<(ActiveSet, Outcome, Option<u32>), ExecError> {
        let active = self.step(active, observed)?;
        let (outcome, heuristic) = (self.outcome(&active)?, self.heuristic(&active)?);
        Ok((active, outcome, heuristic))
    }
}

impl VerbMachine for VerbModel {
    fn signature(&self) -> &Signature {
        VerbModel::signature(self)
    }
    fn proposition(&self, p: &Proposition) -> Option<u32> {
        self.table().lookup(p)
    }
    fn render(&self, relational: &BitSet) -> Vec<String> {
        self.table()
            .render_set(relational, VerbModel::signature(self))
    }
    fn initial(&self) -> Result<ActiveSet, ExecError> {
        Ok(self.machine().initial())
    }
    fn step(&self, active: &[u32], observed: &BitSet) -> Result<ActiveSet, ExecError> {
        Ok(self.machine().step(active, observed, self.match_mode()))
    }
    fn outcome(&self, active: &[u32]) -> Result<Outcome, ExecError> {
        Ok(self.machine().outcome(active))
    }
    fn heuristic(&self, active: &[u32]) -> Result<Option<u32>, ExecError> {
        Ok(self.machine().heuristic(active))
    }
}
