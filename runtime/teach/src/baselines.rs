//! The baselines as methods: the policy learners of `enact-baselines` (maximum likelihood,
//! inverse RL), run natively or as the built-in `ml-learner` / `irl-learner` components, over
//! a [`Simulators`] registry that simulates the scenarios natively for both.

use crate::method::{runtime, Example, Method, MethodKind};
use crate::rollout::{Moment as SimMoment, Sim};
use crate::scenarios::Task;
use crate::teacher::HORIZON;
use crate::TeachError;
use enact_baselines::{irl::Irl, ml::MaxLikelihood, Decision, Moment, Simulator};
use enact_exec::Execution;
use enact_host::policy::Verdict as WitVerdict;
use enact_host::{PolicyLearner, Sandbox, Simulate};
use enact_vfsm::Signature;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

pub use enact_exec::Engine;

/// The tasks a learner has seen, simulated natively, and the moments handed out.
pub struct Simulators {
    signature: Signature,
    tasks: Vec<(String, Sim)>,
    /// Per task: the global id of each of its lifted propositions.
    global: Vec<Vec<u32>>,
    /// Proposition string to global id.
    props: HashMap<String, u32>,
    moments: Vec<Option<(u32, SimMoment)>>,
    free: Vec<u32>,
}

impl Simulators {
    /// An empty registry for a verb.
    pub fn new(signature: Signature) -> Simulators {
        Simulators {
            signature,
            tasks: Vec::new(),
            global: Vec::new(),
            props: HashMap::new(),
            moments: Vec::new(),
            free: Vec::new(),
        }
    }

    fn prop(&mut self, name: &str) -> u32 {
        let next = self.props.len() as u32;
        *self.props.entry(name.to_string()).or_insert(next)
    }

    /// The id of a task, registering it on first sight.
    pub fn task(&mut self, task: &Task) -> Result<u32, TeachError> {
        if let Some(i) = self.tasks.iter().position(|(n, _)| *n == task.name) {
            return Ok(i as u32);
        }
        let sim = Sim::new(task, &self.signature)?;
        let global = sim.names().to_vec().iter().map(|n| self.prop(n)).collect();
        self.tasks.push((task.name.clone(), sim));
        self.global.push(global);
        Ok(self.tasks.len() as u32 - 1)
    }

    /// A trace of proposition strings as global ids.
    pub fn ids(&mut self, states: &[Vec<String>]) -> Vec<Vec<u32>> {
        states
            .iter()
            .map(|s| {
                let mut ids: Vec<u32> = s.iter().map(|p| self.prop(p)).collect();
                ids.sort_unstable();
                ids
            })
            .collect()
    }

    fn sim(&mut self, task: u32) -> Result<&mut Sim, TeachError> {
        self.tasks
            .get_mut(task as usize)
            .map(|(_, s)| s)
            .ok_or_else(|| TeachError::Invalid(format!("task {task} is not known")))
    }

    /// Hands out a moment.
    pub fn hold(&mut self, task: u32, moment: SimMoment) -> Moment {
        match self.free.pop() {
            Some(i) => {
                self.moments[i as usize] = Some((task, moment));
                i
            }
            None => {
                self.moments.push(Some((task, moment)));
                self.moments.len() as u32 - 1
            }
        }
    }

    fn get(&self, m: Moment) -> Result<&(u32, SimMoment), TeachError> {
        self.moments
            .get(m as usize)
            .and_then(Option::as_ref)
            .ok_or_else(|| TeachError::Invalid(format!("moment {m} is not held")))
    }

    /// A moment at a given world state of a task.
    pub fn moment_at(&mut self, task: u32, state: &[f64]) -> Result<Moment, TeachError> {
        let m = self.sim(task)?.moment_at(state)?;
        Ok(self.hold(task, m))
    }

    /// Forgets every moment (between calls).
    pub fn clear(&mut self) {
        self.moments.clear();
        self.free.clear();
    }
}

