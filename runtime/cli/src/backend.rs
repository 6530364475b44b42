//! Where verb models live while a command runs: inside the verb-learner plugin (the default:
//! the built-in component or a user's own), or linked natively (`--engine native`, for
//! comparison and for machines without the plugin).
//!
//! Commands speak in role-level propositions; this layer interns them and, for the plugin,
//! declares them once and passes per-step sets as bitsets.

use anyhow::{anyhow, Result};
use enact_host::learner::Declarations;
use enact_host::learner::{Label as WLabel, UpdateEffect as WEffect};
use enact_host::{Runtime, Sandbox, VerbHandle, VerbLearner};
use enact_vfsm::{
    compose, dot, ActiveSet, BitSet, Definition, Label, Learner, Outcome, Proposition, Signature,
    UpdateEffect, VerbModel,
};
use std::collections::HashMap;
use std::path::Path;

/// Which verb learner a command uses.
#[derive(Clone, Debug)]
pub enum EngineChoice {
    /// The built-in verb-learner component.
    Builtin,
    /// A verb-learner component from a file.
    File(std::path::PathBuf),
    /// The verb model linked into the binary.
    Native,
}

/// A verb held by [`Verbs`].
pub type VerbId = usize;

struct PluginVerb {
    handle: VerbHandle,
    signature: Signature,
    /// Propositions as the host numbers them; the plugin knows them once declared.
    declarations: Declarations,
}

enum Store {
    Native {
        models: Vec<VerbModel>,
        /// How the verbs created here learn.
        learning: Learner,
    },
    Plugin {
        // The runtime must outlive the learner's instance.
        learner: Box<VerbLearner>,
        _runtime: Box<Runtime>,
        verbs: Vec<PluginVerb>,
    },
}

/// The verb models of one command.
pub struct Verbs {
    store: Store,
}

impl Verbs {
    /// Opens the chosen engine; new verbs learn with core paths.
    pub fn open(choice: &EngineChoice) -> Result<Verbs> {
        Verbs::open_learning(choice, Learner::Corepath)
    }

    /// Opens the chosen engine; the verbs it creates learn with `learning`.
    pub fn open_learning(choice: &EngineChoice, learning: Learner) -> Result<Verbs> {
        let store = match choice {
            EngineChoice::Native => Store::Native {
                models: Vec::new(),
                learning,
            },
            EngineChoice::Builtin | EngineChoice::File(_) => {
                let runtime = Box::new(Runtime::new()?);
                let loaded = match choice {
                    EngineChoice::File(path) => runtime.load_file(path)?,
                    _ => runtime.load_registered("vfsm-learner")?,
                };
                let settings = vec![("learner".to_string(), learning.to_string())];
                let learner = Box::new(VerbLearner::new(&loaded, Sandbox::default(), settings)?);
                Store::Plugin {
                    learner,
                    _runtime: runtime,
                    verbs: Vec::new(),
                }
            }
        };
        Ok(Verbs { store })
    }

    fn add_plugin_verb(&mut self, handle: VerbHandle) -> Result<VerbId> {
        let Store::Plugin { learner, verbs, .. } = &mut self.store else {
            unreachable!("plugin verbs live in the plugin store");
        };
        let signature = Signature::parse(&learner.signature(handle)?)?;
        verbs.push(PluginVerb {
            handle,
            signature,
            declarations: Declarations::new(),
        });
        Ok(verbs.len() - 1)
    }

    /// A new verb.
    pub fn create(&mut self, signature: &Signature) -> Result<VerbId> {
        match &mut self.store {
            Store::Native { models, learning } => {
                models.push(VerbModel::with_learner(signature.clone(), *learning));
                Ok(models.len() - 1)
            }
            Store::Plugin { learner, .. } => {
                let h = learner.create(&signature.to_string())?;
                self.add_plugin_verb(h)
            }
        }
    }

    /// A verb from its saved form.
    pub fn load(&mut self, saved: &str) -> Result<VerbId> {
        match &mut self.store {
            Store::Native { models, .. } => {
                models.push(VerbModel::from_json(saved)?);
                Ok(models.len() - 1)
            }
            Store::Plugin { learner, .. } => {
                let h = learner.load(saved)?;
                self.add_plugin_verb(h)
            }
        }
    }

