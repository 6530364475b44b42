//! `enact plugins list` and `enact plugins check`.

use anyhow::{Context, Result};
use clap::Subcommand;
use enact_host::{
    FluentExtractor, Kind, Loaded, ObjectDecl, Planner, PolicyLearner, Runtime, Sandbox,
    VerbLearner, WorldModel, WorldVocabulary, WIT_PACKAGE,
};
use std::path::{Path, PathBuf};

/// `enact plugins list`.
pub fn list() -> Result<()> {
    let runtime = Runtime::new()?;
    println!("{:<16} {:<16} {:<20} description", "name", "kind", "wit");
    for b in enact_host::builtin::registered() {
        let loaded = runtime.load_builtin(b.name, b.wasm)?;
        let kinds: Vec<String> = loaded.kinds().iter().map(|k| k.to_string()).collect();
        println!(
            "{:<16} {:<16} {:<20} {}",
            b.name,
            kinds.join(","),
            WIT_PACKAGE,
            b.description
        );
    }
    Ok(())
}

/// `enact plugins cache`.
pub fn cache(clear: bool) -> Result<()> {
    let Some(cache) = enact_host::DiskCache::from_env() else {
        println!(
            "no component cache (ENACT_CACHE_DIR is empty): every command compiles its components"
        );
        return Ok(());
    };
    let dir = cache.dir();
    let compiled: Vec<std::fs::DirEntry> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .filter(|e| e.path().extension().is_some_and(|x| x == "cwasm"))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(anyhow::Error::new(e).context(format!("reading {}", dir.display()))),
    };
    let bytes: u64 = compiled
        .iter()
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    if clear {
        for e in &compiled {
            std::fs::remove_file(e.path())
                .with_context(|| format!("removing {}", e.path().display()))?;
        }
        println!(
            "removed {} compiled component(s), {:.1} MB, from {}",
            compiled.len(),
            bytes as f64 / 1e6,
            dir.display()
        );
    } else {
        println!(
            "{}: {} compiled component(s), {:.1} MB",
            dir.display(),
            compiled.len(),
            bytes as f64 / 1e6
        );
    }
    Ok(())
}

/// A small world for trying an extractor: three objects with a position and heading.
fn sample_world() -> (WorldVocabulary, Vec<f64>) {
    let object = |name: &str, class: &str| ObjectDecl {
        name: name.into(),
        class: class.into(),
    };
    let vocabulary = WorldVocabulary {
        objects: vec![
            object("robot", "robot"),
            object("block", "block"),
            object("goal", "place"),
        ],
        attributes: vec!["x".into(), "y".into(), "heading".into()],
        actions: vec![
            "forward".into(),
            "left".into(),
            "right".into(),
            "stop".into(),
        ],
    };
    let state = vec![0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 3.0, 4.0, 0.0];
    (vocabulary, state)
}

/// The scenario a world model is tried on: the first 2D `go` scenario.
const SAMPLE_SCENARIO: &str = include_str!("../../../worlds/scenarios/2d/go/01.toml");

