//! `enact verb ...` and `enact recognize`: learn, show, check, compose and recognise verbs.

use crate::files::{self, Located, TraceRecord};
use anyhow::{anyhow, bail, Context, Result};
use enact_vfsm::{
    compose, dot, recognize, Binding, Definition, Label, MatchMode, Outcome, Recognition,
    Signature, StateKind, UpdateEffect, VerbModel,
};
use serde::Serialize;
use std::collections::HashMap;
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

/// Learns from located traces into `model`; returns one report per trace.
pub fn learn_records(
    model: &mut VerbModel,
    records: &[Located<TraceRecord>],
) -> Result<Vec<LearnStep>> {
    let mut report = Vec::new();
    for r in records {
        let label = r
            .value
            .label
            .ok_or_else(|| anyhow!("{}: a trace for learning needs a \"label\"", r.place))?;
        let effect = model
            .learn(&r.value.states, label)
            .map_err(|e| anyhow!("{}: {e}", r.place))?;
        tracing::debug!(place = %r.place, %label, ?effect, "update");
        report.push(LearnStep {
            place: r.place.clone(),
            label,
            effect,
            states_after: model.machine().state_count(),
        });
    }
    Ok(report)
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
pub fn learn(
    traces: &Path,
    signature: Option<&str>,
    from: Option<&Path>,
    mode: Option<MatchMode>,
    out: &Path,
) -> Result<()> {
    let mut model = match (from, signature) {
        (Some(path), _) => files::read_model(path)?,
        (None, Some(sig)) => {
            VerbModel::new(Signature::parse(sig).with_context(|| "in --signature".to_string())?)
        }
        (None, None) => bail!("give the verb's --signature (or --from an existing model)"),
    };
    if let Some(mode) = mode {
        model.set_match_mode(mode);
    }
    let records = files::read_traces_jsonl(traces)?;
    let report = learn_records(&mut model, &records)?;
    files::write_model(out, &model)?;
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

/// `enact verb show`.
pub fn show(path: &Path, as_dot: bool) -> Result<()> {
    let model = files::read_model(path)?;
    if as_dot {
        print!("{}", dot::to_dot(&model));
    } else {
        print!("{}", show_text(&model));
    }
    Ok(())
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
pub fn check(model_path: &Path, trace_path: &Path, json: bool) -> Result<()> {
    let model = files::read_model(model_path)?;
    let trace = files::read_trace(trace_path)?;
    let mut tracker = model.tracker();
    let mut steps = Vec::new();
    for (i, props) in trace.value.states.iter().enumerate() {
        let observed = model
            .table()
            .parse_state_known(props, model.signature())
            .map_err(|e| anyhow!("{}: step {}: {e}", trace.place, i + 1))?;
        let outcome = tracker.advance(&observed);
        steps.push(StepReport {
            step: i + 1,
            observed: model.table().render_set(&observed, model.signature()),
            active: tracker.active().to_vec(),
            outcome,
            heuristic: tracker.heuristic(),
        });
    }
    let outcome = tracker.outcome();
    if json {
        let report = CheckReport {
            verb: model.signature().to_string(),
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

/// Loads models keyed by verb name; two files for one verb are refused.
pub fn load_models(paths: &[PathBuf]) -> Result<HashMap<String, VerbModel>> {
    let mut models = HashMap::new();
    let mut from: HashMap<String, PathBuf> = HashMap::new();
    for p in paths {
        let m = files::read_model(p)?;
        let name = m.signature().name.clone();
        if let Some(other) = from.insert(name.clone(), p.clone()) {
            bail!(
                "{} and {} both hold verb `{name}`",
                other.display(),
                p.display()
            );
        }
        models.insert(name, m);
    }
    Ok(models)
}

/// Composes a verb from a definition.
pub fn compose_models(definition: &str, models: &HashMap<String, VerbModel>) -> Result<VerbModel> {
    let def = Definition::parse(definition)?;
    compose(&def, models).map_err(|e| {
        let mut known: Vec<&String> = models.keys().collect();
        known.sort();
        anyhow!("{e} (models given: {known:?})")
    })
}

/// `enact verb compose`.
pub fn compose_cmd(definition: &str, with: &[PathBuf], out: &Path) -> Result<()> {
    let models = load_models(with)?;
    let model = compose_models(definition, &models)?;
    files::write_model(out, &model)?;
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
pub fn recognition_line(model: &VerbModel, r: &Recognition) -> String {
    let step = r.step.map_or("-".to_string(), |s| (s + 1).to_string());
    let binding = if r.outcome == Outcome::Incomplete {
        "under no binding".to_string()
    } else {
        r.binding.display(model.signature())
    };
    format!(
        "{:<12} {:<10} step {:<4} {}",
        model.signature().name,
        r.outcome.to_string(),
        step,
        binding
    )
}

/// `enact recognize`.
pub fn recognize_cmd(dir: &Path, trace_path: &Path, bind: Option<&str>, all: bool) -> Result<()> {
    let models = load_models(&model_files(dir)?)?;
    let trace = files::read_trace(trace_path)?;
    let steps = files::ground_steps(&trace)?;
    let mut names: Vec<&String> = models.keys().collect();
    names.sort();
    for name in names {
        let model = &models[name];
        let binding = bind
            .map(|b| Binding::parse(b, model.signature()))
            .transpose()
            .with_context(|| format!("--bind for {}", model.signature()))?;
        let results = recognize(
            model,
            &steps,
            binding.as_ref(),
            enact_vfsm::recognize::DEFAULT_BINDING_LIMIT,
        )?;
        let Some(best) = results.first() else {
            println!(
                "{:<12} incomplete (the trace has fewer objects than the verb has roles)",
                name
            );
            continue;
        };
        if all {
            for r in results.iter().filter(|r| r.outcome != Outcome::Incomplete) {
                println!("{}", recognition_line(model, r));
            }
        } else {
            println!("{}", recognition_line(model, best));
        }
    }
    Ok(())
}
