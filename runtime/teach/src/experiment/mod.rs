//! Figure 2: learning curves of the VFSM and the baselines.
//!
//! A curve is a method teaching a verb in a world over many learning trajectories; a trajectory
//! is the verb's scenario set in a random order with its own seed, one teaching episode per
//! scenario. The bootstrapped go-via curve teaches `go` and, after each `go` episode, executes
//! `go-via := go(W) then go(T)` composed from the current `go` in the next go-via scenario
//! (which teaches nothing), so it is plotted against the number of `go` episodes.
//!
//! Trajectories are independent, so they run in parallel; each is a pure function of its seed,
//! so the results do not depend on how many threads ran them, and what two of them would
//! compute alike is computed once ([`Shared`]).

use crate::baselines::{Baseline, Engine};
use crate::method::{composed, Method, MethodKind, Vfsm};
use crate::protocol::{episode_seed, scenario_index, Demonstrations};
use crate::scenarios::{builtin, Task};
use crate::teacher::Teacher;
use crate::TeachError;
use enact_planning::seeds;
use enact_vfsm::{Label, Signature, VerbModel};
use enact_worlds::WorldKind;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

mod file;
mod shared;
pub use file::{Experiment, FIGURE2, IRL_PADDING, MAX_RUNS};
use shared::{ComposedOutcome, TeachingRun};
pub use shared::{Reuse, Shared};

/// One learning curve.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Curve {
    /// A unique name, e.g. `go-2d-vfsm`.
    pub id: String,
    /// The verb whose executions are scored.
    pub verb: String,
    /// `2d` or `3d`.
    pub world: String,
    /// The method.
    pub method: MethodKind,
    /// For a bootstrapped curve: the verb that is taught instead (`go`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taught: Option<String>,
    /// For a bootstrapped curve: the definition that composes the scored verb from the taught
    /// one (`go-via(Robot,Waypoint,Target) = go(Robot,Waypoint) then go(Robot,Target)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<String>,
    /// The scenarios taught (`None`: the built-in set of the taught verb).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenarios: Option<ScenarioSet>,
    /// For a bootstrapped curve: the scenarios the composed verb is scored in (`None`: the
    /// built-in set of the scored verb).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored_scenarios: Option<ScenarioSet>,
    /// Trajectories of this curve (`None`: the experiment's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectories: Option<u32>,
    /// Episodes per trajectory (`None`: the experiment's, else the scenario set's size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<u32>,
    /// The seed its trajectories' seeds are drawn from (`None`: the experiment's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// When the teacher demonstrates: after a failure (Algorithm 2, the default) or after
    /// every episode (the authors' experiments).
    #[serde(default, skip_serializing_if = "Demonstrations::is_default")]
    pub demonstrate: Demonstrations,
}

/// A folder of scenarios, read: each file's name and text travel with the curve.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioSet {
    /// The folder, as the experiment file named it (resolved against the file's folder).
    pub folder: String,
    /// Its `*.toml` files, sorted by name.
    pub files: Vec<ScenarioFile>,
}

/// One scenario file of a [`ScenarioSet`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioFile {
    /// Its path.
    pub name: String,
    /// Its TOML text.
    pub text: String,
}

impl ScenarioSet {
    /// The set's tasks, each checked to be a scenario of `world`.
    pub fn tasks(&self, world: WorldKind) -> Result<Vec<Task>, TeachError> {
        self.files
            .iter()
            .map(|f| {
                let task = Task::parse(&f.name, &f.text)?;
                if task.scenario.world != world {
                    return Err(TeachError::Scenarios(format!(
                        "{} is a scenario of the {} world, not the {} world",
                        f.name,
                        enact_worlds::world_name(task.scenario.world),
                        enact_worlds::world_name(world)
                    )));
                }
                Ok(task)
            })
            .collect()
    }
}

impl Curve {
    /// The world.
    pub fn world_kind(&self) -> Result<WorldKind, TeachError> {
        crate::lexicon::parse_world(&self.world)
    }

    /// The verb taught: the scored verb, or for a bootstrapped curve the verb it is built on.
    pub fn taught_verb(&self) -> &str {
        self.taught.as_deref().unwrap_or(&self.verb)
    }

