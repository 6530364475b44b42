//! A verb-learner plugin, called through typed methods.

use crate::bindings::exports::enact::plugin::verb_learner::Guest;
pub use crate::bindings::exports::enact::plugin::verb_learner::{
    Label, Outcome, Proposition, Summary, Tracked, UpdateEffect,
};
use crate::error::HostError;
use crate::instance::{Instance, Loaded};
use crate::sandbox::Sandbox;
use wasmtime::component::ResourceAny;

/// A verb held by a [`VerbLearner`] plugin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VerbHandle {
    index: usize,
    generation: u64,
}

/// A verb-learner plugin instance and the verbs it holds.
pub struct VerbLearner {
    instance: Instance<Guest>,
    verbs: Vec<Option<ResourceAny>>,
}

impl VerbLearner {
    /// Instantiates a verb-learner plugin.
    pub fn new(
        loaded: &Loaded,
        sandbox: Sandbox,
        config: Vec<(String, String)>,
    ) -> Result<Self, HostError> {
        Ok(VerbLearner {
            instance: Instance::new(loaded, sandbox, config)?,
            verbs: Vec::new(),
        })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.instance.name()
    }

    fn add(&mut self, r: ResourceAny) -> VerbHandle {
        self.verbs.push(Some(r));
        VerbHandle {
            index: self.verbs.len() - 1,
            generation: self.instance.generation(),
        }
    }

    fn resource(&self, v: VerbHandle, call: &str) -> Result<ResourceAny, HostError> {
        let gone = |why: &str| HostError::Plugin {
            plugin: self.instance.name().to_string(),
            call: call.to_string(),
            message: why.to_string(),
        };
        if v.generation != self.instance.generation() {
            return Err(gone(
                "the verb was lost when the plugin was restarted after a failure",
            ));
        }
        self.verbs
            .get(v.index)
            .copied()
            .flatten()
            .ok_or_else(|| gone("the verb was already dropped"))
    }

    /// A new verb from a signature such as `go(Robot,Target)`.
    pub fn create(&mut self, signature: &str) -> Result<VerbHandle, HostError> {
        let r = self
            .instance
            .call_fallible("verb.create", |g, s| g.verb().call_create(s, signature))?;
        Ok(self.add(r))
    }

    /// A verb from its saved form.
    pub fn load(&mut self, saved: &str) -> Result<VerbHandle, HostError> {
        let r = self
            .instance
            .call_fallible("verb.load", |g, s| g.verb().call_load(s, saved))?;
        Ok(self.add(r))
    }

    /// The saved form.
    pub fn save(&mut self, v: VerbHandle) -> Result<String, HostError> {
        let r = self.resource(v, "verb.save")?;
        self.instance
            .call("verb.save", |g, s| g.verb().call_save(s, r))
    }

    /// The signature.
    pub fn signature(&mut self, v: VerbHandle) -> Result<String, HostError> {
        let r = self.resource(v, "verb.signature")?;
        self.instance
            .call("verb.signature", |g, s| g.verb().call_signature(s, r))
    }

    /// Declares the propositions that later index sets refer to.
    pub fn declare(&mut self, v: VerbHandle, props: &[Proposition]) -> Result<(), HostError> {
        let r = self.resource(v, "verb.declare")?;
        self.instance
            .call_fallible("verb.declare", |g, s| g.verb().call_declare(s, r, props))
    }

    /// Algorithm 1 on one labelled trace.
    pub fn update(
        &mut self,
        v: VerbHandle,
        trace: &[Vec<u64>],
        label: Label,
    ) -> Result<UpdateEffect, HostError> {
        let r = self.resource(v, "verb.update")?;
        self.instance.call_fallible("verb.update", |g, s| {
            g.verb().call_update(s, r, trace, label)
        })
    }

    /// Sizes of the model.
    pub fn summary(&mut self, v: VerbHandle) -> Result<Summary, HostError> {
        let r = self.resource(v, "verb.summary")?;
        self.instance
            .call("verb.summary", |g, s| g.verb().call_summary(s, r))
    }

    /// The initial active set.
    pub fn initial(&mut self, v: VerbHandle) -> Result<Vec<u32>, HostError> {
        let r = self.resource(v, "verb.initial")?;
        self.instance
            .call("verb.initial", |g, s| g.verb().call_initial(s, r))
    }

    /// One tracking step.
    pub fn step(
        &mut self,
        v: VerbHandle,
        active: &[u32],
        observed: &[u64],
    ) -> Result<Vec<u32>, HostError> {
        let r = self.resource(v, "verb.step")?;
        self.instance.call("verb.step", |g, s| {
            g.verb().call_step(s, r, active, &observed.to_vec())
        })
    }

