//! Apprenticeship learning by inverse reinforcement learning (Abbeel & Ng 2004, the projection
//! method), as the paper's baseline.
//!
//! Features are the boolean relations; the reward is linear in them, `w·φ(s)`. The expert's
//! feature expectations `μ_E` are the discounted (γ = 0.9) feature sums of the successful
//! traces (demonstrations, and the agent's own successes) over the execution horizon (30
//! steps). With padding on, a trace shorter than that is extended with the agent waiting where
//! it ended (the world stepped with the idle action, its relations observed), which is what
//! lets IRL learn to stay at the goal.
//!
//! The policy of a weight vector is a receding-horizon planner with horizon 10: it looks one
//! action ahead exhaustively and values the state reached as if held for the rest of the
//! horizon, `Σ_{k<10} γ^k w·φ(s')`. (An exact planner over 10 steps of 9 actions is out of reach
//! in a continuous world inside a loop that evaluates the policy in every demonstrated
//! scenario at every iteration.) The loop stops at a distance of 3.0 from `μ_E` or after 70
//! iterations, and the agent acts with the weights whose policy came closest to `μ_E`. IRL has
//! no stop rule: it acts for the whole horizon.

use crate::{Decision, Features, Label, Moment, Simulator};
use enact_planning::seeds;

const GAMMA: f64 = 0.9;
const PLAN_HORIZON: i32 = 10;
const STOP_DISTANCE: f64 = 3.0;
const MAX_ITERATIONS: usize = 70;
/// Steps of an execution (the expert's and the policies' feature sums run this long).
pub const HORIZON: u32 = 30;

#[derive(Clone, Debug)]
struct Demo {
    task: u32,
    seed: u64,
    /// The trace, padded if asked: relation ids per step.
    steps: Vec<Vec<u32>>,
}

/// The IRL learner.
#[derive(Clone, Debug)]
pub struct Irl {
    pad: bool,
    features: Features,
    demos: Vec<Demo>,
    weights: Vec<f64>,
    /// Projection iterations of the last update.
    pub iterations: usize,
}

impl Irl {
    /// A learner; `pad` extends demonstrations with waiting steps.
    pub fn new(pad: bool) -> Irl {
        Irl {
            pad,
            features: Features::default(),
            demos: Vec::new(),
            weights: Vec::new(),
            iterations: 0,
        }
    }

    /// Whether demonstrations are padded.
    pub fn pads(&self) -> bool {
        self.pad
    }

    /// The number of weights.
    pub fn size(&self) -> usize {
        self.weights.len()
    }

    fn reward<S: Simulator>(&self, w: &[f64], sim: &mut S, at: Moment) -> Result<f64, S::Error> {
        Ok(sim
            .relations(at)?
            .into_iter()
            .filter_map(|id| self.features.get(id))
            .map(|f| w.get(f).copied().unwrap_or(0.0))
            .sum())
    }

    /// One decision of the policy for `w`; returns the action and the moment it leads to
    /// (the other candidates are released).
    fn act<S: Simulator>(
        &self,
        w: &[f64],
        sim: &mut S,
        task: u32,
        from: Moment,
        noise: u64,
    ) -> Result<(u32, Moment), S::Error> {
        let hold = (1.0 - GAMMA.powi(PLAN_HORIZON)) / (1.0 - GAMMA);
        let (actions, idle) = (sim.action_count(task)?, sim.idle_action(task)?);
        let mut best: Option<(u32, Moment, f64)> = None;
        let mut others = Vec::new();
        for a in 0..actions {
            let next = sim.step(from, a, noise)?;
            let value = hold * self.reward(w, sim, next)?;
            // Waiting wins ties (no needless motion); otherwise the lower action index.
            let better = match best {
                None => true,
                Some((_, _, v)) => value > v + 1e-12 || (a == idle && value >= v - 1e-12),
            };
            if better {
                if let Some((_, m, _)) = best.replace((a, next, value)) {
                    others.push(m);
                }
            } else {
                others.push(next);
            }
        }
        sim.release(&others);
        match best {
            Some((a, m, _)) => Ok((a, m)),
            // No actions at all: wait in place (a world without actions has nothing else).
            None => Ok((idle, from)),
        }
    }

    fn phi_into<S: Simulator>(
        &self,
        sim: &mut S,
        at: Moment,
        mu: &mut [f64],
        discount: f64,
    ) -> Result<(), S::Error> {
        for id in sim.relations(at)? {
            if let Some(f) = self.features.get(id) {
                mu[f] += discount;
            }
        }
        Ok(())
    }

