//! What the trajectories of one run share. A trajectory is a pure function of its curve and
//! seed, so where two of them would compute the same thing, the second takes the first's:
//!
//! - **the teaching of a verb by one learner over one trajectory**: a bootstrapped curve
//!   (`go-via` composed from `go`) teaches `go` exactly as the `go` curve of its learner does,
//!   and only adds the composed verb's executions;
//! - **the teacher's demonstration** of a verb in a scenario with an episode's seed: the same
//!   whichever method is taught, so the four methods of a verb share every demonstration;
//! - **an execution of a composed verb** in a scenario with a seed: the two bootstrapped
//!   curves compose `go-via` from their own `go`, and where both learners have learned the
//!   same `go` (in Figure 2, after the first episode: one demonstration), the composed
//!   machines are the same and so is the execution.
//!
//! Each result is computed once, by whichever trajectory asks first; one that asks while it
//! is being computed waits for it. A failure is not kept (the next to ask tries again).

use super::learner;
use crate::method::MethodKind;
use crate::protocol::{episode_seed, scenario_index, Demonstrations, Episode};
use crate::scenarios::Task;
use crate::session::{run_episode, Demonstration, Judge};
use crate::teacher::Teacher;
use crate::TeachError;
use enact_exec::{Engine, Execution};
use enact_vfsm::{Label, VerbModel};
use enact_worlds::WorldKind;
use std::collections::HashMap;
use std::hash::Hash;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// The results one run's trajectories share (one per run, or per worker process).
#[derive(Default)]
pub struct Shared {
    teachings: Memo<TeachingKey, Vec<TaughtEpisode>>,
    demonstrations: Memo<DemonstrationKey, Demonstration>,
    composed_executions: Memo<ComposedKey, ComposedOutcome>,
}

/// How often a shared result was computed and how often it was taken ready.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reuse {
    /// Computed.
    pub computed: usize,
    /// Taken from an earlier computation.
    pub reused: usize,
}

impl Shared {
    /// Teachings (a learner over a trajectory's episodes) computed and reused so far.
    pub fn teaching_reuse(&self) -> Reuse {
        self.teachings.reuse()
    }

    /// Demonstrations computed and reused so far.
    pub fn demonstration_reuse(&self) -> Reuse {
        self.demonstrations.reuse()
    }

    /// Executions of composed verbs computed and reused so far.
    pub fn composed_execution_reuse(&self) -> Reuse {
        self.composed_executions.reuse()
    }

    /// Logs (at `info`) how much was computed and how much taken ready.
    pub fn log_reuse(&self) {
        let (teachings, demonstrations, composed) = (
            self.teaching_reuse(),
            self.demonstration_reuse(),
            self.composed_execution_reuse(),
        );
        tracing::info!(
            teachings = teachings.computed,
            teachings_reused = teachings.reused,
            demonstrations = demonstrations.computed,
            demonstrations_reused = demonstrations.reused,
            composed_executions = composed.computed,
            composed_executions_reused = composed.reused,
            "what the trajectories shared"
        );
    }

    /// The outcome of executing the composed `model` in `task` with `seed`, computed now by
    /// `execute` or by an earlier trajectory of the same run.
    pub(super) fn composed_execution(
        &self,
        world: WorldKind,
        model: &VerbModel,
        task: &Task,
        seed: u64,
        execute: impl FnOnce() -> Result<ComposedOutcome, TeachError>,
    ) -> Result<Arc<ComposedOutcome>, TeachError> {
        // A composed model holds no examples and no learner of its own, so its saved form is
        // exactly what its execution depends on.
        let key = ComposedKey {
            world: enact_worlds::world_name(world),
            model: model.to_json(),
            scenario: task.text.clone(),
            seed,
        };
        self.composed_executions.get_or_try(key, execute)
    }

    /// The episodes of `run`, taught now or by an earlier trajectory of the same run.
    pub(super) fn teaching(
        &self,
        run: &TeachingRun<'_>,
    ) -> Result<Arc<Vec<TaughtEpisode>>, TeachError> {
        self.teachings.get_or_try(run.key(), || run.teach(self))
    }
}

/// One episode of a teaching: its numbers, and for the VFSM the model as learned after it
/// (what a bootstrapped curve composes).
pub(super) struct TaughtEpisode {
    pub(super) episode: Episode,
    pub(super) model: Option<VerbModel>,
}

/// What a record takes from an execution of a composed verb.
pub(super) struct ComposedOutcome {
    pub(super) label: Label,
    pub(super) planning_ms: f64,
    pub(super) steps: u32,
}

/// A composed verb's execution: its model (saved form), scenario (text) and seed.
#[derive(Clone, PartialEq, Eq, Hash)]
struct ComposedKey {
    world: &'static str,
    model: String,
    scenario: String,
    seed: u64,
}

/// A learner taught a verb over one trajectory's episodes.
pub(super) struct TeachingRun<'a> {
    pub(super) world: WorldKind,
    pub(super) verb: &'a str,
    pub(super) method: MethodKind,
    pub(super) tasks: &'a [Task],
    pub(super) seed: u64,
    pub(super) episodes: u32,
    pub(super) demonstrate: Demonstrations,
    pub(super) engine: Engine,
}

