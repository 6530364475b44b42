//! A teaching session: one verb of the lexicon taught episode after episode, by any teacher.
//!
//! The loop is the same whoever teaches: the agent executes the verb in the next scenario, the
//! [`Judge`] labels the execution, the learner updates on it, and after anything but a success
//! the judge may demonstrate (after every episode, with [`Demonstrations::Always`]); every episode is saved in the lexicon before the next begins, so a
//! stopped session resumes where it stopped. The automatic teacher ([`Teacher`]), a person at a
//! terminal ([`Person`]) and a graph's teacher node are judges; the command line only says who.

use crate::lexicon::LexiconEntry;
use crate::method::{ComponentVfsm, Example, Method, Vfsm};
use crate::protocol::{
    episode_seed, scenario_index, Demonstrations, EpisodeResult, EpisodeSource, LabelledTrace,
};
use crate::rollout::{action_names, play_actions};
use crate::scenarios::{self, Task};
use crate::teacher::Teacher;
use crate::{Episode, Lexicon, TeachError};
use enact_exec::Engine;
use enact_exec::Execution;
use enact_vfsm::{Label, Learner, Signature, VerbModel};
use enact_worlds::WorldKind;
use std::path::Path;

/// A demonstration after an episode.
#[derive(Clone)]
pub struct Demonstration {
    /// What was shown, step by step.
    pub execution: Execution,
    /// The demonstration's own label: a demonstration that is not a success teaches nothing.
    pub label: Label,
    /// Who showed it.
    pub source: EpisodeSource,
}

/// Whoever teaches: labels the agent's executions and shows how after a failure.
pub trait Judge {
    /// The label of the agent's execution in episode `episode`, or `None` to end the session
    /// (the episode is then not counted).
    fn judge(
        &mut self,
        episode: u32,
        task: &Task,
        execution: &Execution,
    ) -> Result<Option<Label>, TeachError>;

    /// A demonstration in the same scenario (with the episode's seed) after the agent's
    /// execution was labelled `label` (a failure, or anything when the session demonstrates
    /// always), or `None` to show nothing.
    fn demonstrate(
        &mut self,
        task: &Task,
        seed: u64,
        label: Label,
    ) -> Result<Option<Demonstration>, TeachError>;
}

/// The automatic teacher as a judge: the verb's ground truth labels, and it demonstrates by
/// planning against it.
impl Judge for &Teacher {
    fn judge(
        &mut self,
        _episode: u32,
        _task: &Task,
        execution: &Execution,
    ) -> Result<Option<Label>, TeachError> {
        Ok(Some(self.label(&execution.trace().states)?))
    }

    fn demonstrate(
        &mut self,
        task: &Task,
        seed: u64,
        _label: Label,
    ) -> Result<Option<Demonstration>, TeachError> {
        let demo = Teacher::demonstrate(self, task, seed)?;
        if demo.label != Label::Success {
            tracing::warn!(
                verb = %self.truth().signature().name,
                scenario = %task.name,
                attempts = demo.attempts,
                "the teacher could not demonstrate; nothing is learned from its attempt"
            );
        }
        Ok(Some(Demonstration {
            execution: demo.execution,
            label: demo.label,
            source: EpisodeSource::Demonstration,
        }))
    }
}

/// One episode with any judge: execute, judge, learn, and after a failure (or always, as
/// `demonstrations` says) demonstrate and learn the demonstration if it succeeded. `None` when
/// the judge ended the session.
pub fn teach_episode(
    method: &mut dyn Method,
    judge: &mut dyn Judge,
    task: &Task,
    episode: u32,
    seed: u64,
    demonstrations: Demonstrations,
) -> Result<Option<EpisodeResult>, TeachError> {
    let execution = method.execute(task, seed)?;
    let Some(label) = judge.judge(episode, task, &execution)? else {
        return Ok(None);
    };
    let states = execution.trace().states;
    method.learn(&Example {
        states: &states,
        label,
        demonstration: false,
        task,
        seed,
        end_state: Some(end_state(&execution)),
    })?;
    let trace = |source, label, states| LabelledTrace {
        episode,
        source,
        scenario: task.name.clone(),
        seed,
        label,
        states,
    };
    let mut traces = vec![trace(EpisodeSource::Execution, label, states)];
    let mut demonstration = None;
    if demonstrations.after(label) {
        if let Some(demo) = judge.demonstrate(task, seed, label)? {
            demonstration = Some(demo.label);
            // A failed demonstration teaches nothing (its teacher could not do it either).
            if demo.label == Label::Success {
                let demo_states = demo.execution.trace().states;
                method.learn(&Example {
                    states: &demo_states,
                    label: demo.label,
                    demonstration: true,
                    task,
                    seed,
                    end_state: Some(end_state(&demo.execution)),
                })?;
                traces.push(trace(demo.source, demo.label, demo_states));
            }
        }
    }
    Ok(Some(EpisodeResult {
        episode: Episode {
            episode,
            scenario: task.name.clone(),
            seed,
            label,
            planning_ms: execution.planning_ms(),
            steps: execution.steps.len() as u32,
            machine_size: method.size(),
            demonstration,
        },
        traces,
        execution,
    }))
}