    /// The scenarios taught.
    pub fn tasks(&self) -> Result<Vec<Task>, TeachError> {
        let world = self.world_kind()?;
        match &self.scenarios {
            Some(set) => set.tasks(world),
            None => builtin(world, self.taught_verb()),
        }
    }

    /// For a bootstrapped curve, the scenarios the composed verb is scored in.
    pub fn scored_tasks(&self) -> Result<Vec<Task>, TeachError> {
        let world = self.world_kind()?;
        match &self.scored_scenarios {
            Some(set) => set.tasks(world),
            None => builtin(world, &self.verb),
        }
    }
}

/// Every curve of Figure 2 (`experiments/figure2.toml`).
pub fn figure2_curves() -> Vec<Curve> {
    // The embedded file is checked by a test; a broken one gives no curve rather than a panic.
    Experiment::figure2().map(|e| e.curves).unwrap_or_default()
}

/// The extra curves beside Figure 2 (`experiments/irl-padding.toml`): IRL without padding on
/// go, for the paper's claim that IRL succeeds on go only with padded demonstrations.
pub fn extra_curves() -> Vec<Curve> {
    Experiment::irl_padding()
        .map(|e| e.curves)
        .unwrap_or_default()
}

/// The quick set: both VFSM learners and ML on go in both worlds.
pub fn quick_curves() -> Vec<Curve> {
    figure2_curves()
        .into_iter()
        .filter(|c| c.verb == "go" && c.method != MethodKind::Irl)
        .collect()
}

/// One episode of one trajectory: a row of the CSV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The curve.
    pub curve: String,
    /// The method.
    pub method: MethodKind,
    /// The verb scored.
    pub verb: String,
    /// The world.
    pub world: String,
    /// 0-based trajectory.
    pub trajectory: u32,
    /// 1-based episode (for a bootstrapped curve: `go` episodes so far).
    pub episode: u32,
    /// The scenario executed.
    pub scenario: String,
    /// Its seed.
    pub seed: u64,
    /// The teacher's label.
    pub label: Label,
    /// Planning time of the scored execution (ms).
    pub planning_ms: f64,
    /// Steps it took.
    pub steps: u32,
    /// Size of the learned model (machine states; parameters for the baselines).
    pub machine_size: usize,
    /// The label of the teacher's demonstration, if any.
    #[serde(default)]
    pub demonstration: Option<Label>,
    /// Planning time spent teaching in this episode (ms): the scored execution's, or for a
    /// bootstrapped curve the taught verb's execution.
    pub teaching_ms: f64,
}

/// The settings of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Trajectories per curve.
    pub trajectories: u32,
    /// The run's seed; trajectory `i` of every curve uses `mix(seed, i)`.
    pub seed: u64,
    /// Episodes per trajectory; `None` is the size of the scenario set.
    pub episodes: Option<u32>,
    /// Worker threads.
    pub threads: usize,
    /// Where the baselines run.
    pub engine: Engine,
}

/// The curves a run asks for: the comma-separated `ids` (of Figure 2 or the extra curves), else
/// the quick set when `quick`, else every curve of Figure 2.
pub fn select_curves(ids: Option<&str>, quick: bool) -> Result<Vec<Curve>, TeachError> {
    let figure = figure2_curves();
    match (ids, quick) {
        (Some(list), _) => {
            let mut all = figure;
            all.extend(extra_curves());
            list.split(',')
                .map(|id| {
                    all.iter()
                        .find(|c| c.id == id.trim())
                        .cloned()
                        .ok_or_else(|| TeachError::UnknownCurve {
                            id: id.trim().to_string(),
                            known: all.iter().map(|c| c.id.clone()).collect(),
                        })
                })
                .collect()
        }
        (None, true) => Ok(quick_curves()),
        (None, false) => Ok(figure),
    }
}

/// Only the curves of `curves` whose ids are in the comma-separated `ids` (all when `None`), in
/// the order asked.
pub fn filter_curves(curves: Vec<Curve>, ids: Option<&str>) -> Result<Vec<Curve>, TeachError> {
    let Some(list) = ids else { return Ok(curves) };
    list.split(',')
        .map(|id| {
            curves
                .iter()
                .find(|c| c.id == id.trim())
                .cloned()
                .ok_or_else(|| TeachError::UnknownCurve {
                    id: id.trim().to_string(),
                    known: curves.iter().map(|c| c.id.clone()).collect(),
                })
        })
        .collect()
}