impl Simulator for Simulators {
    type Error = TeachError;
    fn action_count(&mut self, task: u32) -> Result<u32, TeachError> {
        Ok(self.sim(task)?.actions)
    }
    fn idle_action(&mut self, task: u32) -> Result<u32, TeachError> {
        Ok(self.sim(task)?.idle)
    }
    fn reset(&mut self, task: u32, seed: u64) -> Result<Moment, TeachError> {
        let m = self.sim(task)?.reset(seed)?;
        Ok(self.hold(task, m))
    }
    fn step(&mut self, origin: Moment, action: u32, seed: u64) -> Result<Moment, TeachError> {
        let (task, from) = self.get(origin)?.clone();
        let m = self.sim(task)?.step(&from, action, seed)?;
        Ok(self.hold(task, m))
    }
    fn relations(&mut self, at: Moment) -> Result<Vec<u32>, TeachError> {
        let (task, m) = self.get(at)?;
        let global = &self.global[*task as usize];
        let mut ids: Vec<u32> = m
            .lifted
            .iter()
            .filter_map(|i| global.get(i as usize).copied())
            .collect();
        ids.sort_unstable();
        Ok(ids)
    }
    fn fingerprint(&mut self, at: Moment) -> Result<u64, TeachError> {
        Ok(crate::rollout::fingerprint(&self.get(at)?.1.state))
    }
    fn release(&mut self, moments: &[Moment]) {
        for &m in moments {
            if let Some(slot) = self.moments.get_mut(m as usize) {
                if slot.take().is_some() {
                    self.free.push(m);
                }
            }
        }
    }
}

/// The registry shared with a component's `simulator` imports.
struct Shared(Arc<Mutex<Simulators>>);

