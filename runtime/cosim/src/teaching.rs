//! Teaching as a co-simulation: a teaching graph (`[teach]`) teaches a verb episode after
//! episode, as `enact teach` does, with every part a node. The coordinator picks each
//! episode's scenario and seed exactly as a teaching session does and hands them, with the
//! verb as learned so far, to every node; the environment, extractor, tracker and planner
//! carry the verb out; the teacher labels the execution, demonstrates (after a failure, or
//! always) and sends the lesson; the learner node (the verb-learner component) learns it and
//! sends the model back. The coordinator saves every episode in the lexicon before the next
//! begins, in the same format and with the same content as `enact teach` (tested on every
//! transport), so either one resumes what the other began.

use crate::context::RunContext;
use crate::graph::Graph;
use crate::message::{Body, EpisodeSpec};
use crate::run::{Coordinator, Progress, RunEvent, RunOptions};
use crate::CosimError;
use enact_teach::protocol::{episode_seed, scenario_index, LabelledTrace};
use enact_teach::session::{resumed_demonstrations, OpenedVerb};
use enact_teach::{Episode, EpisodeSource, Lexicon, LexiconEntry};
use enact_vfsm::{Label, VerbModel};

/// What a teaching run did.
#[derive(Clone, Debug)]
pub struct TeachingResult {
    /// The run's id.
    pub run_id: String,
    /// Episodes taught in this run.
    pub taught: u32,
    /// The lexicon entry as saved after the last episode.
    pub entry: LexiconEntry,
}

/// Teaches a teaching graph's verb into `lexicon` until it has had `episodes` episodes in all
/// (`None`: the graph's number, else one per scenario). A verb the lexicon already holds goes
/// on where it stopped, with its own seed, learner and protocol.
pub fn teach(
    graph: &Graph,
    options: &RunOptions,
    lexicon: &Lexicon,
    episodes: Option<u32>,
) -> Result<TeachingResult, CosimError> {
    let teach = graph.teach.as_ref().ok_or_else(|| CosimError::Graph {
        path: graph.path.clone(),
        message: "this graph runs one execution: a teaching graph has a `[teach]` section".into(),
    })?;
    let tasks = match &teach.scenarios {
        Some(dir) => enact_teach::scenarios::from_dir(dir, teach.world)?,
        None => enact_teach::scenarios::builtin(teach.world, &teach.verb)?,
    };
    let opened = OpenedVerb::open(
        lexicon,
        &teach.verb,
        teach.world,
        Some(teach.learner),
        graph.run.seed,
    )?;
    let demonstrations = resumed_demonstrations(&opened.entry, teach.demonstrations, &teach.verb)?;
    let (mut entry, mut model, seed) = (opened.entry, opened.model, opened.seed);
    let until = episodes.or(teach.episodes).unwrap_or(tasks.len() as u32);

    if entry.completed() >= until {
        return Ok(TeachingResult {
            run_id: String::new(),
            taught: 0,
            entry,
        });
    }
    let mut coordinator = Coordinator::start(graph, options)?;
    let run_id = coordinator.run_id.clone();
    if let Some(Progress(progress)) = &options.progress {
        progress(RunEvent::Teaching {
            run_id: &run_id,
            endpoint: coordinator.endpoint.as_deref(),
            external: &options.external,
            verb: model.signature().to_string(),
            from: entry.completed(),
            until,
        });
    }
    coordinator.await_ready()?;
    let mut taught = 0;
    while entry.completed() < until {
        let k = entry.completed();
        let task = &tasks[scenario_index(seed, k, tasks.len())];
        let spec = EpisodeSpec {
            episode: k + 1,
            name: task.name.clone(),
            scenario: task.text.clone(),
            seed: episode_seed(seed, k),
            verb: model.to_json(),
        };
        coordinator.prepare(&spec)?;
        let context = RunContext::episode(graph, &spec)?;
        let outcome = coordinator.execute(&context, spec.seed, spec.episode, None, false)?;
        let bad =
            |what: &str| CosimError::Protocol(format!("episode {}: no {what} came", spec.episode));
        let Some(Body::Lesson {
            execution,
            label,
            demonstration,
        }) = outcome.lesson
        else {
            return Err(bad("lesson from the teacher"));
        };
        let Some(Body::Model {
            model: learned,
            states,
        }) = outcome.model
        else {
            return Err(bad("model from the learner"));
        };
        model = VerbModel::from_json(&learned).map_err(|e| {
            CosimError::Protocol(format!(
                "episode {}: the learner's model does not read: {e}",
                spec.episode
            ))
        })?;
        let trace = |source, label, states| LabelledTrace {
            episode: spec.episode,
            source,
            scenario: task.name.clone(),
            seed: spec.seed,
            label,
            states,
        };
        let demonstrated = demonstration.as_ref().map(|d| d.label);
        let mut traces = vec![trace(EpisodeSource::Execution, label, execution)];
        if let Some(d) = demonstration.filter(|d| d.label == Label::Success) {
            traces.push(trace(EpisodeSource::Demonstration, d.label, d.states));
        }
        let episode = Episode {
            episode: spec.episode,
            scenario: task.name.clone(),
            seed: spec.seed,
            label,
            planning_ms: outcome.execution.planning_ms(),
            steps: outcome.execution.steps.len() as u32,
            machine_size: states as usize,
            demonstration: demonstrated,
        };
        entry.record_episode(Some(&model), &traces, episode.clone(), seed, demonstrations);
        // Saved before the next episode begins.
        lexicon.put(&entry)?;
        taught += 1;
        if let Some(Progress(progress)) = &options.progress {
            progress(RunEvent::Episode(&episode));
        }
    }
    coordinator.finish()?;
    Ok(TeachingResult {
        run_id,
        taught,
        entry,
    })
}
