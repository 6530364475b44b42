//! `enact teach`, `enact define`, `enact lexicon` and `enact experiment`.

use crate::args::RerunArgs;
use anyhow::{anyhow, Context, Result};
use clap::{Args, Subcommand};
use enact_exec::Execution;
use enact_teach::lexicon::parse_world;
use enact_teach::Engine;
use enact_teach::{Episode, Lexicon, Person, Prompter, Task, Teacher, TeachingSession};
use enact_vfsm::Label;
use enact_worlds::WorldKind;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};

/// The options of `enact teach`.
#[derive(clap::Args)]
pub struct TeachArgs {
    /// The verb (its ground truth teaches, unless a person does).
    pub verb: String,
    /// `2d` or `3d`.
    #[arg(long)]
    pub world: String,
    /// How many episodes the verb should have had in all (default: one per scenario);
    /// a run that stopped resumes where it stopped.
    #[arg(long)]
    pub episodes: Option<u32>,
    /// The lexicon folder.
    #[arg(long, default_value = "lexicon")]
    pub lexicon: PathBuf,
    /// The seed of a new teaching run (scenario order, world noise, planner draws).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Teach in these scenarios (a folder of *.toml) instead of the built-in set.
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// You are the teacher: judge each execution with one key, demonstrate by typing actions.
    #[arg(long)]
    pub interactive: bool,
    /// `native` (the default here, for speed) or `wasm`: learn and track inside the
    /// verb-learner component (the same episodes, tested).
    #[arg(long, value_name = "native|wasm", default_value_t = Engine::Native)]
    pub engine: Engine,
    /// How a new verb learns: `corepath` (Algorithm 1, the default), `signature` (the
    /// original's second learner, pruning at 0.8) or `signature:THRESHOLD`. A verb already in
    /// the lexicon keeps its own.
    #[arg(long, value_name = "LEARNER", value_parser = enact_vfsm::Learner::parse)]
    pub learner: Option<enact_vfsm::Learner>,
    /// When the teacher demonstrates: `after-failure` (Algorithm 2, the default for a new
    /// verb) or `always` (after every episode, as the authors' experiments did). A resumed
    /// run keeps its own.
    #[arg(long, value_name = "WHEN", value_parser = enact_teach::Demonstrations::parse)]
    pub demonstrate: Option<enact_teach::Demonstrations>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// A teaching run streamed to Rerun: per episode, the machine the agent executed with, its
/// execution step by step, the teacher's label and the machine's size after learning.
struct TeachingRecording {
    recorder: enact_viewer::Recorder,
}

impl TeachingRecording {
    fn open(sink: &Option<enact_viewer::Sink>, world: WorldKind) -> Result<Option<Self>> {
        let Some(sink) = sink else { return Ok(None) };
        let recorder = enact_viewer::Recorder::open(
            sink,
            "teach",
            enact_viewer::Layout::Teaching {
                three_d: world == WorldKind::ThreeD,
            },
        )
        .context("cannot start the Rerun recording")?;
        Ok(Some(TeachingRecording { recorder }))
    }

    /// Logs episode `episode`'s execution: `before` is the machine the agent executed with.
    fn execution(
        &mut self,
        episode: u32,
        before: Option<&enact_vfsm::VerbModel>,
        task: &Task,
        execution: &Execution,
    ) -> Result<()> {
        let r = &mut self.recorder;
        r.set_episode(episode);
        if let Some(model) = before {
            r.log_machine(&enact_vfsm::dot::describe(model))?;
        }
        let mut scene = enact_viewer::Scene::for_binding(&task.scenario, &execution.binding);
        r.log_execution(&mut scene, execution)?;
        Ok(())
    }

    /// Logs an episode's numbers: the teacher's label, the demonstration's, the machine's size
    /// after learning.
    fn numbers(&self, e: &Episode) -> Result<()> {
        self.recorder.log_episode(
            e.episode,
            &e.scenario,
            &e.label.to_string(),
            e.demonstration.map(|d| d.to_string()).as_deref(),
            e.machine_size,
        )?;
        Ok(())
    }

