//! The VFSM verb learner component: `enact-vfsm` behind the `verb-learner` world.
//!
//! Each `verb` resource owns a model and the map from the host's declared propositions to the
//! model's own proposition indices, so index sets from the host are translated bit by bit.

use enact_plugin_sdk::verb_learner::enact::plugin::types::PluginError;
use enact_plugin_sdk::verb_learner::exports::enact::plugin::verb_learner::{
    Guest, GuestVerb, Label, Outcome, Proposition, Summary, Tracked, UpdateEffect, Verb, VerbBorrow,
};
use enact_plugin_sdk::{config, index_set};
use enact_vfsm::{
    compose, dot, ActiveSet, BitSet, Definition, Trace, UpdateEffect as Effect, VerbModel,
};
use std::cell::{Cell, RefCell};
use std::collections::HashMap;

struct Learner;

thread_local! {
    /// How the verbs this instance creates learn (the `learner` setting: `corepath`,
    /// `signature` or `signature:THRESHOLD`).
    static LEARNING: Cell<enact_vfsm::Learner> = const { Cell::new(enact_vfsm::Learner::Corepath) };
}

/// One verb: its model and the declared-proposition map.
struct VerbState {
    model: RefCell<VerbModel>,
    /// `declared[i]` is the model's index of the host's proposition `i`.
    declared: RefCell<Vec<u32>>,
    /// Whether `declared` maps every index to itself (the usual case for a verb the host
    /// created), so index sets can be taken word for word.
    identity: std::cell::Cell<bool>,
}

fn invalid(e: impl ToString) -> PluginError {
    PluginError::InvalidInput(e.to_string())
}

impl VerbState {
    fn new(model: VerbModel) -> Self {
        VerbState {
            model: RefCell::new(model),
            declared: RefCell::new(Vec::new()),
            identity: std::cell::Cell::new(true),
        }
    }

    fn translate(&self, words: &[u64]) -> BitSet {
        let declared = self.declared.borrow();
        if self.identity.get() {
            // Word for word, the undeclared propositions dropped.
            return BitSet::from_words_below(words, declared.len());
        }
        Self::renumbered(words, &declared)
    }

    /// The model's set for a set in the host's numbering; undeclared indices are dropped.
    fn renumbered(words: &[u64], declared: &[u32]) -> BitSet {
        index_set::iter(words)
            .filter_map(|i| declared.get(i as usize).copied())
            .collect()
    }

    fn active(list: &[u32]) -> ActiveSet {
        let mut a: ActiveSet = list.iter().copied().collect();
        a.sort_unstable();
        a.dedup();
        a
    }

    /// Active states from the host must name states of this machine.
    fn checked_active(&self, list: &[u32]) -> ActiveSet {
        let n = self.model.borrow().machine().state_count() as u32;
        Self::active(&list.iter().copied().filter(|&s| s < n).collect::<Vec<_>>())
    }

    /// The active states after one observation in the host's numbering (`step` and `advance`).
    fn stepped(&self, active: &[u32], observed: &[u64]) -> ActiveSet {
        let model = self.model.borrow();
        model.machine().step(
            &self.checked_active(active),
            &self.translate(observed),
            model.match_mode(),
        )
    }
}

impl GuestVerb for VerbState {
    fn create(signature: String) -> Result<Verb, PluginError> {
        let sig = enact_vfsm::Signature::parse(&signature).map_err(invalid)?;
        Ok(Verb::new(VerbState::new(VerbModel::with_learner(
            sig,
            LEARNING.get(),
        ))))
    }

    fn load(saved: String) -> Result<Verb, PluginError> {
        let model = VerbModel::from_json(&saved).map_err(invalid)?;
        Ok(Verb::new(VerbState::new(model)))
    }

    fn save(&self) -> String {
        self.model.borrow().to_json()
    }

    fn signature(&self) -> String {
        self.model.borrow().signature().to_string()
    }

