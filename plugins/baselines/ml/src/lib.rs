//! The maximum-likelihood baseline as a policy-learner component. Settings: `depth` (the
//! breadth-first search depth; default 4, or 6 for `deliver`).

use enact_baselines::ml::MaxLikelihood;
use enact_plugin_sdk::config;
use enact_plugin_sdk::policy_learner::enact::plugin::types::PluginError;
use enact_plugin_sdk::policy_learner::exports::enact::plugin::policy_learner::{
    Decision, Guest, GuestLearner, Learner, Verdict,
};
use enact_policy_adapter::{decision, verb_name, HostSim};
use std::cell::{Cell, RefCell};

thread_local! {
    static DEPTH: Cell<Option<u32>> = const { Cell::new(None) };
}

struct Component;

impl Guest for Component {
    type Learner = MlLearner;
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &["depth"]).map_err(PluginError::InvalidConfig)?;
        let depth: u32 = config::get(&settings, "depth", 0).map_err(PluginError::InvalidConfig)?;
        DEPTH.set((depth > 0).then_some(depth));
        Ok(())
    }
}

/// One verb's maximum-likelihood model.
struct MlLearner(RefCell<MaxLikelihood>);

impl GuestLearner for MlLearner {
    fn create(signature: String) -> Result<Learner, PluginError> {
        let name = verb_name(&signature).map_err(PluginError::InvalidInput)?;
        let depth = DEPTH
            .get()
            .unwrap_or_else(|| MaxLikelihood::depth_for(name));
        Ok(Learner::new(MlLearner(RefCell::new(MaxLikelihood::new(
            depth,
        )))))
    }
    fn learn(
        &self,
        trace: Vec<Vec<u32>>,
        v: Verdict,
        _task: u32,
        _seed: u64,
        _end: Option<u32>,
    ) -> Result<(), PluginError> {
        self.0.borrow_mut().learn(&trace, v.into());
        Ok(())
    }
    fn decide(
        &self,
        task: u32,
        history: Vec<u32>,
        step: u32,
        seed: u64,
    ) -> Result<Decision, PluginError> {
        let Ok(d) = self
            .0
            .borrow_mut()
            .decide(&mut HostSim, task, &history, step, seed);
        Ok(decision(d))
    }
    fn size(&self) -> u32 {
        self.0.borrow().size() as u32
    }
}

enact_plugin_sdk::policy_learner::export_policy_learner!(Component);
