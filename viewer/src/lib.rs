//! # enact-viewer: every run streamed to Rerun
//!
//! Maps Enact's runtime events to Rerun entities, so a user debugs a verb by looking: where the
//! robot went, which relations held, which stage of the verb machine was active, what the
//! planner intended, and how teaching and experiments went.
//!
//! | entity | what | archetype |
//! |---|---|---|
//! | `world/objects/<name>` | each object: 3D boxes or 2D discs, named, coloured by class | `Boxes3D` / `Points2D` |
//! | `world/headings/<name>` | the heading of each robot, agent and enemy | `Arrows3D` / `Arrows2D` |
//! | `world/trails/<name>` | the path each robot, agent and enemy took so far | `LineStrips3D` / `LineStrips2D` |
//! | `world/objects/<enemy>/goal` | where the enemy is heading | `LineStrips2D` |
//! | `world/plan` | the planner's intended path for the bound robot (A* path, UCT best branch) | `LineStrips3D` / `LineStrips2D` |
//! | `fluents/world`, `fluents/verb` | the true ground fluents and the verb's role-level relations | `TextDocument` |
//! | `verb/relations/<proposition>` | each role-level relation's truth over time | `StateChange` |
//! | `verb/machine` | the verb machine: states typed and coloured, edges labelled, active states lit | `GraphNodes` + `GraphEdges` |
//! | `verb/active`, `verb/outcome` | the active states and the outcome over time | `StateChange` |
//! | `verb/heuristic` | Φ (absent while infinite) | `Scalars` |
//! | `planner/action` | the action chosen | `TextLog` |
//! | `planner/expanded`, `planner/planning_ms`, `planner/plan_length` | search statistics | `Scalars` |
//! | `teaching/label`, `teaching/machine_states`, `teaching/success`, `teaching/log` | one row per teaching episode | `StateChange`, `Scalars`, `TextLog` |
//! | `experiment/<curve>/trajectory-<t>` | each trajectory's success per episode, as it finishes | `Scalars` |
//! | `curves/success/<curve>`, `curves/planning_ms/<curve>` | the learning curves | `Scalars` |
//!
//! Timelines: `step` (within an execution; step 0 is the start state) and `episode` (within
//! teaching and experiments). The planner's rows for a step are logged at the step it decided
//! from, so at step `k` the view shows the state and the plan about to be followed.

mod blueprint;
mod machine;
mod rerun;
mod scene;
mod sink;
mod view;

pub use blueprint::Layout;
pub use machine::MachineView;
pub use scene::Scene;
pub use sink::{Sink, VIEWER_VERSION};
pub use view::{
    check_viewer, process_group_alive, stop_process_group, view, viewer_program, Stopped,
    ViewerOutput, ViewerProcess, STOP_GRACE, VIEWER_PATH_VARIABLE,
};

use enact_exec::{Execution, StepRecord};
use enact_vfsm::dot::MachineDescription;
use rerun::{EntityPath, RecordingStream};

/// The timeline of steps within an execution.
pub const STEP: &str = "step";
/// The timeline of episodes within teaching and experiments.
pub const EPISODE: &str = "episode";

