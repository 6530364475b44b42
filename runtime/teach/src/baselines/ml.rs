//! The maximum-likelihood baseline (after Kollar et al. 2010).
//!
//! A trace is summarised by, for each relation, the fraction of its time steps at which the
//! relation holds. One normal distribution per relation is fitted on the positive traces
//! (standard deviation at least 0.01); a trace's score is the sum over relations of the log
//! density, each floored at log 0.001. To act, the agent searches breadth-first over action
//! sequences to depth 4 (6 for `deliver`), scores the trace so far extended by each sequence,
//! takes the best sequence's first action and replans every step; it stops when no sequence
//! raises the likelihood of the trace so far.
//!
//! Paths of the search that reach the same world state at the same depth are merged (the one
//! with the better score so far is kept): in the deterministic 3D world, turns that cancel and
//! actions that do nothing would otherwise multiply the search by large factors.

use super::Features;
use crate::method::{Example, Method, MethodKind};
use crate::rollout::{fingerprint, run_policy, Decision, Moment, Sim};
use crate::scenarios::Task;
use crate::TeachError;
use enact_exec::Execution;
use enact_planning::mix;
use enact_vfsm::{Label, Signature};
use enact_worlds::WorldKind;
use std::collections::HashMap;

const MIN_SD: f64 = 0.01;
const LOG_FLOOR: f64 = -6.907_755_278_982_137; // ln 0.001

/// The maximum-likelihood learner and its breadth-first planner.
pub struct MaxLikelihood {
    signature: Signature,
    features: Features,
    /// Per positive trace, per feature: the fraction of steps it holds.
    positives: Vec<Vec<f64>>,
    /// Fitted (mean, sd) per feature.
    fit: Vec<(f64, f64)>,
    depth: u32,
    _world: WorldKind,
}

impl MaxLikelihood {
    /// A learner that knows nothing yet.
    pub fn new(world: WorldKind, signature: Signature) -> MaxLikelihood {
        let depth = if signature.name == "deliver" { 6 } else { 4 };
        MaxLikelihood {
            signature,
            features: Features::default(),
            positives: Vec::new(),
            fit: Vec::new(),
            depth,
            _world: world,
        }
    }

    fn refit(&mut self) {
        let n = self.features.len();
        let count = self.positives.len() as f64;
        self.fit = (0..n)
            .map(|f| {
                let values = self
                    .positives
                    .iter()
                    .map(|p| p.get(f).copied().unwrap_or(0.0));
                let mean = values.clone().sum::<f64>() / count;
                let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / count;
                (mean, var.sqrt().max(MIN_SD))
            })
            .collect();
    }

    /// The log-likelihood of a trace given its per-feature counts of true steps and its length.
    pub fn score(&self, counts: &[u32], steps: u32) -> f64 {
        let steps = f64::from(steps.max(1));
        self.fit
            .iter()
            .enumerate()
            .map(|(f, &(mean, sd))| {
                let x = f64::from(counts.get(f).copied().unwrap_or(0)) / steps;
                let z = (x - mean) / sd;
                let log_density = -0.5 * z * z - sd.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
                log_density.max(LOG_FLOOR)
            })
            .sum()
    }

    fn add_counts(counts: &mut [u32], moment: &Moment, map: &[Option<usize>]) {
        for i in moment.lifted.iter() {
            if let Some(Some(f)) = map.get(i as usize) {
                counts[*f] += 1;
            }
        }
    }

    fn decide(
        &self,
        sim: &mut Sim,
        history: &[Moment],
        t: u32,
        seed: u64,
    ) -> Result<Decision, TeachError> {
        if self.fit.is_empty() {
            // Nothing learned: nothing to raise the likelihood of.
            return Ok(Decision {
                action: None,
                intended: vec![],
                expanded: 0,
            });
        }
        let map = sim.feature_map(&self.features.index);
        let mut counts = vec![0u32; self.features.len()];
        for m in history {
            Self::add_counts(&mut counts, m, &map);
        }
        let steps = history.len() as u32;
        let current = self.score(&counts, steps);
        let Some(last) = history.last() else {
            return Ok(Decision {
                action: None,
                intended: vec![],
                expanded: 0,
            });
        };
        // (moment, counts, first actions)
        let mut frontier = vec![(last.clone(), counts, Vec::<u32>::new())];
        let (mut best, mut best_score, mut expanded) = (None::<Vec<u32>>, current, 0u64);
        for d in 0..self.depth {
            // Common random numbers: every path of the search sees the same noise at a depth.
            let noise = mix(seed ^ 0x4D4C_0000, u64::from(t) * 64 + u64::from(d));
            let mut next: HashMap<u64, (Moment, Vec<u32>, Vec<u32>, f64)> = HashMap::new();
            for (moment, counts, actions) in &frontier {
                for a in 0..sim.actions {
                    let m = sim.step(moment, a, noise)?;
                    let mut c = counts.clone();
                    Self::add_counts(&mut c, &m, &map);
                    let score = self.score(&c, steps + d + 1);
                    expanded += 1;
                    let mut seq = actions.clone();
                    seq.push(a);
                    if score > best_score + 1e-12 {
                        best_score = score;
                        best = Some(seq.clone());
                    }
                    let key = fingerprint(&m.state);
                    let keep = next.get(&key).is_none_or(|(_, _, _, s)| score > *s);
                    if keep {
                        next.insert(key, (m, c, seq, score));
                    }
                }
            }
            let mut level: Vec<_> = next.into_values().collect();
            // Deterministic order whatever the hash map did.
            level.sort_by(|a, b| a.2.cmp(&b.2));
            frontier = level.into_iter().map(|(m, c, s, _)| (m, c, s)).collect();
        }
        Ok(match best {
            Some(seq) => Decision {
                action: seq.first().copied(),
                intended: seq,
                expanded,
            },
            None => Decision {
                action: None,
                intended: vec![],
                expanded,
            },
        })
    }
}

impl Method for MaxLikelihood {
    fn kind(&self) -> MethodKind {
        MethodKind::Ml
    }
    fn signature(&self) -> &Signature {
        &self.signature
    }
    fn learn(&mut self, example: &Example<'_>) -> Result<(), TeachError> {
        let states = example.states;
        // Fitted on positive traces only.
        if example.label != Label::Success || states.is_empty() {
            return Ok(());
        }
        let mut counts: Vec<f64> = vec![0.0; self.features.len()];
        for step in states {
            for name in step {
                let f = self.features.intern(name);
                if f >= counts.len() {
                    counts.resize(f + 1, 0.0);
                }
                counts[f] += 1.0;
            }
        }
        let n = states.len() as f64;
        self.positives
            .push(counts.into_iter().map(|c| c / n).collect());
        self.refit();
        Ok(())
    }
    fn execute(&mut self, task: &Task, seed: u64) -> Result<Execution, TeachError> {
        let mut sim = Sim::new(task, &self.signature)?;
        run_policy(&mut sim, seed, |sim, history, t| {
            self.decide(sim, history, t, seed)
        })
    }
    fn size(&self) -> usize {
        2 * self.fit.len()
    }
}