    /// The saved form.
    pub fn save(&mut self, v: VerbId) -> Result<String> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => models[v].to_json(),
            Store::Plugin { learner, verbs, .. } => learner.save(verbs[v].handle)?,
        })
    }

    /// The verb's signature.
    pub fn signature(&self, v: VerbId) -> &Signature {
        match &self.store {
            Store::Native { models, .. } => models[v].signature(),
            Store::Plugin { verbs, .. } => &verbs[v].signature,
        }
    }

    /// Interns propositions for a plugin verb and declares any new ones; returns the bitset.
    fn plugin_set(
        learner: &mut VerbLearner,
        verb: &mut PluginVerb,
        props: &[Proposition],
    ) -> Result<BitSet> {
        let set = verb.declarations.set(props)?;
        verb.declarations.sync(learner, verb.handle)?;
        Ok(set)
    }

    /// Algorithm 1 on one labelled trace of role-level propositions.
    pub fn learn(
        &mut self,
        v: VerbId,
        trace: &[Vec<Proposition>],
        l: Label,
    ) -> Result<UpdateEffect> {
        match &mut self.store {
            Store::Native { models, .. } => {
                let model = &mut models[v];
                let sets = trace
                    .iter()
                    .map(|step| {
                        step.iter()
                            .map(|p| model.intern(p.clone()))
                            .collect::<Result<BitSet, _>>()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(model.update(enact_vfsm::Trace::new(sets), l)?)
            }
            Store::Plugin { learner, verbs, .. } => {
                let verb = &mut verbs[v];
                let words = trace
                    .iter()
                    .map(|step| Ok(Self::plugin_set(learner, verb, step)?.words().to_vec()))
                    .collect::<Result<Vec<_>>>()?;
                Ok(
                    match learner.update(verb.handle, &words, WLabel::from(l))? {
                        WEffect::Explained => UpdateEffect::Explained,
                        WEffect::Added(n) => UpdateEffect::Added {
                            replaced: n as usize,
                        },
                        WEffect::StoredIncomplete => UpdateEffect::StoredIncomplete,
                        WEffect::IgnoredEmpty => UpdateEffect::IgnoredEmpty,
                    },
                )
            }
        }
    }

    /// The machine's number of states.
    pub fn state_count(&mut self, v: VerbId) -> Result<usize> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => models[v].machine().state_count(),
            Store::Plugin { learner, verbs, .. } => {
                learner.summary(verbs[v].handle)?.states as usize
            }
        })
    }

    /// The active set before any observation.
    pub fn initial(&mut self, v: VerbId) -> Result<Vec<u32>> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => models[v].machine().initial().to_vec(),
            Store::Plugin { learner, verbs, .. } => learner.initial(verbs[v].handle)?,
        })
    }

    /// One tracking step on a relational state. (Callers skip repeated states.)
    pub fn step(
        &mut self,
        v: VerbId,
        active: &[u32],
        observed: &[Proposition],
    ) -> Result<Vec<u32>> {
        match &mut self.store {
            Store::Native { models, .. } => {
                let model = &models[v];
                let set: BitSet = observed
                    .iter()
                    .filter_map(|p| model.table().lookup(p))
                    .collect();
                let active: ActiveSet = active.iter().copied().collect();
                Ok(model
                    .machine()
                    .step(&active, &set, model.match_mode())
                    .to_vec())
            }
            Store::Plugin { learner, verbs, .. } => {
                let verb = &mut verbs[v];
                let set = Self::plugin_set(learner, verb, observed)?;
                Ok(learner.step(verb.handle, active, set.words())?)
            }
        }
    }

    /// The outcome of an active set.
    pub fn outcome(&mut self, v: VerbId, active: &[u32]) -> Result<Outcome> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => models[v].machine().outcome(active),
            Store::Plugin { learner, verbs, .. } => {
                learner.outcome(verbs[v].handle, active)?.into()
            }
        })
    }

    /// Φ of an active set.
    pub fn heuristic(&mut self, v: VerbId, active: &[u32]) -> Result<Option<u32>> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => models[v].machine().heuristic(active),
            Store::Plugin { learner, verbs, .. } => learner.heuristic(verbs[v].handle, active)?,
        })
    }

    /// A verb defined from others.
    pub fn compose(&mut self, definition: &str, parts: &[VerbId]) -> Result<VerbId> {
        match &mut self.store {
            Store::Native { models, .. } => {
                let def = Definition::parse(definition)?;
                let by_name: HashMap<String, VerbModel> = parts
                    .iter()
                    .map(|&p| (models[p].signature().name.clone(), models[p].clone()))
                    .collect();
                models.push(compose(&def, &by_name)?);
                Ok(models.len() - 1)
            }
            Store::Plugin { learner, verbs, .. } => {
                let handles: Vec<VerbHandle> = parts.iter().map(|&p| verbs[p].handle).collect();
                let h = learner.compose(definition, &handles)?;
                self.add_plugin_verb(h)
            }
        }
    }

    /// The machine in DOT.
    pub fn dot(&mut self, v: VerbId) -> Result<String> {
        Ok(match &mut self.store {
            Store::Native { models, .. } => dot::to_dot(&models[v]),
            Store::Plugin { learner, verbs, .. } => learner.dot(verbs[v].handle)?,
        })
    }
}

/// Parses role-level proposition strings against a signature.
pub fn propositions(
    signature: &Signature,
    strings: &[String],
) -> Result<Vec<Proposition>, enact_vfsm::VfsmError> {
    strings
        .iter()
        .map(|s| signature.proposition(&enact_vfsm::Atom::parse(s)?))
        .collect()
}

/// Loads a model file into `verbs`, naming the file in any error.
pub fn load_file(verbs: &mut Verbs, path: &Path) -> Result<VerbId> {
    let mut text = crate::files::read(path)?;
    // A lexicon's own file holds its model (or, composed, its definition): hand over the model.
    if crate::files::is_lexicon_file(&text) {
        text = crate::files::lexicon_model(path, &text)?.to_json();
    }
    verbs
        .load(&text)
        .map_err(|e| anyhow!("{}: {e:#}", path.display()))
}