/// What can go wrong while recording.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// A `--rerun` request that makes no sense.
    #[error("--rerun: {0}")]
    Sink(String),
    /// Rerun could not open the sink or log.
    #[error("rerun: {0}")]
    Rerun(#[from] rerun::RecordingStreamError),
    /// The viewer program is missing, the wrong version, or failed.
    #[error("{0}")]
    Viewer(String),
    /// The command was interrupted while the viewer ran; the viewer was stopped.
    #[error("interrupted; the viewer was stopped")]
    Interrupted,
    /// The plan could not be simulated.
    #[error("simulating the plan: {0}")]
    World(#[from] enact_worlds::WorldError),
}

/// A recording in progress: one Rerun stream with Enact's entities and layout.
pub struct Recorder {
    stream: RecordingStream,
    /// The machine last logged, to light its active states step by step.
    machine: Option<MachineView>,
    /// The relational propositions last seen true, to log only their changes.
    relations: std::collections::BTreeMap<String, bool>,
    /// The last outcome and active set logged, likewise.
    last_outcome: Option<String>,
    last_active: Option<String>,
}

impl Recorder {
    /// Opens a recording on `sink` under the application id `enact-<what>` and sends the
    /// blueprint for `layout`.
    pub fn open(sink: &Sink, what: &str, layout: Layout) -> Result<Recorder, ViewerError> {
        let stream = sink.open(&format!("enact-{what}"))?;
        layout.blueprint().send(
            &stream,
            rerun::blueprint::BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )?;
        Ok(Recorder {
            stream,
            machine: None,
            relations: Default::default(),
            last_outcome: None,
            last_active: None,
        })
    }

    /// The underlying stream, for anything this crate does not map.
    pub fn stream(&self) -> &RecordingStream {
        &self.stream
    }

    /// Puts the following rows at teaching episode `episode`.
    pub fn set_episode(&self, episode: u32) {
        self.stream.set_time_sequence(EPISODE, i64::from(episode));
    }

    fn set_step(&self, step: u32) {
        self.stream.set_time_sequence(STEP, i64::from(step));
    }

    /// Logs the verb machine at step 0 (of the current episode); later steps light its active
    /// states. Rerun shows a row only on the timelines it was logged on, so the machine needs a
    /// step like every other row of an execution.
    pub fn log_machine(&mut self, description: &MachineDescription) -> Result<(), ViewerError> {
        self.set_step(0);
        let view = MachineView::new(description);
        view.log(&self.stream)?;
        self.machine = Some(view);
        Ok(())
    }

    /// Logs an execution's start (step 0): the world, its fluents, the verb's relations and
    /// active states. Call [`Recorder::log_step`] for each step after it.
    pub fn log_start(
        &mut self,
        scene: &mut Scene,
        execution: &Execution,
    ) -> Result<(), ViewerError> {
        self.relations.clear();
        self.last_outcome = None;
        self.last_active = None;
        scene.clear_trails();
        self.set_step(0);
        scene.log_world(&self.stream, &execution.start_state)?;
        self.log_fluents(&execution.start_fluents, &execution.start_relational)?;
        // The start's active set is what the first step's tracker started from; the record
        // does not carry it, so the machine's start states stand in.
        if let Some(m) = &self.machine {
            let starts = m.starts();
            self.log_active(&starts, execution.outcome.to_string(), None)?;
        }
        Ok(())
    }

    /// Logs step `record.step` of `execution` (whose steps up to this one are recorded): the
    /// world after the action, the fluents, the machine's active states and outcome, and at the
    /// step before it the action, the plan and the search statistics.
    pub fn log_step(
        &mut self,
        scene: &mut Scene,
        execution: &Execution,
        record: &StepRecord,
    ) -> Result<(), ViewerError> {
        let decided_at = record.step.saturating_sub(1);
        let before = match decided_at {
            0 => &execution.start_state,
            k => &execution.steps[k as usize - 1].state,
        };
        self.set_step(decided_at);
        self.stream.log(
            "planner/action",
            &rerun::TextLog::new(record.action.clone()).with_level(rerun::TextLogLevel::INFO),
        )?;
        self.stream.log(
            "planner/expanded",
            &rerun::Scalars::single(record.expanded as f64),
        )?;
        self.stream.log(
            "planner/planning_ms",
            &rerun::Scalars::single(record.planning_ms),
        )?;
        self.stream.log(
            "planner/plan_length",
            &rerun::Scalars::single(record.intended.len() as f64),
        )?;
        scene.log_plan(
            &self.stream,
            before,
            &record.intended,
            execution.seed,
            decided_at,
        )?;

        self.set_step(record.step);
        scene.log_world(&self.stream, &record.state)?;
        self.log_fluents(&record.fluents, &record.relational)?;
        self.log_active(&record.active, record.outcome.to_string(), record.heuristic)?;
        Ok(())
    }

    /// Logs a whole execution: its start and every step.
    pub fn log_execution(
        &mut self,
        scene: &mut Scene,
        execution: &Execution,
    ) -> Result<(), ViewerError> {
        self.log_start(scene, execution)?;
        for record in &execution.steps {
            self.log_step(scene, execution, record)?;
        }
        Ok(())
    }

    fn log_fluents(&mut self, world: &[String], verb: &[String]) -> Result<(), ViewerError> {
        self.stream.log(
            "fluents/world",
            &rerun::TextDocument::from_markdown(bullets(world)),
        )?;
        self.stream.log(
            "fluents/verb",
            &rerun::TextDocument::from_markdown(bullets(verb)),
        )?;
        // Each relation's lane changes only when its truth does.
        for (name, held) in self.relations.iter_mut() {
            let now = verb.contains(name);
            if now != *held {
                *held = now;
                self.stream
                    .log(relation_path(name), &rerun::StateChange::single(truth(now)))?;
            }
        }
        for name in verb {
            if !self.relations.contains_key(name) {
                self.relations.insert(name.clone(), true);
                self.stream.log(
                    relation_path(name),
                    &rerun::StateChange::single(truth(true)),
                )?;
            }
        }
        Ok(())
    }

    fn log_active(
        &mut self,
        active: &[u32],
        outcome: String,
        heuristic: Option<u32>,
    ) -> Result<(), ViewerError> {
        if let Some(m) = &self.machine {
            m.log_active(&self.stream, active)?;
        }
        let names = active
            .iter()
            .map(|s| format!("s{s}"))
            .collect::<Vec<_>>()
            .join(" ");
        if self.last_active.as_deref() != Some(names.as_str()) {
            self.stream
                .log("verb/active", &rerun::StateChange::single(names.clone()))?;
            self.last_active = Some(names);
        }
        if self.last_outcome.as_deref() != Some(outcome.as_str()) {
            self.stream
                .log("verb/outcome", &rerun::StateChange::single(outcome.clone()))?;
            self.last_outcome = Some(outcome);
        }
        if let Some(h) = heuristic {
            self.stream
                .log("verb/heuristic", &rerun::Scalars::single(f64::from(h)))?;
        }
        Ok(())
    }

    /// Logs one teaching episode's numbers at episode `episode`: the teacher's label, whether
    /// the teacher demonstrated, the learned machine's size.
    pub fn log_episode(
        &self,
        episode: u32,
        scenario: &str,
        label: &str,
        demonstration: Option<&str>,
        machine_states: usize,
    ) -> Result<(), ViewerError> {
        self.set_episode(episode);
        self.stream.log(
            "teaching/label",
            &rerun::StateChange::single(label.to_string()),
        )?;
        self.stream.log(
            "teaching/success",
            &rerun::Scalars::single(f64::from(u8::from(label == "success"))),
        )?;
        self.stream.log(
            "teaching/machine_states",
            &rerun::Scalars::single(machine_states as f64),
        )?;
        let demo = demonstration.map_or(String::new(), |d| format!("; demonstrated: {d}"));
        self.stream.log(
            "teaching/log",
            &rerun::TextLog::new(format!(
                "episode {episode}: {scenario}: {label}{demo}; {machine_states} states"
            )),
        )?;
        Ok(())
    }

    /// Logs one finished experiment trajectory: its success (0 or 1) per episode.
    pub fn log_trajectory(
        &self,
        curve: &str,
        trajectory: u32,
        successes: &[(u32, bool)],
    ) -> Result<(), ViewerError> {
        let path = EntityPath::from(vec![
            "experiment".into(),
            curve.into(),
            format!("trajectory-{trajectory}").into(),
        ]);
        for &(episode, success) in successes {
            self.set_episode(episode);
            self.stream.log(
                path.clone(),
                &rerun::Scalars::single(f64::from(u8::from(success))),
            )?;
        }
        Ok(())
    }

    /// Logs a learning curve's points: (episode, success rate, mean planning ms).
    pub fn log_curve(&self, curve: &str, points: &[(u32, f64, f64)]) -> Result<(), ViewerError> {
        let success = EntityPath::from(vec!["curves".into(), "success".into(), curve.into()]);
        let planning = EntityPath::from(vec!["curves".into(), "planning_ms".into(), curve.into()]);
        for &(episode, rate, ms) in points {
            self.set_episode(episode);
            self.stream
                .log(success.clone(), &rerun::Scalars::single(rate))?;
            self.stream
                .log(planning.clone(), &rerun::Scalars::single(ms))?;
        }
        Ok(())
    }

    /// Flushes everything to the sink and closes it. A file is complete when this returns.
    pub fn finish(self) -> Result<(), ViewerError> {
        // Bounded: a viewer that went away must not hang the command that recorded.
        self.stream
            .flush_with_timeout(std::time::Duration::from_secs(30))
            .map_err(|e| ViewerError::Viewer(format!("rerun: flushing the recording: {e}")))?;
        self.stream.disconnect();
        Ok(())
    }
}

/// An execution streamed as it happens (the observer of `enact_exec::execute_observed`).
/// Logging errors are kept and reported by [`LiveRecording::finish`]: the execution goes on.
pub struct LiveRecording {
    recorder: Recorder,
    scene: Scene,
    error: Option<ViewerError>,
}

impl LiveRecording {
    /// A live recording of executions in `scenario` under `binding` (`Role=object,...`).
    pub fn new(recorder: Recorder, scenario: &enact_worlds::Scenario, binding: &str) -> Self {
        LiveRecording {
            recorder,
            scene: Scene::for_binding(scenario, binding),
            error: None,
        }
    }

    /// Logs what is new in the execution so far: its start, or its last step.
    pub fn observe(&mut self, so_far: &Execution) {
        if self.error.is_some() {
            return;
        }
        let result = match so_far.steps.last() {
            None => self.recorder.log_start(&mut self.scene, so_far),
            Some(step) => self.recorder.log_step(&mut self.scene, so_far, step),
        };
        self.error = result.err();
    }

    /// Flushes the recording, or returns the first logging error.
    pub fn finish(self) -> Result<(), ViewerError> {
        match self.error {
            Some(e) => Err(e),
            None => self.recorder.finish(),
        }
    }
}

fn bullets(items: &[String]) -> String {
    if items.is_empty() {
        return "*(none)*".to_string();
    }
    items.iter().map(|s| format!("- `{s}`\n")).collect()
}

fn truth(held: bool) -> &'static str {
    if held {
        "true"
    } else {
        "false"
    }
}

fn relation_path(name: &str) -> EntityPath {
    EntityPath::from(vec!["verb".into(), "relations".into(), name.into()])
}
