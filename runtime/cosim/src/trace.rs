//! Assembling a run's messages into the execution record `enact execute` prints, so a
//! co-simulated run can be compared with a plain one field by field.

use crate::context::{render_observed, RunContext};
use crate::graph::Port;
use crate::message::{Body, Envelope};
use crate::CosimError;
use enact_exec::{Execution, StepRecord};
use enact_vfsm::{BitSet, Label, Outcome};
use std::collections::BTreeMap;

#[derive(Clone)]
struct Stage {
    observed: Vec<u64>,
    active: Vec<u32>,
    outcome: Outcome,
    heuristic: Option<u32>,
}

#[derive(Clone)]
struct PlanRecord {
    intended: Vec<u32>,
    expanded: u64,
    reaches_goal: bool,
    planning_ms: f64,
}

/// Collects a run's messages, in any order, into an [`Execution`].
pub struct TraceBuilder {
    verb: String,
    binding: String,
    seed: u64,
    action_names: Vec<String>,
    fluent_names: Vec<String>,
    propositions: Vec<String>,
    states: BTreeMap<u32, Vec<f64>>,
    fluents: BTreeMap<u32, Vec<u64>>,
    stages: BTreeMap<u32, Stage>,
    actions: BTreeMap<u32, Option<u32>>,
    plans: BTreeMap<u32, PlanRecord>,
    label: Option<Label>,
}

impl TraceBuilder {
    /// An empty record of a run of `context` with `seed`.
    pub fn new(context: &RunContext, seed: u64) -> TraceBuilder {
        let signature = context.verb.signature();
        TraceBuilder {
            verb: signature.to_string(),
            binding: context.binding.display(signature),
            seed,
            action_names: Vec::new(),
            fluent_names: Vec::new(),
            propositions: Vec::new(),
            states: BTreeMap::new(),
            fluents: BTreeMap::new(),
            stages: BTreeMap::new(),
            actions: BTreeMap::new(),
            plans: BTreeMap::new(),
            label: None,
        }
    }

    /// Takes one message (from the topic of `port`).
    pub fn push(&mut self, port: Port, envelope: Envelope) -> Result<(), CosimError> {
        let k = envelope.step;
        match (port, envelope.body) {
            (Port::State, Body::State { state, vocabulary }) => {
                if let Some(v) = vocabulary {
                    self.action_names = v.actions;
                }
                self.states.insert(k, state);
            }
            (Port::Fluents, Body::Fluents { words, declared }) => {
                if let Some(d) = declared {
                    self.fluent_names = d.names;
                }
                self.fluents.insert(k, words);
            }
            (
                Port::Stage,
                Body::Stage {
                    observed,
                    active,
                    outcome,
                    heuristic,
                    propositions,
                },
            ) => {
                if let Some(p) = propositions {
                    self.propositions = p;
                }
                self.stages.insert(
                    k,
                    Stage {
                        observed,
                        active,
                        outcome,
                        heuristic,
                    },
                );
            }
            (Port::Action, Body::Action { action }) => {
                self.actions.insert(k, action);
            }
            (
                Port::Plan,
                Body::Plan {
                    intended,
                    expanded,
                    reaches_goal,
                    planning_ms,
                },
            ) => {
                self.plans.insert(
                    k,
                    PlanRecord {
                        intended,
                        expanded,
                        reaches_goal,
                        planning_ms,
                    },
                );
            }
            (Port::Label, Body::Label { label }) => self.label = Some(label),
            (port, body) => {
                return Err(CosimError::Protocol(format!(
                    "a {body:?} message on the {} topic",
                    port.name()
                )))
            }
        }
        Ok(())
    }

    /// The step whose action ended the run, once known.
    pub fn end(&self) -> Option<u32> {
        self.actions
            .iter()
            .find(|(_, a)| a.is_none())
            .map(|(&k, _)| k)
    }

    /// The teacher's label, once sent.
    pub fn label(&self) -> Option<Label> {
        self.label
    }

    /// The first message the run still waits for: its step and port (`None` once complete).
    pub fn awaited(&self, has_teacher: bool) -> Option<(u32, Port)> {
        let mut k = 0;
        loop {
            if !self.states.contains_key(&k) {
                return Some((k, Port::State));
            }
            if !self.fluents.contains_key(&k) {
                return Some((k, Port::Fluents));
            }
            if !self.stages.contains_key(&k) {
                return Some((k, Port::Stage));
            }
            match self.actions.get(&k) {
                None => return Some((k, Port::Action)),
                Some(None) if has_teacher && self.label.is_none() => return Some((k, Port::Label)),
                Some(None) => return None,
                Some(Some(_)) if !self.plans.contains_key(&k) => return Some((k, Port::Plan)),
                Some(Some(_)) => k += 1,
            }
        }
    }