    fn finish(self) -> Result<()> {
        self.recorder
            .finish()
            .context("finishing the Rerun recording")
    }
}

/// One episode's line, as `enact teach` and a teaching graph's `enact run` print it.
pub(crate) fn episode_line(e: &Episode) -> String {
    format!(
        "episode {:>3}  {:<14} {:<10} planning {:>8.1} ms  {:>2} steps  machine {:>3} states{}",
        e.episode,
        e.scenario,
        e.label.to_string(),
        e.planning_ms,
        e.steps,
        e.machine_size,
        match e.demonstration {
            Some(l) => format!("  demonstrated ({l})"),
            None => String::new(),
        }
    )
}

/// `enact teach`: parses, opens the session, names the teacher, prints.
pub fn teach(args: &TeachArgs) -> Result<()> {
    let world = parse_world(&args.world)?;
    let lexicon = Lexicon::open(&args.lexicon)?;
    let engine = args.engine;
    let mut session = TeachingSession::open_learning(
        &lexicon,
        &args.verb,
        world,
        engine,
        args.scenarios.as_deref(),
        args.seed,
        args.learner,
    )?;
    if let Some(when) = args.demonstrate {
        session = session.demonstrating(when)?;
    }
    let mut recording = TeachingRecording::open(&args.rerun.sink()?, world)?;
    let keep_model = recording.is_some();
    if args.interactive {
        let verb = session.signature().clone();
        println!("Teaching `{verb}` by hand. Each episode the robot tries the verb in a scenario;");
        println!("you judge it with one key, and if it did not succeed you can show it how by");
        println!(
            "typing actions. Everything is saved in {} as you go.",
            lexicon.dir().display()
        );
        let mut person = Person::new(Terminal, verb.clone());
        let tasks = session.tasks().to_vec();
        session.run(&mut person, None, keep_model, &mut |report| {
            let task = task_named(&tasks, &report.result.episode.scenario);
            if let (Some(r), Some(task)) = (recording.as_mut(), task) {
                let k = report.result.episode.episode;
                r.execution(k, report.model_before, task, &report.result.execution)
                    .and_then(|()| r.numbers(&report.result.episode))
                    .map_err(|e| enact_teach::TeachError::Invalid(format!("{e:#}")))?;
            }
            println!("{}", episode_line(&report.result.episode));
            Ok(())
        })?;
        println!(
            "bye; `{}` is saved in {}",
            verb.name,
            lexicon.dir().display()
        );
        return recording.map_or(Ok(()), TeachingRecording::finish);
    }
    let teacher = Teacher::builtin(world, &args.verb)?;
    let target = args.episodes.unwrap_or(session.tasks().len() as u32);
    let completed = session.completed();
    if completed >= target {
        println!(
            "`{}` has had {completed} episodes already (target {target}); nothing to do",
            args.verb
        );
        return Ok(());
    }
    if completed > 0 {
        println!("resuming at episode {}", completed + 1);
    }
    let bar = ProgressBar::new(u64::from(target));
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} episodes, {elapsed} ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(u64::from(completed));
    let mut successes = 0;
    let tasks = session.tasks().to_vec();
    session.run(&mut &teacher, Some(target), keep_model, &mut |report| {
        let episode = &report.result.episode;
        let task = task_named(&tasks, &episode.scenario);
        if let (Some(r), Some(task)) = (recording.as_mut(), task) {
            r.execution(
                episode.episode,
                report.model_before,
                task,
                &report.result.execution,
            )
            .and_then(|()| r.numbers(episode))
            .map_err(|e| enact_teach::TeachError::Invalid(format!("{e:#}")))?;
        }
        successes += usize::from(episode.label == Label::Success);
        bar.suspend(|| println!("{}", episode_line(episode)));
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    if let Some(r) = recording {
        r.finish()?;
    }
    println!(
        "taught `{}` for {} episodes ({} successful this run); the lexicon is in {}",
        args.verb,
        target,
        successes,
        lexicon.dir().display()
    );
    Ok(())
}

/// The scenario an episode ran in.
fn task_named<'t>(tasks: &'t [Task], name: &str) -> Option<&'t Task> {
    tasks.iter().find(|t| t.name == name)
}

