//! Apprenticeship learning by inverse reinforcement learning (Abbeel & Ng 2004, the projection
//! method), as the paper's baseline.
//!
//! Features are the boolean lifted relations; the reward is linear in them, `w·φ(s)`. The
//! expert's feature expectations `μ_E` are the discounted (γ = 0.9) feature sums of the
//! teacher's demonstrations over the execution horizon (30 steps). With padding on, a
//! demonstration shorter than that is extended with the agent waiting at its last state (the
//! world is stepped with the idle action), which is what lets IRL learn to stay at the goal.
//!
//! The policy of a weight vector is a receding-horizon planner with horizon 10: it looks one
//! action ahead exhaustively and values the state reached as if held for the remaining nine
//! steps of the horizon, `Σ γ^k w·φ(s')`. (An exact planner over 10 steps of 9 actions is out of
//! reach in a continuous world; this keeps the projection loop, which evaluates the policy in
//! every demonstrated scenario at every iteration, to seconds.) The loop stops at a distance of
//! 3.0 from `μ_E` or after 70 iterations, and the agent acts with the weights whose policy came
//! closest to `μ_E`.

use super::Features;
use crate::method::{Example, Method, MethodKind};
use crate::rollout::{run_policy, Decision, Moment, Sim};
use crate::scenarios::Task;
use crate::teacher::HORIZON;
use crate::TeachError;
use enact_exec::Execution;
use enact_vfsm::{Label, Signature};
use enact_worlds::WorldKind;

const GAMMA: f64 = 0.9;
const PLAN_HORIZON: u32 = 10;
const STOP_DISTANCE: f64 = 3.0;
const MAX_ITERATIONS: usize = 70;

/// A demonstration: where it happened (to evaluate policies there) and its relation names.
#[derive(Clone)]
struct Demo {
    task: Task,
    seed: u64,
    states: Vec<Vec<String>>,
    end_state: Option<Vec<f64>>,
}

/// The IRL learner.
pub struct Irl {
    signature: Signature,
    pad: bool,
    features: Features,
    demos: Vec<Demo>,
    /// One simulator per demonstration, kept so its step cache serves every iteration.
    sims: Vec<Sim>,
    weights: Vec<f64>,
    /// Projection iterations of the last update.
    pub iterations: usize,
    _world: WorldKind,
}

impl Irl {
    /// A learner; `pad` extends demonstrations with waiting steps.
    pub fn new(world: WorldKind, signature: Signature, pad: bool) -> Irl {
        Irl {
            signature,
            pad,
            features: Features::default(),
            demos: Vec::new(),
            sims: Vec::new(),
            weights: Vec::new(),
            iterations: 0,
            _world: world,
        }
    }

    fn phi(&self, moment: &Moment, map: &[Option<usize>]) -> Vec<f64> {
        let mut v = vec![0.0; self.features.len()];
        for i in moment.lifted.iter() {
            if let Some(Some(f)) = map.get(i as usize) {
                v[*f] = 1.0;
            }
        }
        v
    }

    fn reward(weights: &[f64], moment: &Moment, map: &[Option<usize>]) -> f64 {
        moment
            .lifted
            .iter()
            .filter_map(|i| map.get(i as usize).copied().flatten())
            .map(|f| weights.get(f).copied().unwrap_or(0.0))
            .sum()
    }

    /// One decision of the policy for `weights`.
    fn act(
        weights: &[f64],
        sim: &mut Sim,
        from: &Moment,
        map: &[Option<usize>],
        noise: u64,
    ) -> Result<u32, TeachError> {
        // Holding the reached state for the rest of the horizon: Σ_{k<H} γ^k.
        let hold = (1.0 - GAMMA.powi(PLAN_HORIZON as i32)) / (1.0 - GAMMA);
        let (mut best, mut best_value) = (sim.idle, f64::NEG_INFINITY);
        for a in 0..sim.actions {
            let next = sim.step(from, a, noise)?;
            let value = hold * Self::reward(weights, &next, map);
            // Ties go to the lower action index, except that waiting wins ties (no needless motion).
            if value > best_value + 1e-12 || (a == sim.idle && value >= best_value - 1e-12) {
                best = a;
                best_value = value;
            }
        }
        Ok(best)
    }

    /// The discounted feature sums of the policy for `weights`, run from a demo's start.
    fn policy_expectations(
        &self,
        weights: &[f64],
        demo: &Demo,
        sim: &mut Sim,
    ) -> Result<Vec<f64>, TeachError> {
        let map = sim.feature_map(&self.features.index);
        let mut moment = sim.reset(demo.seed)?;
        let mut mu = self.phi(&moment, &map);
        let mut discount = 1.0;
        for t in 0..HORIZON {
            let noise = enact_worlds::step_seed(demo.seed, u64::from(t));
            let a = Self::act(weights, sim, &moment, &map, noise)?;
            moment = sim.step(&moment, a, noise)?;
            discount *= GAMMA;
            for (m, p) in mu.iter_mut().zip(self.phi(&moment, &map)) {
                *m += discount * p;
            }
        }
        Ok(mu)
    }