/// One trajectory of one curve, as a run plans it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrajectoryPlan {
    /// The curve's index.
    pub curve: usize,
    /// 0-based trajectory.
    pub trajectory: u32,
    /// Its seed.
    pub seed: u64,
    /// Episodes (`None`: the size of the curve's scenario set).
    pub episodes: Option<u32>,
}

/// Every trajectory of a run, curve by curve: a curve's own trajectories, seed and episodes
/// where it has them, else the settings'.
pub fn plan(curves: &[Curve], settings: &Settings) -> Vec<TrajectoryPlan> {
    curves
        .iter()
        .enumerate()
        .flat_map(|(c, curve)| {
            let seed = curve.seed.unwrap_or(settings.seed);
            let episodes = curve.episodes.or(settings.episodes);
            (0..curve.trajectories.unwrap_or(settings.trajectories)).map(move |t| TrajectoryPlan {
                curve: c,
                trajectory: t,
                seed: trajectory_seed(seed, t),
                episodes,
            })
        })
        .collect()
}

/// The seed of trajectory `i`.
pub fn trajectory_seed(seed: u64, i: u32) -> u64 {
    seeds::TRAJECTORY.seed(seed, u64::from(i))
}

/// Runs one trajectory of one curve. What another trajectory of the run already computed (the
/// same teaching, the same demonstration) is taken from `shared` (see [`Shared`]); the records
/// are the same either way.
pub fn run_trajectory(
    curve: &Curve,
    trajectory: u32,
    seed: u64,
    episodes: Option<u32>,
    engine: Engine,
    shared: &Shared,
) -> Result<Vec<Record>, TeachError> {
    let world = curve.world_kind()?;
    let tasks = curve.tasks()?;
    let n = episodes.unwrap_or(tasks.len() as u32);
    // For a bootstrapped curve: the scored verb's scenarios and teacher.
    let scored = match &curve.taught {
        Some(_) => Some((
            curve.scored_tasks()?,
            Teacher::builtin(world, &curve.verb)?,
            curve.definition.as_deref().ok_or_else(|| {
                TeachError::Invalid(format!(
                    "curve {}: a bootstrapped curve needs its definition",
                    curve.id
                ))
            })?,
        )),
        None => None,
    };
    let teaching = TeachingRun {
        world,
        verb: curve.taught_verb(),
        method: curve.method,
        tasks: &tasks,
        seed,
        episodes: n,
        demonstrate: curve.demonstrate,
        engine,
    };
    let taught = shared.teaching(&teaching)?;
    let mut out = Vec::new();
    for (k, episode) in (0..n).zip(taught.iter()) {
        let e = &episode.episode;
        let record =
            |scenario: &str, seed, label, planning_ms, steps, machine_size, demonstration| Record {
                curve: curve.id.clone(),
                method: curve.method,
                verb: curve.verb.clone(),
                world: curve.world.clone(),
                trajectory,
                episode: k + 1,
                scenario: scenario.to_string(),
                seed,
                label,
                planning_ms,
                steps,
                machine_size,
                demonstration,
                teaching_ms: e.planning_ms,
            };
        let record = match &scored {
            None => record(
                &e.scenario,
                e.seed,
                e.label,
                e.planning_ms,
                e.steps,
                e.machine_size,
                e.demonstration,
            ),
            Some((via_tasks, via_teacher, definition)) => {
                // Only the VFSM can be composed; the curve list pairs bootstrapping with it.
                let go = episode.model.clone().ok_or_else(|| {
                    TeachError::Invalid(format!(
                        "curve {}: only a VFSM can be composed, not {}",
                        curve.id,
                        curve.method.name()
                    ))
                })?;
                let mut parts = HashMap::new();
                parts.insert(curve.taught_verb().to_string(), go);
                let model = composed(definition, &parts)?;
                let size = model.machine().state_count();
                let via_task = &via_tasks[scenario_index(
                    seeds::DEFINED_VERB_EPISODES.salted(seed),
                    k,
                    via_tasks.len(),
                )];
                let via_seed = episode_seed(seeds::DEFINED_VERB_EPISODES.salted(seed), k);
                let outcome =
                    shared.composed_execution(world, &model, via_task, via_seed, || {
                        let mut via = Vfsm::new(world, model.clone());
                        let execution = Method::execute(&mut via, via_task, via_seed)?;
                        Ok(ComposedOutcome {
                            label: via_teacher.label(&execution.trace().states)?,
                            planning_ms: execution.planning_ms(),
                            steps: execution.steps.len() as u32,
                        })
                    })?;
                record(
                    &via_task.name,
                    via_seed,
                    outcome.label,
                    outcome.planning_ms,
                    outcome.steps,
                    size,
                    None,
                )
            }
        };
        out.push(record);
    }
    Ok(out)
}

