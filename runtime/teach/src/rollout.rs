//! A native simulator of one task (world, relations, lifting under the command's binding, and
//! a cache of simulated steps) for the baselines, and the loop that plays a person's actions
//! into an [`Execution`] like the VFSM's.

use crate::scenarios::Task;
use crate::teacher::HORIZON;
use crate::TeachError;
use enact_exec::combined::Lifting;
use enact_exec::{Execution, NativeRelations, NativeWorld, Relations, StepRecord, WorldSim};
use enact_vfsm::{Binding, BitSet, Outcome, Signature, VerbModel};
use enact_worlds::fluents::GroundFluent;
use enact_worlds::Vocabulary;
use std::collections::HashMap;

/// A task's world, relations and lifting under its command's binding.
pub struct Sim {
    world: NativeWorld,
    relations: NativeRelations,
    vocabulary: Vocabulary,
    fluents: Vec<GroundFluent>,
    lifting: Lifting,
    signature: Signature,
    binding: Binding,
    /// The proposition string of each index of the full lifting.
    names: Vec<String>,
    /// The number of actions.
    pub actions: u32,
    /// The action that waits (`none` in 2D, `stop` in 3D).
    pub idle: u32,
    /// Steps already simulated: (state fingerprint, action, seed) to the moment reached. The
    /// baselines search the same states again and again (replanning every step, evaluating a
    /// policy at every projection iteration), and the world is a pure function of these.
    cache: HashMap<(u64, u32, u64), Moment>,
    deterministic: bool,
}

/// The most steps a simulator remembers.
const CACHE_LIMIT: usize = 200_000;

/// One observed moment: the world state and its lifted relations (indices of [`Sim::names`]).
#[derive(Clone, Debug)]
pub struct Moment {
    /// The world state.
    pub state: Vec<f64>,
    /// The true ground fluents.
    pub fluents: BitSet,
    /// Every lifted proposition.
    pub lifted: BitSet,
}

impl Sim {
    /// The simulator of a task for a verb.
    pub fn new(task: &Task, signature: &Signature) -> Result<Sim, TeachError> {
        let binding = task.binding(signature)?;
        let mut world = NativeWorld::new(task.scenario.clone());
        let vocabulary = world.vocabulary()?;
        let mut relations = NativeRelations::default();
        let fluents = relations.declare(&vocabulary)?;
        // A verb that knows nothing: only the full numbering of the lifting is used.
        let blank = VerbModel::new(signature.clone());
        let lifting = Lifting::new(&fluents, &vocabulary, &blank, &binding);
        let mut names = Vec::new();
        for i in 0.. {
            let one: BitSet = [i].into_iter().collect();
            match lifting.render_full(&one, signature).pop() {
                Some(name) => names.push(name),
                None => break,
            }
        }
        let actions = vocabulary.actions.len() as u32;
        let idle = vocabulary.idle_action();
        Ok(Sim {
            world,
            relations,
            vocabulary,
            fluents,
            lifting,
            signature: signature.clone(),
            binding,
            names,
            actions,
            idle,
            cache: HashMap::new(),
            deterministic: task.scenario.world == enact_worlds::WorldKind::ThreeD,
        })
    }

    /// The proposition string of each lifted index.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The command's binding as `Role=object,...`.
    pub fn binding_text(&self) -> String {
        self.binding.display(&self.signature)
    }

    /// An action's name.
    pub fn action_name(&self, action: u32) -> String {
        self.vocabulary
            .actions
            .get(action as usize)
            .cloned()
            .unwrap_or_else(|| format!("#{action}"))
    }

    /// The start of a run.
    pub fn reset(&mut self, seed: u64) -> Result<Moment, TeachError> {
        let state = self.world.reset(seed)?;
        let fluents = self.relations.extract(None, &state)?;
        Ok(Moment {
            lifted: self.lifting.lift_full(&fluents),
            state,
            fluents,
        })
    }

    /// A moment at a given world state (no previous state: change relations are absent).
    pub fn moment_at(&mut self, state: &[f64]) -> Result<Moment, TeachError> {
        let fluents = self.relations.extract(None, state)?;
        Ok(Moment {
            lifted: self.lifting.lift_full(&fluents),
            state: state.to_vec(),
            fluents,
        })
    }