/// Everything a teaching's episodes depend on (the scenarios by their text, not their names).
#[derive(Clone, PartialEq, Eq, Hash)]
struct TeachingKey {
    world: &'static str,
    verb: String,
    method: MethodKind,
    tasks: Vec<String>,
    seed: u64,
    episodes: u32,
    demonstrate: Demonstrations,
    engine: Engine,
}

impl TeachingRun<'_> {
    fn key(&self) -> TeachingKey {
        TeachingKey {
            world: enact_worlds::world_name(self.world),
            verb: self.verb.to_string(),
            method: self.method,
            tasks: self.tasks.iter().map(|t| t.text.clone()).collect(),
            seed: self.seed,
            episodes: self.episodes,
            demonstrate: self.demonstrate,
            engine: self.engine,
        }
    }

    fn teach(&self, shared: &Shared) -> Result<Vec<TaughtEpisode>, TeachError> {
        let teacher = Teacher::builtin(self.world, self.verb)?;
        let signature = teacher.truth().signature().clone();
        let mut method = learner(self.method, self.world, signature, self.engine)?;
        let mut judge = SharingTeacher {
            teacher: &teacher,
            world: enact_worlds::world_name(self.world),
            verb: self.verb,
            demonstrations: &shared.demonstrations,
        };
        let mut out = Vec::with_capacity(self.episodes as usize);
        for k in 0..self.episodes {
            let task = &self.tasks[scenario_index(self.seed, k, self.tasks.len())];
            let seed = episode_seed(self.seed, k);
            let result = run_episode(
                method.as_mut(),
                &mut judge,
                task,
                k + 1,
                seed,
                self.demonstrate,
            )?;
            out.push(TaughtEpisode {
                episode: result.episode,
                model: method.as_vfsm().map(|v| v.model().clone()),
            });
        }
        Ok(out)
    }
}

/// A built-in verb's demonstration in a scenario (by its text) with an episode's seed.
#[derive(Clone, PartialEq, Eq, Hash)]
struct DemonstrationKey {
    world: &'static str,
    verb: String,
    scenario: String,
    seed: u64,
}

/// The built-in teacher of a verb, its demonstrations shared across the run.
struct SharingTeacher<'a> {
    teacher: &'a Teacher,
    world: &'static str,
    verb: &'a str,
    demonstrations: &'a Memo<DemonstrationKey, Demonstration>,
}

impl Judge for SharingTeacher<'_> {
    fn judge(
        &mut self,
        episode: u32,
        task: &Task,
        execution: &Execution,
    ) -> Result<Option<Label>, TeachError> {
        let mut teacher = self.teacher;
        Judge::judge(&mut teacher, episode, task, execution)
    }

    fn demonstrate(
        &mut self,
        task: &Task,
        seed: u64,
        label: Label,
    ) -> Result<Option<Demonstration>, TeachError> {
        let key = DemonstrationKey {
            world: self.world,
            verb: self.verb.to_string(),
            scenario: task.text.clone(),
            seed,
        };
        // The automatic teacher's demonstration does not depend on the agent's label.
        let shown = self.demonstrations.get_or_try(key, || {
            let mut teacher = self.teacher;
            Judge::demonstrate(&mut teacher, task, seed, label)?.ok_or_else(|| {
                TeachError::Invalid("the automatic teacher always demonstrates".into())
            })
        })?;
        Ok(Some(Demonstration::clone(&shown)))
    }
}

/// One key's result: empty until computed, locked while it is.
type Cell<V> = Arc<Mutex<Option<Arc<V>>>>;

/// Results by key, each computed once.
struct Memo<K, V> {
    cells: Mutex<HashMap<K, Cell<V>>>,
    computed: AtomicUsize,
    reused: AtomicUsize,
}

impl<K, V> Default for Memo<K, V> {
    fn default() -> Self {
        Memo {
            cells: Mutex::new(HashMap::new()),
            computed: AtomicUsize::new(0),
            reused: AtomicUsize::new(0),
        }
    }
}

/// A lock whose holder panicked still guards whole values (they are only ever replaced).
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

impl<K: Eq + Hash, V> Memo<K, V> {
    fn get_or_try<E>(&self, key: K, compute: impl FnOnce() -> Result<V, E>) -> Result<Arc<V>, E> {
        let cell = lock(&self.cells).entry(key).or_default().clone();
        let mut slot = lock(&cell);
        if let Some(value) = slot.as_ref() {
            self.reused.fetch_add(1, Ordering::Relaxed);
            return Ok(value.clone());
        }
        let value = Arc::new(compute()?);
        self.computed.fetch_add(1, Ordering::Relaxed);
        *slot = Some(value.clone());
        Ok(value)
    }

    fn reuse(&self) -> Reuse {
        Reuse {
            computed: self.computed.load(Ordering::Relaxed),
            reused: self.reused.load(Ordering::Relaxed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_memo_computes_each_key_once_and_keeps_no_failure() {
        let memo: Memo<u32, u32> = Memo::default();
        let mut calls = 0;
        let failed: Result<_, &str> = memo.get_or_try(1, || {
            calls += 1;
            Err("no")
        });
        assert!(failed.is_err());
        for _ in 0..3 {
            let v = memo.get_or_try(1, || {
                calls += 1;
                Ok::<_, &str>(7)
            });
            assert_eq!(v.map(|v| *v), Ok(7));
        }
        assert_eq!(calls, 2, "the failure, then one computation");
        assert_eq!(
            memo.reuse(),
            Reuse {
                computed: 1,
                reused: 2
            }
        );
    }
}