fn exercise(
    loaded: &Loaded,
    kind: Kind,
    config: &[(String, String)],
    sandbox: &Sandbox,
) -> Result<String> {
    match kind {
        Kind::FluentExtractor => {
            let mut x = FluentExtractor::new(loaded, sandbox.clone(), config.to_vec())?;
            let (vocabulary, state) = sample_world();
            let declared = x.declare(&vocabulary)?;
            let bits = x.extract(None, &state)?;
            let names = |i: u32| {
                declared.get(i as usize).map_or(format!("#{i}"), |d| {
                    let args: Vec<&str> = d
                        .args
                        .iter()
                        .map(|&a| {
                            vocabulary
                                .objects
                                .get(a as usize)
                                .map_or("?", |o| o.name.as_str())
                        })
                        .collect();
                    format!("{}({})", d.predicate, args.join(","))
                })
            };
            let true_now: Vec<String> = enact_vfsm::BitSet::from_words(&bits)
                .iter()
                .map(names)
                .collect();
            Ok(format!(
                "declares {} fluent(s) for a sample world of robot, block, goal; true in its sample state: {}",
                declared.len(),
                if true_now.is_empty() { "none".to_string() } else { true_now.join(", ") }
            ))
        }
        Kind::VerbLearner => {
            let mut l = VerbLearner::new(loaded, sandbox.clone(), config.to_vec())?;
            let v = l.create("probe(A,B)")?;
            let s = l.summary(v)?;
            Ok(format!(
                "created the sample verb probe(A,B): machine of {} state(s)",
                s.states
            ))
        }
        Kind::WorldModel => {
            let mut w = WorldModel::new(loaded, sandbox.clone(), config.to_vec())?;
            let vocabulary = w.vocabulary(SAMPLE_SCENARIO)?;
            let start = w.reset(SAMPLE_SCENARIO, 0)?;
            Ok(format!(
                "on the sample scenario worlds/scenarios/2d/go/01.toml: {} object(s), {} \
                 attribute(s), {} action(s); a start state of {} number(s)",
                vocabulary.objects.len(),
                vocabulary.attributes.len(),
                vocabulary.actions.len(),
                start.len()
            ))
        }
        // Searching needs a world model and a verb: `enact execute --planner-plugin` tries it.
        Kind::Planner => {
            Planner::new(loaded, sandbox.clone(), config.to_vec())?;
            Ok(
                "initialised with its settings (try it with `enact execute --planner-plugin`)"
                    .into(),
            )
        }
        Kind::PolicyLearner => {
            let mut p = PolicyLearner::new(loaded, sandbox.clone(), config.to_vec(), "probe(A,B)")?;
            Ok(format!(
                "created a learner for the sample verb probe(A,B) of size {}",
                p.size()?
            ))
        }
    }
}

/// `enact plugins check FILE.wasm`.
pub fn check(
    path: &Path,
    config: &[(String, String)],
    deadline: std::time::Duration,
) -> Result<()> {
    let sandbox = Sandbox {
        call_deadline: deadline,
        ..Sandbox::default()
    };
    let runtime = Runtime::new()?;
    let loaded = runtime.load_file(path)?;
    if loaded.kinds().is_empty() {
        return Err(loaded.no_kind_error().into());
    }
    for &kind in loaded.kinds() {
        // The detail holds names the plugin chose (its fluents' predicates).
        let detail = exercise(&loaded, kind, config, &sandbox)?;
        let detail = enact_host::text::printable(&detail);
        println!(
            "{}: a {kind} plugin ({}); {detail}",
            loaded.name(),
            kind.world()
        );
    }
    Ok(())
}

#[derive(Subcommand)]
pub enum PluginsCommand {
    /// The plugins built into this binary: name, kind, WIT version.
    List,
    /// Where compiled components are kept (`ENACT_CACHE_DIR`, else the user's cache folder),
    /// how many and how large; `--clear` empties it.
    Cache {
        /// Remove every compiled component (each is compiled again at its next use).
        #[arg(long)]
        clear: bool,
    },
    /// Load a component, say which plugin kind it implements (or exactly why it implements
    /// none), and exercise it once.
    Check {
        /// The component.
        file: PathBuf,
        /// A setting passed to the plugin's `init` (repeatable).
        #[arg(long = "config", value_name = "KEY=VALUE", value_parser = parse_setting)]
        config: Vec<(String, String)>,
        /// Longest one call into the plugin may run, in seconds.
        #[arg(long, value_name = "SECONDS", default_value = "30", value_parser = crate::execute::parse_deadline)]
        deadline: std::time::Duration,
    },
}

/// A `KEY=VALUE` setting of a plugin.
pub fn parse_setting(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))
}

/// `enact plugins`.
pub fn run(command: &PluginsCommand) -> Result<()> {
    match command {
        PluginsCommand::List => list(),
        PluginsCommand::Cache { clear } => cache(*clear),
        PluginsCommand::Check {
            file,
            config,
            deadline,
        } => check(file, config, *deadline),
    }
}