    /// The outcome of an active set.
    pub fn outcome(&mut self, v: VerbHandle, active: &[u32]) -> Result<Outcome, HostError> {
        let r = self.resource(v, "verb.outcome")?;
        self.instance
            .call("verb.outcome", |g, s| g.verb().call_outcome(s, r, active))
    }

    /// Φ of an active set (`None` is infinite).
    pub fn heuristic(&mut self, v: VerbHandle, active: &[u32]) -> Result<Option<u32>, HostError> {
        let r = self.resource(v, "verb.heuristic")?;
        self.instance.call("verb.heuristic", |g, s| {
            g.verb().call_heuristic(s, r, active)
        })
    }

    /// One tracking step with the outcome and Φ of its result, in one call.
    pub fn advance(
        &mut self,
        v: VerbHandle,
        active: &[u32],
        observed: &[u64],
    ) -> Result<Tracked, HostError> {
        let r = self.resource(v, "verb.advance")?;
        self.instance.call("verb.advance", |g, s| {
            g.verb().call_advance(s, r, active, &observed.to_vec())
        })
    }

    /// Tracks a whole trace in one call; the trace is packed into one list (see [`pack`]).
    pub fn run(
        &mut self,
        v: VerbHandle,
        states: &[u64],
        stride: u32,
    ) -> Result<Outcome, HostError> {
        let r = self.resource(v, "verb.run")?;
        self.instance
            .call("verb.run", |g, s| g.verb().call_run(s, r, states, stride))
    }

    /// The machine in DOT.
    pub fn dot(&mut self, v: VerbHandle) -> Result<String, HostError> {
        let r = self.resource(v, "verb.dot")?;
        self.instance
            .call("verb.dot", |g, s| g.verb().call_dot(s, r))
    }

    /// A verb defined from others.
    pub fn compose(
        &mut self,
        definition: &str,
        parts: &[VerbHandle],
    ) -> Result<VerbHandle, HostError> {
        let resources = parts
            .iter()
            .map(|&p| self.resource(p, "compose"))
            .collect::<Result<Vec<_>, _>>()?;
        let r = self
            .instance
            .call_fallible("compose", |g, s| g.call_compose(s, definition, &resources))?;
        Ok(self.add(r))
    }

    /// Frees a verb in the plugin.
    pub fn drop_verb(&mut self, v: VerbHandle) -> Result<(), HostError> {
        let r = self.resource(v, "verb.drop")?;
        self.verbs[v.index] = None;
        self.instance.call("verb.drop", |_, s| r.resource_drop(s))
    }
}

/// Packs index sets into one list with a common stride, for [`VerbLearner::run`].
pub fn pack(states: &[Vec<u64>]) -> (Vec<u64>, u32) {
    let stride = states.iter().map(Vec::len).max().unwrap_or(0).max(1);
    let mut out = vec![0u64; stride * states.len()];
    for (i, s) in states.iter().enumerate() {
        out[i * stride..i * stride + s.len()].copy_from_slice(s);
    }
    (out, stride as u32)
}

/// Numbers role-level propositions on the host and declares them to a verb held by a
/// verb-learner plugin, so that per-step sets cross the boundary as bitsets.
#[derive(Clone, Debug, Default)]
pub struct Declarations {
    table: enact_vfsm::PropositionTable,
    declared: usize,
}

impl Declarations {
    /// No propositions yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The host's numbering.
    pub fn table(&self) -> &enact_vfsm::PropositionTable {
        &self.table
    }

    /// The index of a proposition, numbering it if new.
    pub fn intern(&mut self, p: enact_vfsm::Proposition) -> Result<u32, enact_vfsm::VfsmError> {
        self.table.intern(p)
    }

    /// The bitset of a relational state, numbering new propositions.
    pub fn set(
        &mut self,
        props: &[enact_vfsm::Proposition],
    ) -> Result<enact_vfsm::BitSet, enact_vfsm::VfsmError> {
        props.iter().map(|p| self.table.intern(p.clone())).collect()
    }

    /// The bitset of a relational state given as proposition strings over `signature`'s roles,
    /// numbering new propositions.
    pub fn parse_state<S: AsRef<str>>(
        &mut self,
        props: &[S],
        signature: &enact_vfsm::Signature,
    ) -> Result<enact_vfsm::BitSet, enact_vfsm::VfsmError> {
        self.table.parse_state(props, signature)
    }

    /// Declares the numbering to the plugin's verb if it grew since the last declaration.
    pub fn sync(&mut self, learner: &mut VerbLearner, verb: VerbHandle) -> Result<(), HostError> {
        if self.table.len() > self.declared {
            let all: Vec<Proposition> = self
                .table
                .propositions()
                .iter()
                .map(|p| Proposition {
                    predicate: p.predicate.clone(),
                    roles: p.roles.clone(),
                })
                .collect();
            learner.declare(verb, &all)?;
            self.declared = self.table.len();
        }
        Ok(())
    }
}
