//! `enact verb ...` and `enact recognize`: learn, show, check, compose and recognise verbs.

use crate::args::EngineArgs;
use crate::backend::{self, EngineChoice, VerbId, Verbs};
use crate::files::{self, Located, TraceRecord};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use enact_vfsm::recognize::{candidate_bindings, objects_of, track_ground, VerbTracking};
use enact_vfsm::{
    Binding, Label, Learner, MatchMode, Outcome, Proposition, Recognition, Signature, StateKind,
    UpdateEffect, VerbModel,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What one learned trace did.
pub struct LearnStep {
    /// `file:line`.
    pub place: String,
    /// The teacher's label.
    pub label: Label,
    /// What the update did.
    pub effect: UpdateEffect,
    /// The machine's state count afterwards.
    pub states_after: usize,
}

/// Learns from located traces into verb `v`; returns one report per trace.
pub fn learn_records(
    verbs: &mut Verbs,
    v: VerbId,
    records: &[Located<TraceRecord>],
) -> Result<Vec<LearnStep>> {
    let signature = verbs.signature(v).clone();
    let mut report = Vec::new();
    for r in records {
        let label = r
            .value
            .label
            .ok_or_else(|| anyhow!("{}: a trace for learning needs a \"label\"", r.place))?;
        let trace = r
            .value
            .states
            .iter()
            .map(|step| backend::propositions(&signature, step))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow!("{}: {e}", r.place))?;
        let effect = verbs
            .learn(v, &trace, label)
            .map_err(|e| anyhow!("{}: {e:#}", r.place))?;
        tracing::debug!(place = %r.place, %label, ?effect, "update");
        report.push(LearnStep {
            place: r.place.clone(),
            label,
            effect,
            states_after: verbs.state_count(v)?,
        });
    }
    Ok(report)
}

/// The saved form with the tracker's match mode set, when one is asked for.
fn with_mode(saved: String, mode: Option<MatchMode>) -> Result<String> {
    let Some(mode) = mode else { return Ok(saved) };
    let mut value: serde_json::Value = serde_json::from_str(&saved)?;
    value["match_mode"] = serde_json::to_value(mode)?;
    Ok(serde_json::to_string_pretty(&value)?)
}

/// Describes an update's effect for people.
pub fn describe(effect: UpdateEffect) -> String {
    match effect {
        UpdateEffect::Explained => "explained by a stored core path".into(),
        UpdateEffect::Added { replaced: 0 } => "new core path".into(),
        UpdateEffect::Added { replaced } => {
            format!("new core path, replaces {replaced} that contain it")
        }
        UpdateEffect::StoredIncomplete => "stored, not used for the machine".into(),
        UpdateEffect::IgnoredEmpty => "ignored (empty trace)".into(),
    }
}

/// `enact verb learn`.
#[allow(clippy::too_many_arguments)]
pub fn learn(
    engine: &EngineChoice,
    learner: Learner,
    traces: &Path,
    signature: Option<&str>,
    from: Option<&Path>,
    mode: Option<MatchMode>,
    out: &Path,
) -> Result<()> {
    let mut verbs = Verbs::open_learning(engine, learner)?;
    let v = match (from, signature) {
        (Some(path), _) => backend::load_file(&mut verbs, path)?,
        (None, Some(sig)) => {
            verbs.create(&Signature::parse(sig).with_context(|| "in --signature".to_string())?)?
        }
        (None, None) => bail!("give the verb's --signature (or --from an existing model)"),
    };
    let records = files::read_traces_jsonl(traces)?;
    let report = learn_records(&mut verbs, v, &records)?;
    let saved = with_mode(verbs.save(v)?, mode)?;
    let model = VerbModel::from_json(&saved)?;
    files::write_atomic(out, &(saved + "\n"))?;
    let ex = model.examples();
    println!(
        "learned {} from {} trace(s): {} positive and {} negative core path(s), {} incomplete trace(s); machine of {} states and {} edges; saved to {}",
        model.signature(),
        report.len(),
        ex.positive.len(),
        ex.negative.len(),
        ex.incomplete.len(),
        model.machine().state_count(),
        model.machine().edge_count(),
        out.display()
    );
    Ok(())
}

