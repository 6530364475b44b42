//! Verb-learner components behind the executor's [`VerbMachine`]: the built-in VFSM learner,
//! a baseline's, or a user's.

use crate::plugin;
use enact_exec::{ExecError, VerbMachine};
use enact_host::learner::{Declarations, Label as WLabel};
use enact_host::{VerbHandle, VerbLearner};
use enact_vfsm::{ActiveSet, BitSet, Label, Outcome, Proposition, Signature};
use std::collections::HashMap;
use std::sync::Mutex;

struct Held {
    learner: VerbLearner,
    verb: VerbHandle,
    declarations: Declarations,
    /// What `verb.advance` answered, by its arguments. Tracking is pure (the contract), so a
    /// search that observes the same relational state from the same active set again, as
    /// every UCT simulation through a stage does, is answered here instead of by a call
    /// into the component. Emptied when the verb learns.
    advanced: HashMap<(ActiveSet, BitSet), Advanced, rustc_hash::FxBuildHasher>,
}

/// The active set a tracking step reaches, its outcome and its Φ.
type Advanced = (ActiveSet, Outcome, Option<u32>);

/// The most answers [`Held::advanced`] keeps (some 100 B each) before it starts again.
const ADVANCED_LIMIT: usize = 100_000;

/// A verb held by a verb-learner component. Propositions are numbered on the host and
/// declared to the component before it is asked to track.
pub struct ComponentVerb {
    signature: Signature,
    held: Mutex<Held>,
}

impl ComponentVerb {
    /// Loads a saved verb model into a verb-learner component.
    pub fn load(mut learner: VerbLearner, saved: &str) -> Result<ComponentVerb, ExecError> {
        let verb = learner.load(saved).map_err(plugin)?;
        let signature = Signature::parse(&learner.signature(verb).map_err(plugin)?)?;
        Ok(ComponentVerb {
            signature,
            held: Mutex::new(Held {
                learner,
                verb,
                declarations: Declarations::new(),
                advanced: HashMap::default(),
            }),
        })
    }

    /// Algorithm 1 inside the component, on one labelled trace of role-level proposition
    /// strings (one list per step).
    pub fn learn<S: AsRef<str>>(&self, states: &[Vec<S>], label: Label) -> Result<(), ExecError> {
        let mut h = self.held();
        let sets = states
            .iter()
            .map(|s| h.declarations.parse_state(s, &self.signature))
            .collect::<Result<Vec<_>, _>>()?;
        drop(h);
        let mut h = self.declared()?;
        let verb = h.verb;
        let words: Vec<Vec<u64>> = sets.iter().map(|s| s.words().to_vec()).collect();
        let label = WLabel::from(label);
        h.learner.update(verb, &words, label).map_err(plugin)?;
        h.advanced.clear();
        Ok(())
    }

    /// The component's saved form of the verb (the `enact.verb-model` JSON).
    pub fn save(&self) -> Result<String, ExecError> {
        let mut h = self.held();
        let verb = h.verb;
        h.learner.save(verb).map_err(plugin)
    }

    /// The number of machine states.
    pub fn state_count(&self) -> Result<usize, ExecError> {
        let mut h = self.held();
        let verb = h.verb;
        Ok(h.learner.summary(verb).map_err(plugin)?.states as usize)
    }

    fn held(&self) -> std::sync::MutexGuard<'_, Held> {
        // A poisoned lock means a panic mid-call elsewhere; the table stays consistent.
        self.held.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn declared(&self) -> Result<std::sync::MutexGuard<'_, Held>, ExecError> {
        let mut h = self.held();
        let Held {
            learner,
            verb,
            declarations,
            ..
        } = &mut *h;
        declarations.sync(learner, *verb).map_err(plugin)?;
        Ok(h)
    }
}

impl VerbMachine for ComponentVerb {
    fn signature(&self) -> &Signature {
        &self.signature
    }
    fn proposition(&self, p: &Proposition) -> Option<u32> {
        // Every proposition the run can show is numbered; the component ignores those its
        // model never mentions.
        self.held().declarations.intern(p.clone()).ok()
    }
    fn render(&self, relational: &BitSet) -> Vec<String> {
        self.held()
            .declarations
            .table()
            .render_set(relational, &self.signature)
    }
    fn initial(&self) -> Result<ActiveSet, ExecError> {
        let mut h = self.declared()?;
        let verb = h.verb;
        Ok(h.learner
            .initial(verb)
            .map_err(plugin)?
            .into_iter()
            .collect())
    }
    fn step(&self, active: &[u32], observed: &BitSet) -> Result<ActiveSet, ExecError> {
        let mut h = self.declared()?;
        let verb = h.verb;
        Ok(h.learner
            .step(verb, active, observed.words())
            .map_err(plugin)?
            .into_iter()
            .collect())
    }
    fn outcome(&self, active: &[u32]) -> Result<Outcome, ExecError> {
        let mut h = self.declared()?;
        let verb = h.verb;
        Ok(h.learner.outcome(verb, active).map_err(plugin)?.into())
    }
    fn heuristic(&self, active: &[u32]) -> Result<Option<u32>, ExecError> {
        let mut h = self.declared()?;
        let verb = h.verb;
        h.learner.heuristic(verb, active).map_err(plugin)
    }
    fn advance(
        &self,
        active: &[u32],
        observed: &BitSet,
    ) -> Result<(ActiveSet, Outcome, Option<u32>), ExecError> {
        let mut h = self.declared()?;
        let key = (ActiveSet::from_slice(active), observed.clone());
        if let Some(known) = h.advanced.get(&key) {
            return Ok(known.clone());
        }
        let verb = h.verb;
        let tracked = h
            .learner
            .advance(verb, active, observed.words())
            .map_err(plugin)?;
        let answer: Advanced = (
            tracked.active.into_iter().collect(),
            tracked.outcome.into(),
            tracked.heuristic,
        );
        if h.advanced.len() >= ADVANCED_LIMIT {
            h.advanced.clear();
        }
        h.advanced.insert(key, answer.clone());
        Ok(answer)
    }
}