    /// The discounted feature sums of the policy for `w`, run from a demonstration's start.
    fn policy_expectations<S: Simulator>(
        &self,
        w: &[f64],
        sim: &mut S,
        demo: &Demo,
    ) -> Result<Vec<f64>, S::Error> {
        let mut mu = vec![0.0; self.features.len()];
        let mut at = sim.reset(demo.task, demo.seed)?;
        self.phi_into(sim, at, &mut mu, 1.0)?;
        let mut discount = 1.0;
        for t in 0..HORIZON {
            let noise = step_noise(demo.seed, t);
            let (_, next) = self.act(w, sim, demo.task, at, noise)?;
            sim.release(&[at]);
            at = next;
            discount *= GAMMA;
            self.phi_into(sim, at, &mut mu, discount)?;
        }
        sim.release(&[at]);
        Ok(mu)
    }

    fn expert_expectations(&self, demo: &Demo) -> Vec<f64> {
        let mut mu = vec![0.0; self.features.len()];
        let mut discount = 1.0;
        for step in demo.steps.iter().take(HORIZON as usize + 1) {
            for &id in step {
                if let Some(f) = self.features.get(id) {
                    mu[f] += discount;
                }
            }
            discount *= GAMMA;
        }
        mu
    }

    /// Learns from one labelled trace in `task` (with its seed); `end` is the moment it ended
    /// at, for padding (the caller owns it).
    pub fn learn<S: Simulator>(
        &mut self,
        sim: &mut S,
        trace: &[Vec<u32>],
        label: Label,
        task: u32,
        seed: u64,
        end: Option<Moment>,
    ) -> Result<(), S::Error> {
        if label != Label::Success || trace.is_empty() {
            return Ok(());
        }
        let mut steps = trace.to_vec();
        if let (true, Some(end)) = (self.pad, end) {
            let idle = sim.idle_action(task)?;
            let mut at = end;
            for t in trace.len() as u32..=HORIZON {
                let next = sim.step(
                    at,
                    idle,
                    step_noise(seeds::IRL_IDLE_ROLLOUT.salted(seed), t),
                )?;
                if at != end {
                    sim.release(&[at]);
                }
                at = next;
                steps.push(sim.relations(at)?);
            }
            if at != end {
                sim.release(&[at]);
            }
        }
        for step in &steps {
            for &id in step {
                self.features.intern(id);
            }
        }
        self.demos.push(Demo { task, seed, steps });
        self.fit(sim)
    }

    fn distance(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    }

    fn fit<S: Simulator>(&mut self, sim: &mut S) -> Result<(), S::Error> {
        let n = self.features.len();
        let count = self.demos.len() as f64;
        let mut mu_e = vec![0.0; n];
        for demo in &self.demos {
            for (m, e) in mu_e.iter_mut().zip(self.expert_expectations(demo)) {
                *m += e / count;
            }
        }
        let expectations = |me: &Irl, sim: &mut S, w: &[f64]| -> Result<Vec<f64>, S::Error> {
            let mut mu = vec![0.0; n];
            for demo in &me.demos {
                for (m, e) in mu.iter_mut().zip(me.policy_expectations(w, sim, demo)?) {
                    *m += e / count;
                }
            }
            Ok(mu)
        };
        // π0: the reward that points at the expert's features.
        let mut w = mu_e.clone();
        let mut mu = expectations(self, sim, &w)?;
        let mut bar = mu.clone();
        let (mut best_w, mut best_d) = (w.clone(), Self::distance(&mu, &mu_e));
        let mut iterations = 1;
        while iterations < MAX_ITERATIONS {
            w = mu_e.iter().zip(&bar).map(|(e, b)| e - b).collect();
            if w.iter().map(|x| x * x).sum::<f64>().sqrt() <= STOP_DISTANCE {
                break;
            }
            mu = expectations(self, sim, &w)?;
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
        self.weights = best_w;
        self.iterations = iterations;
        Ok(())
    }

    /// Chooses the action at step `t` of an execution in `task` (the last moment of `history`
    /// is the current one).
    pub fn decide<S: Simulator>(
        &self,
        sim: &mut S,
        task: u32,
        history: &[Moment],
        t: u32,
        seed: u64,
    ) -> Result<Decision, S::Error> {
        let Some(&last) = history.last() else {
            return Ok(Decision::default());
        };
        if self.weights.is_empty() {
            return Ok(Decision::default());
        }
        let (a, next) = self.act(&self.weights, sim, task, last, step_noise(seed, t))?;
        if next != last {
            sim.release(&[next]);
        }
        Ok(Decision {
            action: Some(a),
            intended: vec![a],
            expanded: u64::from(sim.action_count(task)?),
        })
    }
}

/// The noise seed of step `t` of a run seeded `seed`.
fn step_noise(seed: u64, t: u32) -> u64 {
    seeds::BASELINE_STEP_NOISE.seed(seed, u64::from(t))
}