fn kind_name(kind: StateKind, entry: bool) -> &'static str {
    match kind {
        StateKind::Start => "start",
        StateKind::Stage if entry => "stage (entry)",
        StateKind::Stage => "stage",
        StateKind::Accepting => "accepting",
        StateKind::Violation => "violation",
    }
}

fn render_path(model: &VerbModel, t: &enact_vfsm::Trace) -> String {
    t.states()
        .iter()
        .map(|s| {
            format!(
                "{{{}}}",
                model.table().render_set(s, model.signature()).join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join(" -> ")
}

/// The text of `enact verb show`.
pub fn show_text(model: &VerbModel) -> String {
    let m = model.machine();
    let ex = model.examples();
    let mut out = String::new();
    let _ = writeln!(out, "verb {}", model.signature());
    if let Some(def) = model.definition() {
        let _ = writeln!(out, "defined as {def}");
    }
    let _ = writeln!(
        out,
        "machine: {} states, {} edges, {} track(s), tracking follows {} edges",
        m.state_count(),
        m.edge_count(),
        m.track_count(),
        match model.match_mode() {
            MatchMode::AllMatching => "all matching",
            MatchMode::MostSpecific => "the most specific matching",
        }
    );
    let _ = writeln!(out, "states:");
    for (id, s) in m.states().iter().enumerate() {
        let phi = m
            .distance(id as u32)
            .map_or("-".to_string(), |d| d.to_string());
        let track = if s.track > 0 {
            format!(" track {}", s.track)
        } else {
            String::new()
        };
        let phase = if s.phase > 0 {
            format!(" phase {}", s.phase)
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "  {id:>3} {:<14} distance to acceptance {phi}{track}{phase}",
            kind_name(s.kind, s.entry)
        );
    }
    let _ = writeln!(out, "edges:");
    for from in 0..m.state_count() as u32 {
        for (label, to) in m.edges_from(from) {
            let props = model.table().render_set(label, model.signature());
            let _ = writeln!(out, "  {from:>3} -> {to:<3} {{{}}}", props.join(", "));
        }
    }
    for (name, set) in [("positive", &ex.positive), ("negative", &ex.negative)] {
        if model.definition().is_none() {
            let _ = writeln!(out, "{name} core paths ({}):", set.len());
            for (i, t) in set.iter().enumerate() {
                let _ = writeln!(out, "  {}. {}", i + 1, render_path(model, t));
            }
        }
    }
    if model.definition().is_none() {
        let _ = writeln!(out, "incomplete traces stored: {}", ex.incomplete.len());
    }
    out
}

/// `enact verb show`: the text is rendered from the saved form; the DOT drawing comes from the
/// engine.
pub fn show(engine: &EngineChoice, path: &Path, as_dot: bool, svg: Option<&Path>) -> Result<()> {
    let model = files::read_model(path)?;
    if let Some(out) = svg {
        let mut verbs = Verbs::open(engine)?;
        let v = backend::load_file(&mut verbs, path)?;
        let drawing = svg_of_dot(&verbs.dot(v)?)
            .with_context(|| format!("cannot draw {}", path.display()))?;
        files::write_atomic(out, &drawing)?;
        println!("drew {} in {}", model.signature(), out.display());
    } else if as_dot {
        let mut verbs = Verbs::open(engine)?;
        let v = backend::load_file(&mut verbs, path)?;
        print!("{}", verbs.dot(v)?);
    } else {
        print!("{}", show_text(&model));
    }
    Ok(())
}

/// An SVG drawing of a DOT graph, laid out by layout-rs (no Graphviz needed).
pub fn svg_of_dot(dot: &str) -> Result<String> {
    use layout::backends::svg::SVGWriter;
    use layout::gv::{DotParser, GraphBuilder};
    let graph = DotParser::new(dot)
        .process()
        .map_err(|e| anyhow!("its DOT text does not parse: {e}"))?;
    // The layout code asserts its invariants; a graph it cannot lay out is an error here, not
    // the end of the program.
    std::panic::catch_unwind(|| {
        let mut builder = GraphBuilder::new();
        builder.visit_graph(&graph);
        let mut visual = builder.get();
        let mut svg = SVGWriter::new();
        visual.do_it(false, false, false, &mut svg);
        svg.finalize()
    })
    .map_err(|_| anyhow!("the layout failed"))
}

/// One verb of a [`Verbs`] as a [`VerbTracking`].
pub struct Tracked<'a> {
    /// The engine.
    pub verbs: &'a mut Verbs,
    /// The verb.
    pub verb: VerbId,
}

impl VerbTracking for Tracked<'_> {
    type Error = anyhow::Error;
    fn initial(&mut self) -> Result<Vec<u32>> {
        self.verbs.initial(self.verb)
    }
    fn step(&mut self, active: &[u32], observed: &[Proposition]) -> Result<Vec<u32>> {
        self.verbs.step(self.verb, active, observed)
    }
    fn outcome(&mut self, active: &[u32]) -> Result<Outcome> {
        self.verbs.outcome(self.verb, active)
    }
}

#[derive(Serialize)]
struct StepReport {
    step: usize,
    observed: Vec<String>,
    active: Vec<u32>,
    outcome: Outcome,
    heuristic: Option<u32>,
}

#[derive(Serialize)]
struct CheckReport {
    verb: String,
    outcome: Outcome,
    steps: Vec<StepReport>,
}

/// `enact verb check`.
pub fn check(
    engine: &EngineChoice,
    model_path: &Path,
    trace_path: &Path,
    json: bool,
) -> Result<()> {
    let mut verbs = Verbs::open(engine)?;
    let v = backend::load_file(&mut verbs, model_path)?;
    let signature = verbs.signature(v).clone();
    let trace = files::read_trace(trace_path)?;
    let mut active = verbs.initial(v)?;
    let mut previous: Option<Vec<Proposition>> = None;
    let mut steps = Vec::new();
    for (i, props) in trace.value.states.iter().enumerate() {
        let mut observed = backend::propositions(&signature, props)
            .map_err(|e| anyhow!("{}: step {}: {e}", trace.place, i + 1))?;
        observed.sort();
        observed.dedup();
        // Traces are compressed: a repeated state does not move the machine.
        if previous.as_ref() != Some(&observed) {
            active = verbs.step(v, &active, &observed)?;
        }
        let mut shown: Vec<String> = props.clone();
        shown.sort();
        steps.push(StepReport {
            step: i + 1,
            observed: shown,
            active: active.clone(),
            outcome: verbs.outcome(v, &active)?,
            heuristic: verbs.heuristic(v, &active)?,
        });
        previous = Some(observed);
    }
    let outcome = verbs.outcome(v, &active)?;
    if json {
        let report = CheckReport {
            verb: signature.to_string(),
            outcome,
            steps,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for s in &steps {
            let phi = s.heuristic.map_or("∞".into(), |h| h.to_string());
            println!(
                "step {:>3}: {:<10} Φ={phi:<3} active {:?}",
                s.step,
                s.outcome.to_string(),
                s.active
            );
        }
        println!("{outcome}");
    }
    Ok(())
}

/// Loads model files into `verbs`; two files for one verb are refused.
pub fn load_models(verbs: &mut Verbs, paths: &[PathBuf]) -> Result<Vec<VerbId>> {
    let mut seen: Vec<(String, PathBuf)> = Vec::new();
    let mut ids = Vec::new();
    for p in paths {
        let v = backend::load_file(verbs, p)?;
        let name = verbs.signature(v).name.clone();
        if let Some((_, other)) = seen.iter().find(|(n, _)| *n == name) {
            bail!(
                "{} and {} both hold verb `{name}`",
                other.display(),
                p.display()
            );
        }
        seen.push((name, p.clone()));
        ids.push(v);
    }
    Ok(ids)
}

/// `enact verb compose`.
pub fn compose_cmd(
    engine: &EngineChoice,
    definition: &str,
    with: &[PathBuf],
    out: &Path,
) -> Result<()> {
    let mut verbs = Verbs::open(engine)?;
    let parts = load_models(&mut verbs, with)?;
    let known: Vec<String> = parts
        .iter()
        .map(|&p| verbs.signature(p).to_string())
        .collect();
    let v = verbs
        .compose(definition, &parts)
        .map_err(|e| anyhow!("{e:#} (models given: {})", known.join(", ")))?;
    let saved = verbs.save(v)?;
    let model = VerbModel::from_json(&saved)?;
    files::write_atomic(out, &(saved + "\n"))?;
    println!(
        "composed {}: machine of {} states and {} edges; saved to {}",
        model.signature(),
        model.machine().state_count(),
        model.machine().edge_count(),
        out.display()
    );
    Ok(())
}

/// The model files of a folder, sorted.
pub fn model_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        bail!("no verb models (*.json) in {}", dir.display());
    }
    Ok(paths)
}

