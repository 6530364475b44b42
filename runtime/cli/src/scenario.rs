//! `enact scenario show`: what a scenario's world looks like, and what the relations say, step
//! by step, before anything is taught. The world and the relations run in their components.

use anyhow::{anyhow, bail, Result};
use clap::Subcommand;
use enact_components::{ComponentRelations, ComponentWorld};
use enact_exec::{Relations, WorldSim};
use enact_host::{FluentExtractor, Runtime, Sandbox, WorldModel};
use enact_worlds::Vocabulary;
use std::path::{Path, PathBuf};

fn rows(v: &Vocabulary, state: &[f64]) -> String {
    let stride = v.attributes.len();
    let width = v.objects.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    let mut out = String::new();
    for (i, (name, class)) in v.objects.iter().enumerate() {
        let values: Vec<String> = v
            .attributes
            .iter()
            .enumerate()
            .map(|(a, attribute)| format!("{attribute}={:.3}", state[i * stride + a]))
            .collect();
        out.push_str(&format!(
            "    {:<width$}  {:<9} {}\n",
            name,
            class,
            values.join(" ")
        ));
    }
    out
}

/// `enact scenario show FILE [--seed N] [--actions a,b,c]`.
pub fn show(file: &Path, seed: u64, actions: &[String]) -> Result<()> {
    let text = crate::files::read(file)?;
    let scenario =
        enact_worlds::Scenario::parse(&text).map_err(|e| anyhow!("{}: {e}", file.display()))?;
    let runtime = Runtime::new()?;
    let mut world = ComponentWorld {
        world: WorldModel::new(
            &runtime.load_registered("worlds")?,
            Sandbox::default(),
            vec![],
        )?,
        scenario: text.clone(),
    };
    let mut relations = ComponentRelations {
        extractor: FluentExtractor::new(
            &runtime.load_registered("spatial-fluents")?,
            Sandbox::default(),
            vec![],
        )?,
    };
    let vocabulary = world
        .vocabulary()
        .map_err(|e| anyhow!("{}: {e}", file.display()))?;
    let declared = relations.declare(&vocabulary)?;
    let indices = actions
        .iter()
        .map(|a| {
            vocabulary
                .actions
                .iter()
                .position(|x| x == a)
                .map(|i| i as u32)
                .ok_or_else(|| {
                    anyhow!(
                        "unknown action `{a}`; this world's actions are {}",
                        vocabulary.actions.join(", ")
                    )
                })
        })
        .collect::<Result<Vec<_>>>()?;
    let render = |set: &enact_vfsm::BitSet| -> String {
        let names: Vec<String> = set
            .iter()
            .filter_map(|i| declared.get(i as usize))
            .map(|f| enact_worlds::fluents::render(f, &vocabulary))
            .collect();
        if names.is_empty() {
            "(none)".into()
        } else {
            names.join(", ")
        }
    };

    let binding = scenario.command.binding_pairs();
    println!(
        "scenario {}: {} ({} world, seed {seed})",
        file.display(),
        if scenario.description.is_empty() {
            "no description"
        } else {
            &scenario.description
        },
        enact_worlds::world_name(scenario.world)
    );
    println!("command: {}({})", scenario.command.verb, binding.join(", "));
    println!("actions: {}", vocabulary.actions.join(", "));
    println!("{} fluents declared by spatial-fluents\n", declared.len());
    let mut state = world.reset(seed)?;
    println!("step 0 (start)");
    print!("{}", rows(&vocabulary, &state));
    println!("  true: {}", render(&relations.extract(None, &state)?));
    for (k, (&action, name)) in indices.iter().zip(actions).enumerate() {
        let next = world.step(&state, action, enact_worlds::step_seed(seed, k as u64))?;
        println!("\nstep {}: {name}", k + 1);
        print!("{}", rows(&vocabulary, &next));
        println!(
            "  true: {}",
            render(&relations.extract(Some(&state), &next)?)
        );
        state = next;
    }
    if indices.is_empty() && !actions.is_empty() {
        bail!("no actions");
    }
    Ok(())
}

#[derive(Subcommand)]
pub enum ScenarioCommand {
    /// Print the start state, then each action's next state and true fluents.
    Show {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Seed for sampled attributes and the world's noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Actions to take, by name, comma-separated.
        #[arg(long, value_delimiter = ',')]
        actions: Vec<String>,
    },
}

/// `enact scenario`.
pub fn run(command: &ScenarioCommand) -> Result<()> {
    match command {
        ScenarioCommand::Show {
            file,
            seed,
            actions,
        } => show(file, *seed, actions),
    }
}