    /// One action from a moment.
    pub fn step(&mut self, from: &Moment, action: u32, seed: u64) -> Result<Moment, TeachError> {
        // The deterministic world ignores the seed, so every seed shares one entry.
        let key = (
            fingerprint(&from.state),
            action,
            if self.deterministic { 0 } else { seed },
        );
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        let state = self.world.step(&from.state, action, seed)?;
        let fluents = self.relations.extract(Some(&from.state), &state)?;
        let moment = Moment {
            lifted: self.lifting.lift_full(&fluents),
            state,
            fluents,
        };
        if self.cache.len() >= CACHE_LIMIT {
            self.cache.clear();
        }
        self.cache.insert(key, moment.clone());
        Ok(moment)
    }

    /// A new execution record starting at `start`.
    pub fn start_execution(&self, seed: u64, start: &Moment) -> Execution {
        Execution {
            verb: self.signature.to_string(),
            binding: self.binding_text(),
            seed,
            outcome: Outcome::Incomplete,
            start_state: start.state.clone(),
            start_fluents: self.fluent_names(&start.fluents),
            start_relational: self.relational(&start.lifted),
            steps: Vec::new(),
        }
    }

    /// The record of step `t` (0-based), which took `action` and reached `next`.
    pub fn record(
        &self,
        t: u32,
        action: u32,
        planning_ms: f64,
        expanded: u64,
        intended: &[u32],
        next: &Moment,
    ) -> StepRecord {
        StepRecord {
            step: t + 1,
            action: self.action_name(action),
            planning_ms,
            expanded,
            intended: intended.iter().map(|&a| self.action_name(a)).collect(),
            plan_reaches_goal: false,
            state: next.state.clone(),
            fluents: self.fluent_names(&next.fluents),
            relational: self.relational(&next.lifted),
            active: Vec::new(),
            outcome: Outcome::Incomplete,
            heuristic: None,
        }
    }

    /// The names of true ground fluents.
    pub fn fluent_names(&self, set: &BitSet) -> Vec<String> {
        set.iter()
            .filter_map(|i| self.fluents.get(i as usize))
            .map(|f| enact_worlds::fluents::render(f, &self.vocabulary))
            .collect()
    }

    /// A lifted state as sorted proposition strings.
    pub fn relational(&self, lifted: &BitSet) -> Vec<String> {
        self.lifting.render_full(lifted, &self.signature)
    }
}

/// A fingerprint of a world state, equal for states equal to 1e-9, for merging search paths
/// that meet (the deterministic 3D world's turns and no-op actions).
pub fn fingerprint(state: &[f64]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in state {
        ((v * 1e9).round() as i64).hash(&mut h);
    }
    h.finish()
}

/// Plays a list of actions in a task (a person's demonstration); actions are given by name,
/// and an unknown name is refused with the list of known ones.
pub fn play_actions(
    task: &Task,
    signature: &Signature,
    actions: &[String],
    seed: u64,
) -> Result<Execution, TeachError> {
    let mut sim = Sim::new(task, signature)?;
    let mut ids = Vec::new();
    for a in actions {
        let id = sim
            .vocabulary
            .actions
            .iter()
            .position(|x| x == a)
            .ok_or_else(|| TeachError::UnknownAction {
                action: a.to_string(),
                known: sim.vocabulary.actions.clone(),
            })?;
        ids.push(id as u32);
    }
    let mut at = sim.reset(seed)?;
    let mut execution = sim.start_execution(seed, &at);
    for (t, &action) in ids.iter().enumerate().take(HORIZON as usize) {
        let next = sim.step(&at, action, enact_worlds::step_seed(seed, t as u64))?;
        execution
            .steps
            .push(sim.record(t as u32, action, 0.0, 0, &ids[t..], &next));
        at = next;
    }
    Ok(execution)
}

/// The action names of a task's world.
pub fn action_names(task: &Task) -> Vec<String> {
    enact_worlds::vocabulary(&task.scenario).actions
}