/// Runs one episode with the automatic teacher as judge (`&Teacher`, or an experiment's teacher
/// that shares its demonstrations): [`teach_episode`] with a judge that never ends a session.
pub fn run_episode(
    method: &mut dyn Method,
    judge: &mut dyn Judge,
    task: &Task,
    episode: u32,
    seed: u64,
    demonstrations: Demonstrations,
) -> Result<EpisodeResult, TeachError> {
    teach_episode(method, judge, task, episode, seed, demonstrations)?
        .ok_or_else(|| TeachError::Invalid("the automatic teacher never ends a session".into()))
}

fn end_state(execution: &Execution) -> &[f64] {
    execution
        .steps
        .last()
        .map_or(&execution.start_state, |s| &s.state)
}

/// A verb opened for teaching, by a session here or by a teaching graph's coordinator: its
/// lexicon entry, the model as learned so far, and the teaching run's seed and protocol.
pub struct OpenedVerb {
    /// The entry (a new one if the lexicon has no such verb).
    pub entry: LexiconEntry,
    /// The model as learned so far (empty, with the asked-for learner, for a new verb).
    pub model: VerbModel,
    /// The teaching run's seed: a resumed run's own, else the one asked for.
    pub seed: u64,
    /// When the teacher demonstrates: a resumed run's own, else after a failure.
    pub demonstrations: Demonstrations,
}

impl OpenedVerb {
    /// Opens `verb` in the lexicon, or starts it from its ground-truth signature in `world`
    /// with `learner` (`None`: core paths). A verb already in the lexicon keeps its learner
    /// (asking for another is refused) and its run's seed.
    pub fn open(
        lexicon: &Lexicon,
        verb: &str,
        world: WorldKind,
        learner: Option<Learner>,
        seed: u64,
    ) -> Result<OpenedVerb, TeachError> {
        let world_name = enact_worlds::world_name(world);
        let stored = lexicon.get(verb)?;
        let entry = match &stored {
            Some(e) => e.clone(),
            None => {
                let truth = enact_exec::ground_truth::load(world, verb).map_err(|e| {
                    TeachError::Invalid(format!(
                        "cannot teach `{verb}` in the {world_name} world: {e}"
                    ))
                })?;
                LexiconEntry::new(truth.signature(), world)
            }
        };
        if let Some(definition) = &entry.definition {
            return Err(TeachError::Invalid(format!(
                "`{verb}` is a composed verb ({definition}); teach the verbs it is defined from"
            )));
        }
        if entry.world()? != world {
            return Err(TeachError::Invalid(format!(
                "the lexicon's `{verb}` was taught in the {} world, not the {world_name} world",
                entry.world
            )));
        }
        let model = match stored {
            Some(_) => {
                let model = lexicon.model(verb)?;
                if let Some(asked) = learner.filter(|&l| l != model.learner()) {
                    return Err(TeachError::Invalid(format!(
                        "the lexicon's `{verb}` learns with {}, not {asked}; teach it with its own \
                         learner or under another lexicon",
                        model.learner()
                    )));
                }
                model
            }
            None => VerbModel::with_learner(
                Signature::parse(&entry.signature)?,
                learner.unwrap_or_default(),
            ),
        };
        let (seed, demonstrations) = match &entry.progress {
            Some(p) if p.completed > 0 => {
                if p.seed != seed {
                    tracing::warn!("resuming a teaching run with seed {}, not {seed}", p.seed);
                }
                (p.seed, p.demonstrations)
            }
            _ => (seed, Demonstrations::default()),
        };
        Ok(OpenedVerb {
            entry,
            model,
            seed,
            demonstrations,
        })
    }
}

