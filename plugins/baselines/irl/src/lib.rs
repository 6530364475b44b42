//! Apprenticeship learning by inverse RL as a policy-learner component. Settings: `pad`
//! (`true` by default: demonstrations are extended with the agent waiting where they end).

use enact_baselines::irl::Irl;
use enact_plugin_sdk::config;
use enact_plugin_sdk::policy_learner::enact::plugin::types::PluginError;
use enact_plugin_sdk::policy_learner::exports::enact::plugin::policy_learner::{
    Decision, Guest, GuestLearner, Learner, Verdict,
};
use enact_policy_adapter::{decision, verb_name, HostSim};
use std::cell::{Cell, RefCell};

thread_local! {
    static PAD: Cell<bool> = const { Cell::new(true) };
}

struct Component;

impl Guest for Component {
    type Learner = IrlLearner;
    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &["pad"]).map_err(PluginError::InvalidConfig)?;
        PAD.set(config::get(&settings, "pad", true).map_err(PluginError::InvalidConfig)?);
        Ok(())
    }
}

/// One verb's IRL learner.
struct IrlLearner(RefCell<Irl>);

impl GuestLearner for IrlLearner {
    fn create(signature: String) -> Result<Learner, PluginError> {
        verb_name(&signature).map_err(PluginError::InvalidInput)?;
        Ok(Learner::new(IrlLearner(RefCell::new(Irl::new(PAD.get())))))
    }
    fn learn(
        &self,
        trace: Vec<Vec<u32>>,
        v: Verdict,
        task: u32,
        seed: u64,
        end: Option<u32>,
    ) -> Result<(), PluginError> {
        let Ok(()) = self
            .0
            .borrow_mut()
            .learn(&mut HostSim, &trace, v.into(), task, seed, end);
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
            .borrow()
            .decide(&mut HostSim, task, &history, step, seed);
        Ok(decision(d))
    }
    fn size(&self) -> u32 {
        self.0.borrow().size() as u32
    }
}

enact_plugin_sdk::policy_learner::export_policy_learner!(Component);