impl Simulate for Shared {
    fn action_count(&mut self, task: u32) -> Result<u32, String> {
        self.lock().action_count(task).map_err(|e| e.to_string())
    }
    fn idle_action(&mut self, task: u32) -> Result<u32, String> {
        self.lock().idle_action(task).map_err(|e| e.to_string())
    }
    fn reset(&mut self, task: u32, seed: u64) -> Result<u32, String> {
        Simulator::reset(&mut *self.lock(), task, seed).map_err(|e| e.to_string())
    }
    fn step(&mut self, origin: u32, action: u32, seed: u64) -> Result<u32, String> {
        Simulator::step(&mut *self.lock(), origin, action, seed).map_err(|e| e.to_string())
    }
    fn relations(&mut self, at: u32) -> Result<Vec<u32>, String> {
        self.lock().relations(at).map_err(|e| e.to_string())
    }
    fn fingerprint(&mut self, at: u32) -> Result<u64, String> {
        self.lock().fingerprint(at).map_err(|e| e.to_string())
    }
    fn release(&mut self, moments: Vec<u32>) {
        self.lock().release(&moments);
    }
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, Simulators> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

enum Learner {
    Ml(MaxLikelihood),
    Irl(Irl),
    Component(Box<PolicyLearner>),
}

/// A baseline method.
pub struct Baseline {
    kind: MethodKind,
    signature: Signature,
    sims: Arc<Mutex<Simulators>>,
    learner: Learner,
    size: usize,
}

impl Baseline {
    /// A baseline of `kind` (ML or IRL, padded or not) for a verb.
    pub fn new(
        kind: MethodKind,
        signature: Signature,
        engine: Engine,
    ) -> Result<Baseline, TeachError> {
        let sims = Arc::new(Mutex::new(Simulators::new(signature.clone())));
        let learner = match (engine, kind) {
            (Engine::Native, MethodKind::Ml) => Learner::Ml(MaxLikelihood::new(
                MaxLikelihood::depth_for(&signature.name),
            )),
            (Engine::Native, MethodKind::Irl) => Learner::Irl(Irl::new(true)),
            (Engine::Native, MethodKind::IrlUnpadded) => Learner::Irl(Irl::new(false)),
            (Engine::Wasm, k @ (MethodKind::Ml | MethodKind::Irl | MethodKind::IrlUnpadded)) => {
                let (name, config) = match k {
                    MethodKind::Ml => ("ml-learner", vec![]),
                    MethodKind::Irl => {
                        ("irl-learner", vec![("pad".to_string(), "true".to_string())])
                    }
                    _ => (
                        "irl-learner",
                        vec![("pad".to_string(), "false".to_string())],
                    ),
                };
                let loaded = runtime()?
                    .load_registered(name)
                    .map_err(enact_components::plugin)?;
                let mut component =
                    PolicyLearner::new(&loaded, Sandbox::default(), config, &signature.to_string())
                        .map_err(enact_components::plugin)?;
                component.set_simulator(Box::new(Shared(sims.clone())));
                Learner::Component(Box::new(component))
            }
            (_, MethodKind::Vfsm | MethodKind::VfsmSignature) => {
                return Err(TeachError::Invalid("the VFSM is not a baseline".into()))
            }
        };
        Ok(Baseline {
            kind,
            signature,
            sims,
            learner,
            size: 0,
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Simulators> {
        self.sims.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn decide(
        &mut self,
        task: u32,
        history: &[Moment],
        t: u32,
        seed: u64,
    ) -> Result<Decision, TeachError> {
        match &mut self.learner {
            Learner::Ml(ml) => {
                let mut sims = self.sims.lock().unwrap_or_else(|p| p.into_inner());
                ml.decide(&mut *sims, task, history, t, seed)
            }
            Learner::Irl(irl) => {
                let mut sims = self.sims.lock().unwrap_or_else(|p| p.into_inner());
                irl.decide(&mut *sims, task, history, t, seed)
            }
            Learner::Component(c) => {
                let d = c
                    .decide(task, history, t, seed)
                    .map_err(enact_components::plugin)?;
                Ok(Decision {
                    action: d.action,
                    intended: d.intended,
                    expanded: d.expanded,
                })
            }
        }
    }
}

impl Method for Baseline {
    fn kind(&self) -> MethodKind {
        self.kind
    }
    fn signature(&self) -> &Signature {
        &self.signature
    }
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError> {
        let (task, trace, end) = {
            let mut sims = self.lock();
            sims.clear();
            let task = sims.task(example.task)?;
            let trace = sims.ids(example.states);
            let end = match example.end_state {
                Some(state) => Some(sims.moment_at(task, state)?),
                None => None,
            };
            (task, trace, end)
        };
        let v = example.label;
        match &mut self.learner {
            Learner::Ml(ml) => ml.learn(&trace, v),
            Learner::Irl(irl) => {
                let mut sims = self.sims.lock().unwrap_or_else(|p| p.into_inner());
                irl.learn(&mut *sims, &trace, v, task, example.seed, end)?;
            }
            Learner::Component(c) => {
                let w = WitVerdict::from(v);
                c.learn(&trace, w, task, example.seed, end)
                    .map_err(enact_components::plugin)?;
            }
        }
        self.size = match &mut self.learner {
            Learner::Ml(ml) => ml.size(),
            Learner::Irl(irl) => irl.size(),
            Learner::Component(c) => c.size().map_err(enact_components::plugin)? as usize,
        };
        self.lock().clear();
        Ok(())
    }
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError> {
        let (id, start) = {
            let mut sims = self.lock();
            sims.clear();
            let id = sims.task(task)?;
            let start = sims.sim(id)?.reset(seed)?;
            (id, start)
        };
        let mut execution = self.lock().sim(id)?.start_execution(seed, &start);
        let mut history = vec![self.lock().hold(id, start)];
        for t in 0..HORIZON {
            let clock = Instant::now();
            let decision = self.decide(id, &history, t, seed)?;
            let planning_ms = clock.elapsed().as_secs_f64() * 1e3;
            let Some(action) = decision.action else { break };
            let mut sims = self.lock();
            let last = *history
                .last()
                .ok_or_else(|| TeachError::Invalid("no history".into()))?;
            let from = sims.get(last)?.1.clone();
            let sim = sims.sim(id)?;
            if action >= sim.actions {
                return Err(TeachError::NoSuchAction {
                    learner: self.kind.name().to_string(),
                    action,
                });
            }
            let next = sim.step(&from, action, enact_worlds::step_seed(seed, u64::from(t)))?;
            execution.steps.push(sim.record(
                t,
                action,
                planning_ms,
                decision.expanded,
                &decision.intended,
                &next,
            ));
            history.push(sims.hold(id, next));
        }
        self.lock().clear();
        Ok(execution)
    }
    fn size(&self) -> usize {
        self.size
    }
}