/// The protocol a teaching run goes on with: `asked` for a new run; a resumed run's own, and
/// asking it for another is refused (its episodes so far followed its own).
pub fn resumed_demonstrations(
    entry: &LexiconEntry,
    asked: Demonstrations,
    verb: &str,
) -> Result<Demonstrations, TeachError> {
    match &entry.progress {
        Some(p) if p.completed > 0 && p.demonstrations != asked => {
            Err(TeachError::Invalid(format!(
                "the lexicon's `{verb}` was taught with demonstrations {}, not {asked}; go on \
                 with its own or teach it under another lexicon",
                p.demonstrations
            )))
        }
        _ => Ok(asked),
    }
}

/// One verb of a lexicon being taught.
pub struct TeachingSession<'l> {
    lexicon: &'l Lexicon,
    entry: LexiconEntry,
    method: Box<dyn Method>,
    tasks: Vec<Task>,
    seed: u64,
    demonstrations: Demonstrations,
}

/// What a session reports after each episode.
pub struct EpisodeReport<'a> {
    /// The episode, its traces and the agent's execution.
    pub result: &'a EpisodeResult,
    /// The model the agent executed with (when the session was asked to keep it).
    pub model_before: Option<&'a VerbModel>,
}

impl<'l> TeachingSession<'l> {
    /// Opens `verb` in the lexicon, or starts it from the verb's ground-truth signature, to be
    /// taught in `world` over the built-in scenarios of the verb or those of `scenarios`. A
    /// new teaching run takes `seed`; a resumed one keeps its own.
    pub fn open(
        lexicon: &'l Lexicon,
        verb: &str,
        world: WorldKind,
        engine: Engine,
        scenarios: Option<&Path>,
        seed: u64,
    ) -> Result<TeachingSession<'l>, TeachError> {
        Self::open_learning(lexicon, verb, world, engine, scenarios, seed, None)
    }

    /// [`TeachingSession::open`], with the learner of a new verb (`None`: core paths). A verb
    /// already in the lexicon keeps the learner it was taught with; asking for another is
    /// refused.
    pub fn open_learning(
        lexicon: &'l Lexicon,
        verb: &str,
        world: WorldKind,
        engine: Engine,
        scenarios: Option<&Path>,
        seed: u64,
        learner: Option<Learner>,
    ) -> Result<TeachingSession<'l>, TeachError> {
        let opened = OpenedVerb::open(lexicon, verb, world, learner, seed)?;
        let (entry, model) = (opened.entry, opened.model);
        let method: Box<dyn Method> = match engine {
            Engine::Wasm => Box::new(ComponentVfsm::new(world, &model)?),
            Engine::Native => Box::new(Vfsm::new(world, model)),
        };
        let tasks = match scenarios {
            Some(dir) => scenarios::from_dir(dir, world)?,
            None => scenarios::builtin(world, verb)?,
        };
        Ok(TeachingSession {
            lexicon,
            entry,
            method,
            tasks,
            seed: opened.seed,
            demonstrations: opened.demonstrations,
        })
    }

    /// When the teacher demonstrates. A new run takes `demonstrations`; a resumed one keeps
    /// its own, and asking for another is refused (its episodes so far followed its own).
    pub fn demonstrating(mut self, demonstrations: Demonstrations) -> Result<Self, TeachError> {
        self.demonstrations =
            resumed_demonstrations(&self.entry, demonstrations, &self.signature().name)?;
        Ok(self)
    }

    /// Episodes taught so far, in earlier sessions too.
    pub fn completed(&self) -> u32 {
        self.entry.completed()
    }

    /// The scenarios taught over.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    /// The verb.
    pub fn signature(&self) -> &Signature {
        self.method.signature()
    }

    /// The lexicon entry as saved after the last episode.
    pub fn entry(&self) -> &LexiconEntry {
        &self.entry
    }

    /// Teaches episodes until `judge` ends the session or, with `until`, until that many
    /// episodes have been taught in all; each is saved in the lexicon, then reported. Returns
    /// the number taught in this session.
    pub fn run(
        &mut self,
        judge: &mut dyn Judge,
        until: Option<u32>,
        keep_model_before: bool,
        report: &mut dyn FnMut(EpisodeReport<'_>) -> Result<(), TeachError>,
    ) -> Result<u32, TeachError> {
        let mut taught = 0;
        while until.is_none_or(|n| self.completed() < n) {
            let k = self.completed();
            let task = &self.tasks[scenario_index(self.seed, k, self.tasks.len())];
            let seed = episode_seed(self.seed, k);
            let before = match keep_model_before {
                true => self.method.model()?,
                false => None,
            };
            let Some(result) = teach_episode(
                self.method.as_mut(),
                judge,
                task,
                k + 1,
                seed,
                self.demonstrations,
            )?
            else {
                break;
            };
            self.entry.record_episode(
                self.method.model()?.as_ref(),
                &result.traces,
                result.episode.clone(),
                self.seed,
                self.demonstrations,
            );
            // Saved before the next episode begins.
            self.lexicon.put(&self.entry)?;
            taught += 1;
            report(EpisodeReport {
                result: &result,
                model_before: before.as_ref(),
            })?;
        }
        Ok(taught)
    }
}

