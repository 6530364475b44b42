//! `enact plugins list` and `enact plugins check`.

use anyhow::Result;
use clap::Subcommand;
use enact_host::{
    FluentExtractor, Kind, Loaded, ObjectDecl, Runtime, Sandbox, VerbLearner, WorldVocabulary,
    WIT_PACKAGE,
};
use std::path::{Path, PathBuf};

/// `enact plugins list`.
pub fn list() -> Result<()> {
    let runtime = Runtime::new()?;
    println!("{:<16} {:<16} {:<20} description", "name", "kind", "wit");
    for b in enact_builtin_plugins::BUILTIN {
        let loaded = runtime.load_bytes(b.name, b.wasm)?;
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

fn exercise(loaded: &Loaded, kind: Kind, config: &[(String, String)]) -> Result<String> {
    match kind {
        Kind::FluentExtractor => {
            let mut x = FluentExtractor::new(loaded, Sandbox::default(), config.to_vec())?;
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
            let mut l = VerbLearner::new(loaded, Sandbox::default(), config.to_vec())?;
            let v = l.create("probe(A,B)")?;
            let s = l.summary(v)?;
            Ok(format!(
                "created the sample verb probe(A,B): machine of {} state(s)",
                s.states
            ))
        }
        // Exercising these needs a scenario or a combined model; loading checked their types.
        Kind::WorldModel | Kind::Planner | Kind::PolicyLearner => Ok("exports type-checked".into()),
    }
}

/// `enact plugins check FILE.wasm`.
pub fn check(path: &Path, config: &[(String, String)]) -> Result<()> {
    let runtime = Runtime::new()?;
    let loaded = runtime.load_file(path)?;
    if loaded.kinds().is_empty() {
        return Err(loaded.no_kind_error().into());
    }
    for &kind in loaded.kinds() {
        // The detail holds names the plugin chose (its fluents' predicates).
        let detail = exercise(&loaded, kind, config)?;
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
    /// Load a component, say which plugin kind it implements (or exactly why it implements
    /// none), and exercise it once.
    Check {
        /// The component.
        file: PathBuf,
        /// A setting passed to the plugin's `init` (repeatable).
        #[arg(long = "config", value_name = "KEY=VALUE", value_parser = parse_setting)]
        config: Vec<(String, String)>,
    },
}

fn parse_setting(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))
}

/// `enact plugins`.
pub fn run(command: &PluginsCommand) -> Result<()> {
    match command {
        PluginsCommand::List => list(),
        PluginsCommand::Check { file, config } => check(file, config),
    }
}