    /// The expert's discounted feature sums of one demonstration (padded if asked).
    fn expert_expectations(&self, demo: &Demo) -> Result<Vec<f64>, TeachError> {
        let mut mu = vec![0.0; self.features.len()];
        let mut discount = 1.0;
        let add = |mu: &mut Vec<f64>, names: &[String], discount: f64| {
            for n in names {
                if let Some(&f) = self.features.index.get(n) {
                    mu[f] += discount;
                }
            }
        };
        for names in &demo.states {
            add(&mut mu, names, discount);
            discount *= GAMMA;
        }
        if self.pad && (demo.states.len() as u32) <= HORIZON {
            if let Some(end) = &demo.end_state {
                // The agent waits where the demonstration ended: the world stepped with the
                // idle action, its relations observed (waiting changes some, e.g. distances).
                let mut sim = Sim::new(&demo.task, &self.signature)?;
                let map = sim.feature_map(&self.features.index);
                let mut moment = sim.moment_at(end)?;
                for t in demo.states.len() as u32..=HORIZON {
                    let noise = enact_worlds::step_seed(demo.seed ^ 0x9AD, u64::from(t));
                    moment = sim.step(&moment, sim.idle, noise)?;
                    for (m, p) in mu.iter_mut().zip(self.phi(&moment, &map)) {
                        *m += discount * p;
                    }
                    discount *= GAMMA;
                }
            }
        }
        Ok(mu)
    }

    fn distance(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    }

    fn fit(&mut self) -> Result<(), TeachError> {
        let n = self.features.len();
        let count = self.demos.len() as f64;
        let mut mu_e = vec![0.0; n];
        for demo in &self.demos {
            for (m, e) in mu_e.iter_mut().zip(self.expert_expectations(demo)?) {
                *m += e / count;
            }
        }
        let mut sims = std::mem::take(&mut self.sims);
        let result = self.project(n, count, &mu_e, &mut sims);
        self.sims = sims;
        let (best_w, iterations) = result?;
        self.weights = best_w;
        self.iterations = iterations;
        Ok(())
    }

    /// The projection loop: the weights whose policy came closest to `mu_e`, and the
    /// iterations it took.
    fn project(
        &self,
        n: usize,
        count: f64,
        mu_e: &[f64],
        sims: &mut [Sim],
    ) -> Result<(Vec<f64>, usize), TeachError> {
        let mu_e = mu_e.to_vec();
        let mut expectations = |w: &[f64]| -> Result<Vec<f64>, TeachError> {
            let mut mu = vec![0.0; n];
            for (demo, sim) in self.demos.iter().zip(sims.iter_mut()) {
                for (m, e) in mu.iter_mut().zip(self.policy_expectations(w, demo, sim)?) {
                    *m += e / count;
                }
            }
            Ok(mu)
        };
        // π0: the reward that points at the expert's features.
        let mut w = mu_e.clone();
        let mut mu = expectations(&w)?;
        let mut bar = mu.clone();
        let (mut best_w, mut best_d) = (w.clone(), Self::distance(&mu, &mu_e));
        let mut iterations = 1;
        while iterations < MAX_ITERATIONS {
            w = mu_e.iter().zip(&bar).map(|(e, b)| e - b).collect();
            if w.iter().map(|x| x * x).sum::<f64>().sqrt() <= STOP_DISTANCE {
                break;
            }
            mu = expectations(&w)?;
            iterations += 1;
            let d = Self::distance(&mu, &mu_e);
            if d < best_d {
                (best_w, best_d) = (w.clone(), d);
            }
            // Projection of μ_E onto the line through μ̄ and μ_i.
            let step: Vec<f64> = mu.iter().zip(&bar).map(|(m, b)| m - b).collect();
            let denom: f64 = step.iter().map(|s| s * s).sum();
            if denom <= 1e-12 {
                break;
            }
            let num: f64 = step
                .iter()
                .zip(mu_e.iter().zip(&bar))
                .map(|(s, (e, b))| s * (e - b))
                .sum();
            for (b, s) in bar.iter_mut().zip(&step) {
                *b += num / denom * s;
            }
        }
        Ok((best_w, iterations))
    }
}

impl Method for Irl {
    fn kind(&self) -> MethodKind {
        MethodKind::Irl
    }
    fn signature(&self) -> &Signature {
        &self.signature
    }
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError> {
        // Apprenticeship learning imitates an expert: it learns from successful traces, the
        // teacher's demonstrations and the agent's own successes alike.
        if example.label != Label::Success {
            return Ok(());
        }
        let states = example.states;
        for step in states {
            for name in step {
                self.features.intern(name);
            }
        }
        self.sims.push(Sim::new(example.task, &self.signature)?);
        self.demos.push(Demo {
            task: example.task.clone(),
            seed: example.seed,
            states: states.to_vec(),
            end_state: example.end_state.map(<[f64]>::to_vec),
        });
        self.fit()
    }
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError> {
        let mut sim = Sim::new(task, &self.signature)?;
        if self.weights.is_empty() {
            return run_policy(&mut sim, seed, |_, _, _| {
                Ok(Decision {
                    action: None,
                    intended: vec![],
                    expanded: 0,
                })
            });
        }
        let map = sim.feature_map(&self.features.index);
        let weights = self.weights.clone();
        run_policy(&mut sim, seed, |sim, history, t| {
            let Some(last) = history.last() else {
                return Ok(Decision {
                    action: None,
                    intended: vec![],
                    expanded: 0,
                });
            };
            let noise = enact_worlds::step_seed(seed, u64::from(t));
            let a = Self::act(&weights, sim, last, &map, noise)?;
            Ok(Decision {
                action: Some(a),
                intended: vec![a],
                expanded: u64::from(sim.actions),
            })
        })
    }
    fn size(&self) -> usize {
        self.weights.len()
    }
}
