//! A method: a way to learn a verb from labelled traces and to carry it out. The VFSM of the
//! paper; the two baselines of Section VI implement it in [`crate::baselines`] (which uses this
//! module, never the reverse).

use crate::scenarios::Task;
use crate::teacher::{execute_native, planner_for};
use crate::TeachError;
use enact_components::ComponentVerb;
use enact_exec::{Execution, VerbMachine};
use enact_host::{Sandbox, VerbLearner};
use enact_vfsm::{compose, Definition, Label, Signature, VerbModel};
use enact_worlds::WorldKind;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;

/// The methods of Figure 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum MethodKind {
    /// The verb finite state machine (Algorithm 1), planned with A* or UCT.
    Vfsm,
    /// The same machine learned by the original's `signature` learner
    /// ([`enact_vfsm::signature`], pruning at 0.8).
    #[serde(rename = "vfsm-signature")]
    VfsmSignature,
    /// The maximum-likelihood model after Kollar et al. 2010.
    Ml,
    /// Apprenticeship learning by inverse RL (Abbeel & Ng 2004), demonstrations padded with
    /// the agent waiting where they end.
    Irl,
    /// The same without padding.
    #[serde(rename = "irl-unpadded")]
    IrlUnpadded,
}

impl MethodKind {
    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            MethodKind::Vfsm => "vfsm",
            MethodKind::VfsmSignature => "vfsm-signature",
            MethodKind::Ml => "ml",
            MethodKind::Irl => "irl",
            MethodKind::IrlUnpadded => "irl-unpadded",
        }
    }

    /// Parses `vfsm`, `vfsm-signature`, `ml`, `irl` or `irl-unpadded`.
    pub fn parse(text: &str) -> Result<MethodKind, TeachError> {
        match text {
            "vfsm" => Ok(MethodKind::Vfsm),
            "vfsm-signature" => Ok(MethodKind::VfsmSignature),
            "ml" => Ok(MethodKind::Ml),
            "irl" => Ok(MethodKind::Irl),
            "irl-unpadded" => Ok(MethodKind::IrlUnpadded),
            other => Err(TeachError::UnknownMethod(other.to_string())),
        }
    }
}

/// The process's one plugin runtime, shared by every component learner (the VFSM's and the
/// baselines').
pub(crate) fn runtime() -> Result<&'static enact_host::Runtime, TeachError> {
    type Shared = Result<enact_host::Runtime, std::sync::Arc<enact_host::HostError>>;
    static RUNTIME: std::sync::OnceLock<Shared> = std::sync::OnceLock::new();
    RUNTIME
        .get_or_init(|| enact_host::Runtime::new().map_err(std::sync::Arc::new))
        .as_ref()
        .map_err(|e| TeachError::Runtime(e.clone()))
}

/// One labelled trace and where it came from.
pub struct Example<'a> {
    /// The role-level relational state at each step (uncompressed).
    pub states: &'a [Vec<String>],
    /// The teacher's label.
    pub label: Label,
    /// A demonstration by the teacher (else the agent's own execution).
    pub demonstration: bool,
    /// The scenario it happened in.
    pub task: &'a Task,
    /// The run's seed.
    pub seed: u64,
    /// The world state at its end, if known.
    pub end_state: Option<&'a [f64]>,
}

/// A way to learn and execute one verb.
pub trait Method: Send {
    /// Which method this is.
    fn kind(&self) -> MethodKind;
    /// The verb.
    fn signature(&self) -> &Signature;
    /// Learns from one labelled trace.
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError>;
    /// Carries the verb out in a task.
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError>;
    /// The size of what was learned (machine states for the VFSM, parameters otherwise).
    fn size(&self) -> usize;
    /// The VFSM, if this method is one linked natively (composition needs it).
    fn as_vfsm(&self) -> Option<&Vfsm> {
        None
    }
    /// The learned verb model, for a method that learns one (the lexicon saves it).
    fn model(&self) -> Result<Option<VerbModel>, TeachError> {
        Ok(None)
    }
}

/// The VFSM method.
pub struct Vfsm {
    world: WorldKind,
    model: Arc<VerbModel>,
}

impl Vfsm {
    /// A VFSM learner starting from a model (empty or loaded from the lexicon).
    pub fn new(world: WorldKind, model: VerbModel) -> Vfsm {
        Vfsm {
            world,
            model: Arc::new(model),
        }
    }

    /// The current model.
    pub fn model(&self) -> &VerbModel {
        &self.model
    }
}

impl Method for Vfsm {
    fn kind(&self) -> MethodKind {
        match self.model.learner() {
            enact_vfsm::Learner::Corepath => MethodKind::Vfsm,
            enact_vfsm::Learner::Signature { .. } => MethodKind::VfsmSignature,
        }
    }
    fn signature(&self) -> &Signature {
        self.model.signature()
    }
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError> {
        Arc::make_mut(&mut self.model).learn(example.states, example.label)?;
        Ok(())
    }
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError> {
        let verb: Arc<dyn VerbMachine> = self.model.clone();
        let planner = planner_for(self.world, &self.model.signature().name);
        execute_native(task, verb, planner, seed)
    }
    fn size(&self) -> usize {
        self.model.machine().state_count()
    }
    fn as_vfsm(&self) -> Option<&Vfsm> {
        Some(self)
    }
    fn model(&self) -> Result<Option<VerbModel>, TeachError> {
        Ok(Some((*self.model).clone()))
    }
}

/// The VFSM learned and tracked inside the built-in `vfsm-learner` component (the world, the
/// relations and the planner stay native). Gives exactly the native VFSM's episodes (tested).
pub struct ComponentVfsm {
    world: WorldKind,
    verb: Arc<ComponentVerb>,
}

impl ComponentVfsm {
    /// Loads a model (empty or from the lexicon) into a fresh verb-learner component.
    pub fn new(world: WorldKind, model: &VerbModel) -> Result<ComponentVfsm, TeachError> {
        let loaded = runtime()?
            .load_registered("vfsm-learner")
            .map_err(enact_components::plugin)?;
        let learner = VerbLearner::new(&loaded, Sandbox::default(), vec![])
            .map_err(enact_components::plugin)?;
        Ok(ComponentVfsm {
            world,
            verb: Arc::new(ComponentVerb::load(learner, &model.to_json())?),
        })
    }
}

impl Method for ComponentVfsm {
    fn kind(&self) -> MethodKind {
        MethodKind::Vfsm
    }
    fn signature(&self) -> &Signature {
        VerbMachine::signature(self.verb.as_ref())
    }
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError> {
        Ok(self.verb.learn(example.states, example.label)?)
    }
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError> {
        let verb: Arc<dyn VerbMachine> = self.verb.clone();
        let planner = planner_for(self.world, &VerbMachine::signature(self.verb.as_ref()).name);
        execute_native(task, verb, planner, seed)
    }
    fn size(&self) -> usize {
        // A component that cannot answer has no machine worth counting; the next call reports
        // the failure.
        self.verb.state_count().unwrap_or(0)
    }
    fn model(&self) -> Result<Option<VerbModel>, TeachError> {
        Ok(Some(VerbModel::from_json(&self.verb.save()?)?))
    }
}

/// A composed verb built from the current models of the verbs it is defined from.
pub fn composed(
    definition: &str,
    parts: &HashMap<String, VerbModel>,
) -> Result<VerbModel, TeachError> {
    let def = Definition::parse(definition)?;
    Ok(compose(&def, parts)?)
}