/// One line of recognition output.
pub fn recognition_line(signature: &Signature, r: &Recognition) -> String {
    let step = r.step.map_or("-".to_string(), |s| (s + 1).to_string());
    let binding = if r.outcome == Outcome::Incomplete {
        "under no binding".to_string()
    } else {
        r.binding.display(signature)
    };
    format!(
        "{:<12} {:<10} step {:<4} {}",
        signature.name,
        r.outcome.to_string(),
        step,
        binding
    )
}

/// Every recognition of one verb in a ground trace, best first: successes by step, then
/// violations by step, then incomplete.
pub fn recognize_verb(
    verbs: &mut Verbs,
    v: VerbId,
    steps: &[Vec<enact_vfsm::Atom>],
    bind: Option<&str>,
) -> Result<Vec<Recognition>> {
    let signature = verbs.signature(v).clone();
    let bindings = match bind {
        Some(b) => {
            vec![Binding::parse(b, &signature).with_context(|| format!("--bind for {signature}"))?]
        }
        None => {
            let objects = objects_of(steps);
            let probe = VerbModel::new(signature.clone());
            candidate_bindings(
                &probe,
                &objects,
                enact_vfsm::recognize::DEFAULT_BINDING_LIMIT,
            )?
        }
    };
    let mut out = Vec::new();
    for b in &bindings {
        out.push(track_ground(&mut Tracked { verbs, verb: v }, steps, b)?);
    }
    out.sort_by_key(|r| (r.outcome, r.step));
    Ok(out)
}

