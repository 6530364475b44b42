//! The maximum-likelihood baseline (after Kollar et al. 2010).
//!
//! A trace is summarised by, for each relation, the fraction of its time steps at which the
//! relation holds. One normal distribution per relation is fitted on the positive traces
//! (standard deviation at least 0.01); a trace's score is the sum over relations of the log
//! density, each floored at log 0.001. To act, the agent searches breadth-first over action
//! sequences to depth 4 (6 for `deliver`), scores the trace so far extended by each sequence,
//! executes the most likely sequence to its end and searches again; it stops when a search
//! finds nothing more likely than the previous search promised. This is the authors' own
//! `MaximumLikelihoodVerb.perform` (t = 4, k = 1), which the paper describes as "executing the
//! sequence that maximizes the likelihood" and stopping "when all possible actions would
//! decrease the likelihood".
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
    /// The sequence being executed, and the likelihood its search promised.
    plan: Option<Plan>,
}

/// What a search found: the most likely sequence (if any), its score, sequences scored.
type Searched = (Option<Vec<u32>>, f64, u64);

/// The most likely sequence of the last search, while it is executed.
#[derive(Clone, Debug)]
struct Plan {
    /// The execution it belongs to: (task, seed).
    execution: (u32, u64),
    /// The step at which its next action is due.
    next_step: u32,
    /// Its actions not yet taken.
    remaining: Vec<u32>,
    /// The score of the whole sequence.
    best: f64,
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
            plan: None,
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
    /// last is the current one). As the authors' `MaximumLikelihoodVerb.perform`: search every
    /// action sequence up to the depth, execute the most likely one to its end, then search
    /// again; stop when a search finds nothing more likely than the previous search did (the
    /// paper: "terminates when all possible actions would decrease the likelihood").
    pub fn decide<S: Simulator>(
        &mut self,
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
        let execution = (task, seed);
        let plan = self
            .plan
            .take()
            .filter(|p| p.execution == execution && t > 0);
        let previous_best = match plan {
            // The plan searched last is still being executed.
            Some(mut p) if p.next_step == t && !p.remaining.is_empty() => {
                let action = p.remaining.remove(0);
                let intended = std::iter::once(action)
                    .chain(p.remaining.iter().copied())
                    .collect();
                p.next_step += 1;
                self.plan = Some(p);
                return Ok(Decision {
                    action: Some(action),
                    intended,
                    expanded: 0,
                });
            }
            Some(p) => Some(p.best),
            None => None,
        };
        let (best, best_score, expanded) = self.search(sim, task, history, last, t, seed)?;
        let Some(mut sequence) = best else {
            return Ok(Decision::default());
        };
        if previous_best.is_some_and(|previous| best_score <= previous) {
            return Ok(Decision {
                action: None,
                intended: vec![],
                expanded,
            });
        }
        let intended = sequence.clone();
        let action = sequence.remove(0);
        self.plan = Some(Plan {
            execution,
            next_step: t + 1,
            remaining: sequence,
            best: best_score,
        });
        Ok(Decision {
            action: Some(action),
            intended,
            expanded,
        })
    }

    /// Breadth-first search over every action sequence up to the depth from the trace so far:
    /// the most likely sequence (of any length up to the depth), its score, and how many
    /// sequences were scored.
    fn search<S: Simulator>(
        &self,
        sim: &mut S,
        task: u32,
        history: &[Moment],
        last: Moment,
        t: u32,
        seed: u64,
    ) -> Result<Searched, S::Error> {
        let actions = sim.action_count(task)?;
        let mut counts = vec![0u32; self.features.len()];
        for &m in history {
            self.add_counts(sim, &mut counts, m)?;
        }
        let steps = history.len() as u32;
        // (moment, counts, actions so far); the root moment belongs to the caller.
        let mut frontier = vec![(last, counts, Vec::<u32>::new())];
        let (mut best, mut best_score, mut expanded) = (None::<Vec<u32>>, f64::NEG_INFINITY, 0u64);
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
                    // Strictly better only: of equally likely sequences the first found (the
                    // shortest, then the lowest actions) is kept, deterministically.
                    if score > best_score {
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
        Ok((best, best_score, expanded))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line of cells: action 0 waits, action 1 steps right. Relation 0: moved this step;
    /// relation 1: on cell 3.
    #[derive(Default)]
    struct Line {
        moments: Vec<(u32, u32)>,
    }

    impl Simulator for Line {
        type Error = std::convert::Infallible;
        fn action_count(&mut self, _: u32) -> Result<u32, Self::Error> {
            Ok(2)
        }
        fn idle_action(&mut self, _: u32) -> Result<u32, Self::Error> {
            Ok(0)
        }
        fn reset(&mut self, _: u32, _: u64) -> Result<Moment, Self::Error> {
            self.moments.push((0, 0));
            Ok(self.moments.len() as u32 - 1)
        }
        fn step(&mut self, origin: Moment, action: u32, _: u64) -> Result<Moment, Self::Error> {
            let (cell, _) = self.moments[origin as usize];
            self.moments.push((cell + action, cell));
            Ok(self.moments.len() as u32 - 1)
        }
        fn relations(&mut self, at: Moment) -> Result<Vec<u32>, Self::Error> {
            let (cell, previous) = self.moments[at as usize];
            let mut out = Vec::new();
            if cell != previous {
                out.push(0);
            }
            if cell == 3 {
                out.push(1);
            }
            Ok(out)
        }
        fn fingerprint(&mut self, at: Moment) -> Result<u64, Self::Error> {
            let (cell, previous) = self.moments[at as usize];
            Ok(u64::from(cell) * 1000 + u64::from(previous))
        }
        fn release(&mut self, _: &[Moment]) {}
    }

    #[test]
    fn it_executes_each_searched_sequence_whole_and_stops_when_no_search_improves() {
        let mut ml = MaxLikelihood::new(2);
        // Mostly moving, then on the goal.
        ml.learn(&[vec![], vec![0], vec![0], vec![0, 1]], Label::Success);
        ml.learn(
            &[vec![], vec![0], vec![0], vec![0], vec![0, 1]],
            Label::Success,
        );
        ml.learn(&[vec![], vec![0], vec![0, 1]], Label::Success);
        let mut sim = Line::default();
        let mut history = vec![sim.reset(0, 0).unwrap()];
        let mut searched_at = Vec::new();
        for t in 0..30 {
            let Ok(d) = ml.decide(&mut sim, 0, &history, t, 0);
            let Some(action) = d.action else { break };
            if d.expanded > 0 {
                searched_at.push(t);
            }
            let last = *history.last().unwrap();
            history.push(sim.step(last, action, 0).unwrap());
        }
        let cells: Vec<u32> = history.iter().map(|&m| sim.moments[m as usize].0).collect();
        // It reaches cell 3 and stops there, as its positive trace did.
        assert_eq!(cells.last(), Some(&3), "{cells:?}");
        assert!(
            cells.len() <= 6,
            "it went on after reaching the goal: {cells:?}"
        );
        // Searches happen only where the previous sequence ran out (depth 2: every other step).
        assert_eq!(searched_at[0], 0);
        assert!(
            searched_at.windows(2).all(|w| w[1] - w[0] >= 2),
            "{searched_at:?}"
        );
    }
}
