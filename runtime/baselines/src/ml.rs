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
//! actions that do nothing would otherwise multiply the search by large factors. Every path at
//! one depth sees the same noise (common random numbers).

use crate::{Decision, Features, Label, Moment, Simulator};
use enact_planning::seeds;
use std::collections::HashMap;

const MIN_SD: f64 = 0.01;
const LOG_FLOOR: f64 = -6.907_755_278_982_137; // ln 0.001

/// The maximum-likelihood learner and its breadth-first planner.
#[derive(Clone, Debug)]
pub struct MaxLikelihood {
    features: Features,
    /// Per positive trace, per feature: the fraction of steps it holds.
    positives: Vec<Vec<f64>>,
    /// Fitted (mean, sd) per feature.
    fit: Vec<(f64, f64)>,
    /// Search depth.
    pub depth: u32,
}

impl MaxLikelihood {
    /// A learner that knows nothing yet, searching `depth` actions ahead (the paper: 4 for
    /// `go`, 6 for `deliver`).
    pub fn new(depth: u32) -> MaxLikelihood {
        MaxLikelihood {
            features: Features::default(),
            positives: Vec::new(),
            fit: Vec::new(),
            depth: depth.max(1),
        }
    }

    /// The paper's depth for a verb.
    pub fn depth_for(verb: &str) -> u32 {
        if verb == "deliver" {
            6
        } else {
            4
        }
    }

    /// Learns from one labelled trace of relational states (fitted on successes only).
    pub fn learn(&mut self, trace: &[Vec<u32>], label: Label) {
        if label != Label::Success || trace.is_empty() {
            return;
        }
        let mut counts: Vec<f64> = vec![0.0; self.features.len()];
        for step in trace {
            for &id in step {
                let f = self.features.intern(id);
                if f >= counts.len() {
                    counts.resize(f + 1, 0.0);
                }
                counts[f] += 1.0;
            }
        }
        let n = trace.len() as f64;
        self.positives
            .push(counts.into_iter().map(|c| c / n).collect());
        self.refit();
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

    /// The number of fitted parameters (a mean and a deviation per relation).
    pub fn size(&self) -> usize {
        2 * self.fit.len()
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

    fn add_counts<S: Simulator>(
        &self,
        sim: &mut S,
        counts: &mut [u32],
        at: Moment,
    ) -> Result<(), S::Error> {
        for id in sim.relations(at)? {
            if let Some(f) = self.features.get(id) {
                counts[f] += 1;
            }
        }
        Ok(())
    }

    /// Chooses the action at step `t` of an execution in `task`, given the moments so far (the
    /// last is the current one).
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
        if self.fit.is_empty() {
            // Nothing learned: nothing to raise the likelihood of.
            return Ok(Decision::default());
        }
        let actions = sim.action_count(task)?;
        let mut counts = vec![0u32; self.features.len()];
        for &m in history {
            self.add_counts(sim, &mut counts, m)?;
        }
        let steps = history.len() as u32;
        let current = self.score(&counts, steps);
        // (moment, counts, actions so far); the root moment belongs to the caller.
        let mut frontier = vec![(last, counts, Vec::<u32>::new())];
        let (mut best, mut best_score, mut expanded) = (None::<Vec<u32>>, current, 0u64);
        for d in 0..self.depth {
            let noise = seeds::ML_NOISE.seed(seed, u64::from(t) * 64 + u64::from(d));
            let mut next: HashMap<u64, (Moment, Vec<u32>, Vec<u32>, f64)> = HashMap::new();
            let mut dropped = Vec::new();
            for (moment, counts, sequence) in &frontier {
                for a in 0..actions {
                    let m = sim.step(*moment, a, noise)?;
                    let mut c = counts.clone();
                    self.add_counts(sim, &mut c, m)?;
                    let score = self.score(&c, steps + d + 1);
                    expanded += 1;
                    let mut seq = sequence.clone();
                    seq.push(a);
                    if score > best_score + 1e-12 {
                        best_score = score;
                        best = Some(seq.clone());
                    }
                    let key = sim.fingerprint(m)?;
                    match next.get(&key) {
                        Some((_, _, _, s)) if *s >= score => dropped.push(m),
                        _ => {
                            if let Some((old, ..)) = next.insert(key, (m, c, seq, score)) {
                                dropped.push(old);
                            }
                        }
                    }
                }
            }
            // The level just expanded is no longer needed (except the caller's root).
            let done: Vec<Moment> = frontier
                .iter()
                .map(|(m, ..)| *m)
                .filter(|m| *m != last)
                .chain(dropped)
                .collect();
            sim.release(&done);
            let mut level: Vec<_> = next.into_values().collect();
            // Deterministic order whatever the hash map did.
            level.sort_by(|a, b| a.2.cmp(&b.2));
            frontier = level.into_iter().map(|(m, c, s, _)| (m, c, s)).collect();
        }
        let rest: Vec<Moment> = frontier.iter().map(|(m, ..)| *m).collect();
        sim.release(&rest);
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