    /// The most recent step whose messages are all in.
    pub fn complete_steps(&self) -> u32 {
        let mut k = 0;
        while self.actions.get(&k).is_some_and(Option::is_some) && self.step_record(k + 1).is_some()
        {
            k += 1;
        }
        k
    }

    fn names(&self, words: &[u64]) -> Vec<String> {
        BitSet::from_words(words)
            .iter()
            .filter_map(|i| self.fluent_names.get(i as usize).cloned())
            .collect()
    }

    fn action_name(&self, a: u32) -> String {
        self.action_names
            .get(a as usize)
            .cloned()
            .unwrap_or_else(|| a.to_string())
    }

    /// Step record `j` (1-based): the action and plan of step `j - 1`, then step `j`'s state.
    fn step_record(&self, j: u32) -> Option<StepRecord> {
        let action = (*self.actions.get(&(j - 1))?)?;
        let plan = self.plans.get(&(j - 1))?;
        let stage = self.stages.get(&j)?;
        Some(StepRecord {
            step: j,
            action: self.action_name(action),
            planning_ms: plan.planning_ms,
            expanded: plan.expanded,
            intended: plan.intended.iter().map(|&a| self.action_name(a)).collect(),
            plan_reaches_goal: plan.reaches_goal,
            state: self.states.get(&j)?.clone(),
            fluents: self.names(self.fluents.get(&j)?),
            relational: render_observed(&stage.observed, &self.propositions),
            active: stage.active.clone(),
            outcome: stage.outcome,
            heuristic: stage.heuristic,
        })
    }

    /// The execution up to the latest complete step (at most `upto`), once the start is in.
    pub fn so_far(&self, upto: u32) -> Option<Execution> {
        let start = self.stages.get(&0)?;
        let mut steps = Vec::new();
        for j in 1..=upto.min(self.complete_steps()) {
            steps.push(self.step_record(j)?);
        }
        Some(Execution {
            verb: self.verb.clone(),
            binding: self.binding.clone(),
            seed: self.seed,
            outcome: steps.last().map_or(start.outcome, |s| s.outcome),
            start_state: self.states.get(&0)?.clone(),
            start_fluents: self.names(self.fluents.get(&0)?),
            start_relational: render_observed(&start.observed, &self.propositions),
            steps,
        })
    }

    /// The whole execution, once the run has ended and every message is in.
    pub fn execution(&self) -> Option<Execution> {
        let end = self.end()?;
        if self.complete_steps() < end {
            return None;
        }
        self.so_far(end)
    }
}

/// Opens a live Rerun recording of a run.
pub fn open_recording(
    sink: &enact_viewer::Sink,
    context: &RunContext,
) -> Result<enact_viewer::LiveRecording, CosimError> {
    let viewer = |e: enact_viewer::ViewerError| CosimError::Plugin(format!("Rerun: {e}"));
    let mut recorder = enact_viewer::Recorder::open(
        sink,
        "run",
        enact_viewer::Layout::Execution {
            three_d: context.scenario.world == enact_worlds::WorldKind::ThreeD,
        },
    )
    .map_err(viewer)?;
    recorder
        .log_machine(&enact_vfsm::dot::describe(&context.verb))
        .map_err(viewer)?;
    Ok(enact_viewer::LiveRecording::new(
        recorder,
        &context.scenario,
        &context.binding.display(context.verb.signature()),
    ))
}

/// A Rerun recording fed from a [`TraceBuilder`]: the start, then each step once, in order,
/// as soon as its messages are all in.
pub struct LiveView {
    recording: enact_viewer::LiveRecording,
    logged: Option<u32>,
}

impl LiveView {
    /// Opens the recording.
    pub fn open(sink: &enact_viewer::Sink, context: &RunContext) -> Result<LiveView, CosimError> {
        Ok(LiveView {
            recording: open_recording(sink, context)?,
            logged: None,
        })
    }

    /// Logs whatever has become complete since the last call.
    pub fn update(&mut self, trace: &TraceBuilder) {
        loop {
            let next = self.logged.map_or(0, |k| k + 1);
            if next > 0 && next > trace.complete_steps() {
                return;
            }
            match trace.so_far(next) {
                Some(so_far) if so_far.steps.len() as u32 == next => {
                    self.recording.observe(&so_far);
                    self.logged = Some(next);
                }
                _ => return,
            }
        }
    }

    /// Flushes the recording.
    pub fn finish(self) -> Result<(), CosimError> {
        self.recording
            .finish()
            .map_err(|e| CosimError::Plugin(format!("recording to Rerun: {e}")))
    }
}