/// The person at this terminal: one key without Enter on a terminal, else the first character
/// of a line; lines for demonstrations.
struct Terminal;

impl Prompter for Terminal {
    fn say(&mut self, text: &str) {
        println!("{text}");
    }

    fn key(&mut self, prompt: &str) -> Result<Option<char>, enact_teach::TeachError> {
        read_key(prompt).map_err(|e| enact_teach::TeachError::Invalid(format!("{e:#}")))
    }

    fn line(&mut self, prompt: &str) -> Result<Option<String>, enact_teach::TeachError> {
        read_line(prompt).map_err(|e| enact_teach::TeachError::Invalid(format!("{e:#}")))
    }
}

/// Reads one key: without Enter on a terminal, else the first character of a line.
fn read_key(prompt: &str) -> Result<Option<char>> {
    print!("{prompt}");
    std::io::stdout().flush()?;
    if std::io::stdin().is_terminal() {
        let c = console::Term::stdout()
            .read_char()
            .context("cannot read a key from the terminal")?;
        println!("{c}");
        return Ok(Some(c));
    }
    let mut line = String::new();
    if std::io::stdin().lock().read_line(&mut line)? == 0 {
        return Ok(None);
    }
    Ok(line.trim().chars().next().or(Some('\n')))
}

fn read_line(prompt: &str) -> Result<Option<String>> {
    print!("{prompt}");
    std::io::stdout().flush()?;
    let mut line = String::new();
    if std::io::stdin().lock().read_line(&mut line)? == 0 {
        return Ok(None);
    }
    Ok(Some(line.trim().to_string()))
}

/// `enact define`.
pub fn define(args: &DefineArgs) -> Result<()> {
    let lexicon = Lexicon::open(&args.lexicon)?;
    let entry = lexicon.define(&args.definition)?;
    let name = entry.name()?;
    let model = lexicon.model(&name)?;
    println!(
        "defined {} ({} states now; it improves whenever its parts are taught)",
        entry.signature,
        model.machine().state_count()
    );
    Ok(())
}

/// `enact lexicon list`.
pub fn list(lexicon: &Path) -> Result<()> {
    let lexicon = Lexicon::open(lexicon)?;
    for name in lexicon.names()? {
        let entry = lexicon
            .get(&name)?
            .ok_or_else(|| anyhow!("{name} vanished while listing"))?;
        let model = lexicon.model(&name)?;
        let successes = entry
            .episodes
            .iter()
            .filter(|e| e.label == Label::Success)
            .count();
        println!(
            "{:<34} {}  {:>3} states  {:>3} episodes ({} successful)  {:>3} traces{}",
            entry.signature,
            entry.world,
            model.machine().state_count(),
            entry.episodes.len(),
            successes,
            entry.traces.len(),
            entry
                .definition
                .as_deref()
                .map_or(String::new(), |d| format!("  := {d}"))
        );
    }
    Ok(())
}

#[derive(Subcommand)]
pub enum LexiconCommand {
    /// Every verb: signature, world, machine size, episodes, traces, definition.
    List {
        /// The lexicon folder.
        #[arg(long, default_value = "lexicon")]
        lexicon: PathBuf,
    },
}

/// `enact define`.
#[derive(Args)]
pub struct DefineArgs {
    /// The definition.
    pub definition: String,
    /// The lexicon folder.
    #[arg(long, default_value = "lexicon")]
    pub lexicon: PathBuf,
}

/// `enact lexicon`.
pub fn lexicon(command: &LexiconCommand) -> Result<()> {
    match command {
        LexiconCommand::List { lexicon } => list(lexicon),
    }
}