/// How a person is asked and answers: a terminal, or a script in a test.
pub trait Prompter {
    /// Shows a line of text.
    fn say(&mut self, text: &str);
    /// Asks for one key; `None` at the end of input.
    fn key(&mut self, prompt: &str) -> Result<Option<char>, TeachError>;
    /// Asks for a line; `None` at the end of input.
    fn line(&mut self, prompt: &str) -> Result<Option<String>, TeachError>;
}

/// A person as the judge: shown each execution, they answer one key (`s`, `i`, `v`, or `q` to
/// stop) and after a failure may type the actions of a demonstration, which is replayed in the
/// same scenario and taught as a success.
pub struct Person<P: Prompter> {
    /// How they are asked.
    pub prompter: P,
    signature: Signature,
}

impl<P: Prompter> Person<P> {
    /// A person teaching the verb of `signature`.
    pub fn new(prompter: P, signature: Signature) -> Self {
        Person {
            prompter,
            signature,
        }
    }

    fn show(&mut self, execution: &Execution) {
        self.prompter.say(&format!(
            "  start: {}",
            execution.start_relational.join(", ")
        ));
        for s in &execution.steps {
            self.prompter.say(&format!(
                "  step {:>2}: {:<14} {}",
                s.step,
                s.action,
                s.relational.join(", ")
            ));
        }
        if execution.steps.is_empty() {
            self.prompter
                .say("  (the agent did nothing: it does not know how yet)");
        }
    }
}

impl<P: Prompter> Judge for Person<P> {
    fn judge(
        &mut self,
        episode: u32,
        task: &Task,
        execution: &Execution,
    ) -> Result<Option<Label>, TeachError> {
        let binding = task.binding(&self.signature)?.display(&self.signature);
        self.prompter.say("");
        self.prompter.say(&format!(
            "episode {episode}: {} ({}) with {binding}",
            task.name, task.scenario.description
        ));
        self.show(execution);
        loop {
            let key = self
                .prompter
                .key("How did it do? [s]uccess [i]ncomplete [v]iolation, [q]uit: ")?;
            match key {
                None | Some('q') => return Ok(None),
                Some('s') => return Ok(Some(Label::Success)),
                Some('i') => return Ok(Some(Label::Incomplete)),
                Some('v') => return Ok(Some(Label::Violation)),
                Some(other) => self
                    .prompter
                    .say(&format!("`{other}` is not one of s, i, v, q")),
            }
        }
    }

    fn demonstrate(
        &mut self,
        task: &Task,
        seed: u64,
        _label: Label,
    ) -> Result<Option<Demonstration>, TeachError> {
        let names = action_names(task).join(" ");
        loop {
            let prompt = format!(
                "Show it? Type actions separated by spaces ({names}), or press Enter to skip:\n> "
            );
            let Some(line) = self.prompter.line(&prompt)? else {
                return Ok(None);
            };
            if line.trim().is_empty() {
                return Ok(None);
            }
            let actions: Vec<String> = line.split_whitespace().map(str::to_string).collect();
            match play_actions(task, &self.signature, &actions, seed) {
                Ok(execution) => {
                    self.show(&execution);
                    self.prompter.say("learned from your demonstration");
                    return Ok(Some(Demonstration {
                        execution,
                        label: Label::Success,
                        source: EpisodeSource::Person,
                    }));
                }
                Err(e) => self.prompter.say(&e.to_string()),
            }
        }
    }
}