/// `enact recognize`.
pub fn recognize_cmd(
    engine: &EngineChoice,
    dir: &Path,
    trace_path: &Path,
    bind: Option<&str>,
    all: bool,
) -> Result<()> {
    let mut verbs = Verbs::open(engine)?;
    let mut ids = load_models(&mut verbs, &model_files(dir)?)?;
    ids.sort_by_key(|&v| verbs.signature(v).name.clone());
    let trace = files::read_trace(trace_path)?;
    let steps = files::ground_steps(&trace)?;
    for v in ids {
        let signature = verbs.signature(v).clone();
        let results = recognize_verb(&mut verbs, v, &steps, bind)?;
        let Some(best) = results.first() else {
            println!(
                "{:<12} incomplete (the trace has fewer objects than the verb has roles)",
                signature.name
            );
            continue;
        };
        if all {
            for r in results.iter().filter(|r| r.outcome != Outcome::Incomplete) {
                println!("{}", recognition_line(&signature, r));
            }
        } else {
            println!("{}", recognition_line(&signature, best));
        }
    }
    Ok(())
}

/// `enact verb`.
#[derive(Args)]
pub struct VerbArgs {
    #[command(subcommand)]
    pub command: VerbCommand,
    #[command(flatten)]
    pub engine: EngineArgs,
}