/// Sorts records by curve (in `curves` order), trajectory and episode: the order of the CSV,
/// whoever ran them and in whichever order they finished.
pub fn sort_records(curves: &[Curve], records: &mut [Record]) {
    let order: HashMap<&str, usize> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| (c.id.as_str(), i))
        .collect();
    records.sort_by_key(|r| {
        (
            order.get(r.curve.as_str()).copied(),
            r.trajectory,
            r.episode,
        )
    });
}

/// Runs every (curve, trajectory) on `settings.threads` threads. `progress` is called after
/// each trajectory with the number done and the total. Records come back sorted by curve,
/// trajectory and episode.
pub fn run(
    curves: &[Curve],
    settings: &Settings,
    progress: &(dyn Fn(usize, usize, &[Record]) + Sync),
) -> Result<Vec<Record>, TeachError> {
    let jobs = plan(curves, settings);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Record>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<TeachError>> = Mutex::new(None);
    let shared = Shared::default();
    crate::parallel::work_queue(&jobs, settings.threads, |job| {
        let (curve, t) = (&curves[job.curve], job.trajectory);
        match run_trajectory(curve, t, job.seed, job.episodes, settings.engine, &shared) {
            Ok(records) => {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n, jobs.len(), &records);
                results
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .extend(records);
                ControlFlow::Continue(())
            }
            Err(e) => {
                *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(TeachError::Invalid(
                    format!("{} trajectory {t}: {e}", curve.id),
                ));
                ControlFlow::Break(())
            }
        }
    });
    shared.log_reuse();
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut records = results.into_inner().unwrap_or_else(|p| p.into_inner());
    sort_records(curves, &mut records);
    Ok(records)
}

/// Per curve, per episode: the fraction of trajectories that succeeded, its standard deviation
/// across trajectories, and the mean planning time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// The curve.
    pub curve: String,
    /// 1-based episode.
    pub episode: u32,
    /// Trajectories with this episode.
    pub trajectories: u32,
    /// Fraction of them whose execution succeeded.
    pub success: f64,
    /// Standard deviation of success (0/1) across trajectories.
    pub success_sd: f64,
    /// The 95% Wilson score interval of the success fraction: low end.
    pub success_ci_low: f64,
    /// Its high end.
    pub success_ci_high: f64,
    /// Mean planning time (ms).
    pub planning_ms: f64,
    /// Standard deviation of planning time (ms).
    pub planning_sd: f64,
    /// Mean learned-model size.
    pub machine_size: f64,
}

/// The curves' points.
pub fn summarise(curves: &[Curve], records: &[Record]) -> Vec<Point> {
    let mut out = Vec::new();
    for c in curves {
        let mine: Vec<&Record> = records.iter().filter(|r| r.curve == c.id).collect();
        let last = mine.iter().map(|r| r.episode).max().unwrap_or(0);
        for k in 1..=last {
            let at: Vec<&&Record> = mine.iter().filter(|r| r.episode == k).collect();
            let n = at.len() as f64;
            if at.is_empty() {
                continue;
            }
            let mean = |f: &dyn Fn(&Record) -> f64| at.iter().map(|r| f(r)).sum::<f64>() / n;
            let sd = |f: &dyn Fn(&Record) -> f64, m: f64| {
                (at.iter().map(|r| (f(r) - m).powi(2)).sum::<f64>() / n).sqrt()
            };
            let succ = |r: &Record| f64::from(u8::from(r.label == Label::Success));
            let plan = |r: &Record| r.planning_ms;
            let (s, p) = (mean(&succ), mean(&plan));
            let (ci_low, ci_high) = wilson(s, n);
            out.push(Point {
                curve: c.id.clone(),
                episode: k,
                trajectories: at.len() as u32,
                success: s,
                success_sd: sd(&succ, s),
                success_ci_low: ci_low,
                success_ci_high: ci_high,
                planning_ms: p,
                planning_sd: sd(&plan, p),
                machine_size: mean(&|r: &Record| r.machine_size as f64),
            });
        }
    }
    out
}