    fn declare(&self, propositions: Vec<Proposition>) -> Result<(), PluginError> {
        let mut model = self.model.borrow_mut();
        let map = propositions
            .into_iter()
            .map(|p| {
                model
                    .intern(enact_vfsm::Proposition {
                        predicate: p.predicate,
                        roles: p.roles,
                    })
                    .map_err(invalid)
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.identity
            .set(map.iter().enumerate().all(|(i, &m)| i as u32 == m));
        *self.declared.borrow_mut() = map;
        Ok(())
    }

    fn update(&self, trace: Vec<Vec<u64>>, label: Label) -> Result<UpdateEffect, PluginError> {
        let trace = Trace::new(trace.iter().map(|w| self.translate(w)));
        let label = enact_vfsm::Label::from(label);
        let effect = self
            .model
            .borrow_mut()
            .update(trace, label)
            .map_err(invalid)?;
        Ok(match effect {
            Effect::Explained => UpdateEffect::Explained,
            Effect::Added { replaced } => UpdateEffect::Added(replaced as u32),
            Effect::StoredIncomplete => UpdateEffect::StoredIncomplete,
            Effect::IgnoredEmpty => UpdateEffect::IgnoredEmpty,
        })
    }

    fn summary(&self) -> Summary {
        let model = self.model.borrow();
        let ex = model.examples();
        Summary {
            states: model.machine().state_count() as u32,
            edges: model.machine().edge_count() as u32,
            positive: ex.positive.len() as u32,
            negative: ex.negative.len() as u32,
            incomplete: ex.incomplete.len() as u32,
        }
    }

    fn initial(&self) -> Vec<u32> {
        self.model.borrow().machine().initial().to_vec()
    }

    fn step(&self, active: Vec<u32>, observed: Vec<u64>) -> Vec<u32> {
        self.stepped(&active, &observed).to_vec()
    }

    fn outcome(&self, active: Vec<u32>) -> Outcome {
        Outcome::from(
            self.model
                .borrow()
                .machine()
                .outcome(&self.checked_active(&active)),
        )
    }

    fn heuristic(&self, active: Vec<u32>) -> Option<u32> {
        self.model
            .borrow()
            .machine()
            .heuristic(&self.checked_active(&active))
    }

    fn advance(&self, active: Vec<u32>, observed: Vec<u64>) -> Tracked {
        let active = self.stepped(&active, &observed);
        let model = self.model.borrow();
        let machine = model.machine();
        Tracked {
            outcome: Outcome::from(machine.outcome(&active)),
            heuristic: machine.heuristic(&active),
            active: active.to_vec(),
        }
    }

    fn run(&self, states: Vec<u64>, stride: u32) -> Outcome {
        let model = self.model.borrow();
        let declared = self.declared.borrow();
        let stride = stride as usize;
        // Decided once for the whole trace: this is the hot path of tracking.
        if self.identity.get() {
            // Word for word, the undeclared propositions dropped.
            let mut tracker = model.tracker().ignoring_from(declared.len());
            tracker.observe_stream(&states, stride);
            Outcome::from(tracker.outcome())
        } else {
            let mut tracker = model.tracker();
            if stride > 0 {
                let chunks = states.chunks(stride);
                chunks.for_each(|words| tracker.observe(&Self::renumbered(words, &declared)));
            }
            Outcome::from(tracker.outcome())
        }
    }

    fn dot(&self) -> String {
        dot::to_dot(&self.model.borrow())
    }
}

impl Guest for Learner {
    type Verb = VerbState;

    fn init(settings: Vec<(String, String)>) -> Result<(), PluginError> {
        config::only(&settings, &["learner"]).map_err(PluginError::InvalidConfig)?;
        if let Some((_, text)) = settings.iter().find(|(k, _)| k == "learner") {
            let learner = enact_vfsm::Learner::parse(text).map_err(PluginError::InvalidConfig)?;
            LEARNING.set(learner);
        }
        Ok(())
    }

    fn compose(definition: String, parts: Vec<VerbBorrow<'_>>) -> Result<Verb, PluginError> {
        let def = Definition::parse(&definition).map_err(invalid)?;
        let models: HashMap<String, VerbModel> = parts
            .iter()
            .map(|p| {
                let m = p.get::<VerbState>().model.borrow().clone();
                (m.signature().name.clone(), m)
            })
            .collect();
        let model = compose(&def, &models).map_err(invalid)?;
        Ok(Verb::new(VerbState::new(model)))
    }
}

enact_plugin_sdk::verb_learner::export_verb_learner!(Learner);
