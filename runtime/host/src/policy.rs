//! A policy-learner plugin (the baselines), called through typed methods. It simulates through
//! the simulator the run installs with [`PolicyLearner::set_simulator`].

use crate::bindings::exports::enact::plugin::policy_learner::Guest;
pub use crate::bindings::exports::enact::plugin::policy_learner::{Decision, Verdict};
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;
use crate::simulator::Simulate;
use wasmtime::component::ResourceAny;

/// A policy-learner plugin instance holding one verb's learner.
pub struct PolicyLearner {
    instance: Instance<Guest>,
    learner: ResourceAny,
    generation: u64,
}

impl PolicyLearner {
    /// Instantiates a policy-learner plugin and creates its learner for `signature`.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
        signature: &str,
    ) -> Result<Self, HostError> {
        let mut instance = Instance::<Guest>::new(loaded, sandbox, config)?;
        let learner = instance.call_fallible("learner.create", |g, s| {
            g.learner().call_create(s, signature)
        })?;
        let generation = instance.generation();
        Ok(PolicyLearner {
            instance,
            learner,
            generation,
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    /// The simulator the plugin's `simulator` imports reach.
    pub fn set_simulator(&mut self, simulator: Box<dyn Simulate>) {
        self.instance.set_simulator(simulator);
    }

    fn learner(&self, call: &str) -> Result<ResourceAny, HostError> {
        if self.generation != self.instance.generation() {
            return Err(HostError::Plugin {
                plugin: self.instance.name().to_string(),
                call: call.to_string(),
                message: "the learner was lost when the plugin was restarted after a failure"
                    .into(),
            });
        }
        Ok(self.learner)
    }

    /// Learns from one labelled trace of `task` run with `seed`.
    pub fn learn(
        &mut self,
        trace: &[Vec<u32>],
        verdict: Verdict,
        task: u32,
        seed: u64,
        end: Option<u32>,
    ) -> Result<(), HostError> {
        let r = self.learner("learner.learn")?;
        let trace = trace.to_vec();
        self.instance.call_fallible("learner.learn", |g, s| {
            g.learner()
                .call_learn(s, r, &trace, verdict, task, seed, end)
        })
    }

    /// The action at step `step` of an execution.
    pub fn decide(
        &mut self,
        task: u32,
        history: &[u32],
        step: u32,
        seed: u64,
    ) -> Result<Decision, HostError> {
        let r = self.learner("learner.decide")?;
        let history = history.to_vec();
        self.instance.call_fallible("learner.decide", |g, s| {
            g.learner().call_decide(s, r, task, &history, step, seed)
        })
    }

    /// The size of what was learned.
    pub fn size(&mut self) -> Result<u32, HostError> {
        let r = self.learner("learner.size")?;
        self.instance
            .call("learner.size", |g, s| g.learner().call_size(s, r))
    }
}