#[derive(Subcommand)]
pub enum VerbCommand {
    /// Learn a verb from labelled traces (JSON Lines: {"label": ..., "states": [[...], ...]}).
    Learn {
        /// The traces, one JSON object per line.
        traces: PathBuf,
        /// The verb's signature, e.g. 'go(Robot,Target)'.
        #[arg(long)]
        signature: Option<String>,
        /// Continue learning from an existing model instead of starting afresh.
        #[arg(long)]
        from: Option<PathBuf>,
        /// How the tracker matches edges.
        #[arg(long, value_enum)]
        match_mode: Option<Mode>,
        /// How a new verb learns: `corepath` (Algorithm 1, the default), `signature` (the
        /// original's second learner, pruning at 0.8) or `signature:THRESHOLD`. A model given
        /// with --from keeps its own.
        #[arg(long, value_name = "LEARNER", default_value = "corepath", value_parser = Learner::parse)]
        learner: Learner,
        /// Where to save the model.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print a model's states, edges and core paths.
    Show {
        /// The model.
        model: PathBuf,
        /// Print Graphviz DOT instead.
        #[arg(long, conflicts_with = "svg")]
        dot: bool,
        /// Draw the machine as SVG into this file (laid out by Enact itself: no Graphviz needed).
        #[arg(long, value_name = "FILE.svg")]
        svg: Option<PathBuf>,
    },
    /// Track one trace; the last line is its outcome.
    Check {
        /// The model.
        model: PathBuf,
        /// The trace: {"states": [[...], ...]} in the verb's role names.
        trace: PathBuf,
        /// Print active states and the heuristic per step as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Define a verb from others: 'go-via(R,W,T) = go(R,W) then go(R,T)' (also `or`, `while`,
    /// `and avoid`).
    Compose {
        /// The definition.
        definition: String,
        /// The models it uses.
        #[arg(long = "with", required = true)]
        with: Vec<PathBuf>,
        /// Where to save the composed model.
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Mode {
    /// Follow every matching edge (the paper's definition).
    All,
    /// Follow only the most specific matching edges (the original implementation).
    MostSpecific,
}

/// `enact verb`.
pub fn run(args: &VerbArgs) -> Result<()> {
    let engine = args.engine.choice();
    match &args.command {
        VerbCommand::Learn {
            traces,
            signature,
            from,
            match_mode,
            learner,
            output,
        } => learn(
            &engine,
            *learner,
            traces,
            signature.as_deref(),
            from.as_deref(),
            match_mode.map(|m| match m {
                Mode::All => MatchMode::AllMatching,
                Mode::MostSpecific => MatchMode::MostSpecific,
            }),
            output,
        ),
        VerbCommand::Show { model, dot, svg } => show(&engine, model, *dot, svg.as_deref()),
        VerbCommand::Check { model, trace, json } => check(&engine, model, trace, *json),
        VerbCommand::Compose {
            definition,
            with,
            output,
        } => compose_cmd(&engine, definition, with, output),
    }
}

/// `enact recognize`.
#[derive(Args)]
pub struct RecognizeArgs {
    /// A folder of verb models (*.json).
    #[arg(long)]
    pub models: PathBuf,
    /// The trace: {"states": [["At(robot,goal)", ...], ...]}.
    pub trace: PathBuf,
    /// Bind roles to objects (`Robot=robot,Target=goal`) instead of trying every binding.
    #[arg(long)]
    pub bind: Option<String>,
    /// Print every binding that completes or violates a verb, not only the best.
    #[arg(long)]
    pub all: bool,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// `enact recognize`.
pub fn recognize(args: &RecognizeArgs) -> Result<()> {
    recognize_cmd(
        &args.engine.choice(),
        &args.models,
        &args.trace,
        args.bind.as_deref(),
        args.all,
    )
}