/// The 95% Wilson score interval of a success fraction `p` over `n` trials: unlike
/// `p ± 1.96·sd`, it stays inside [0, 1] and is not empty at 0% or 100% (with 15 trajectories
/// and no success, the rate may still be up to 20%).
pub fn wilson(p: f64, n: f64) -> (f64, f64) {
    if n <= 0.0 {
        return (0.0, 1.0);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let z2 = Z * Z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    // The interval holds p; rounding may put an end a hair past it.
    ((centre - half).clamp(0.0, p), (centre + half).clamp(p, 1.0))
}

/// The CSV of the records (one row per trajectory and episode).
pub fn to_csv(records: &[Record]) -> String {
    let mut out = String::from(
        "curve,method,verb,world,trajectory,episode,scenario,seed,label,success,planning_ms,steps,machine_size,demonstration,teaching_ms\n",
    );
    for r in records {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{:.3},{},{},{},{:.3}\n",
            r.curve,
            r.method.name(),
            r.verb,
            r.world,
            r.trajectory,
            r.episode,
            r.scenario,
            r.seed,
            r.label,
            u8::from(r.label == Label::Success),
            r.planning_ms,
            r.steps,
            r.machine_size,
            r.demonstration.map_or(String::new(), |l| l.to_string()),
            r.teaching_ms,
        ));
    }
    out
}

/// The CSV of the curves' points (one row per curve and episode).
pub fn points_csv(points: &[Point]) -> String {
    let mut out = String::from(
        "curve,episode,trajectories,success,success_sd,success_ci95_low,success_ci95_high,planning_ms,planning_sd,machine_size\n",
    );
    for p in points {
        out.push_str(&format!(
            "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.3},{:.3},{:.2}\n",
            p.curve,
            p.episode,
            p.trajectories,
            p.success,
            p.success_sd,
            p.success_ci_low,
            p.success_ci_high,
            p.planning_ms,
            p.planning_sd,
            p.machine_size
        ));
    }
    out
}

/// A Markdown table of mean planning time (s) per episode (columns) per curve (rows).
pub fn planning_table(curves: &[Curve], points: &[Point]) -> String {
    let last = points.iter().map(|p| p.episode).max().unwrap_or(0);
    let mut out = String::from("| curve |");
    for k in 1..=last {
        out.push_str(&format!(" {k} |"));
    }
    out.push_str(" all |\n|---|");
    for _ in 0..=last {
        out.push_str("---:|");
    }
    out.push('\n');
    for c in curves {
        let mine: Vec<&Point> = points.iter().filter(|p| p.curve == c.id).collect();
        if mine.is_empty() {
            continue;
        }
        out.push_str(&format!("| {} |", c.id));
        for k in 1..=last {
            match mine.iter().find(|p| p.episode == k) {
                Some(p) => out.push_str(&format!(" {:.2} |", p.planning_ms / 1e3)),
                None => out.push_str(" |"),
            }
        }
        let total: f64 = mine.iter().map(|p| p.planning_ms).sum::<f64>() / 1e3;
        out.push_str(&format!(" {total:.1} |\n"));
    }
    out
}

/// A fresh learner of `kind` for a verb; the baselines run natively or as their components
/// (the VFSM runs natively here; `enact verb` runs it as its component).
pub fn learner(
    kind: MethodKind,
    world: WorldKind,
    signature: Signature,
    engine: Engine,
) -> Result<Box<dyn Method>, TeachError> {
    Ok(match kind {
        MethodKind::Vfsm => Box::new(Vfsm::new(world, VerbModel::new(signature))),
        MethodKind::VfsmSignature => Box::new(Vfsm::new(
            world,
            VerbModel::with_learner(signature, enact_vfsm::Learner::signature()),
        )),
        kind => Box::new(Baseline::new(kind, signature, engine)?),
    })
}
