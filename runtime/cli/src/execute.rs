//! `enact execute`: carry a verb out in a scenario (Algorithm 2) and print what happened.

use crate::args::RerunArgs;
use crate::files;
use anyhow::{anyhow, Context, Result};
use enact_components::{ComponentPlanner, ComponentRelations, ComponentVerb, ComponentWorld};
use enact_exec::{
    execute_observed, ground_truth, Engine, ExecConfig, Execution, NativeRelations, NativeWorld,
    PlannerChoice, PlannerModel, PlannerRequest, Planning, VerbMachine, HORIZON,
};
use enact_host::{FluentExtractor, Planner, Runtime, Sandbox, VerbLearner, WorldModel};
use enact_vfsm::{Binding, VerbModel};
use enact_worlds::{Scenario, WorldKind};
use std::path::PathBuf;
use std::sync::Arc;

/// The options of `enact execute`.
#[derive(clap::Args)]
pub struct ExecuteArgs {
    /// The scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// A verb model (JSON); without it, the verb's ground truth is used.
    #[arg(long)]
    pub verb: Option<PathBuf>,
    /// `astar` or `uct` (default: A* in the 3D world, UCT in the 2D world).
    #[arg(long)]
    pub planner: Option<String>,
    /// The run's seed (start state, world noise, planner draws).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// UCT's discount (default: the verb's in worlds/verbs/verbs.toml, else 0.8).
    #[arg(long)]
    pub gamma: Option<f64>,
    /// UCT's simulations per decision.
    #[arg(long, default_value_t = 500)]
    pub iterations: u32,
    /// A*'s expansion cap per decision.
    #[arg(long, default_value_t = 10_000)]
    pub expansions: u64,
    /// `wasm`: the world, the relations and the planner run as their built-in components (the
    /// default); `native`: linked into the binary.
    #[arg(long, value_name = "native|wasm", default_value_t = Engine::Wasm)]
    pub engine: Engine,
    /// Print the whole execution (trace, planning time per step, statistics) as JSON.
    #[arg(long)]
    pub json: bool,
    /// Save the execution's trace, in the verb-model trace format, to this file.
    #[arg(long)]
    pub save_trace: Option<PathBuf>,
    #[command(flatten)]
    pub plugins: UserPlugins,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// Components of the user's own in place of the built-in ones, and the deadline of every
/// plugin call (`--engine wasm`).
#[derive(clap::Args, Clone)]
pub struct UserPlugins {
    /// A world-model component, for the environment and the planner's model of it.
    #[arg(long, value_name = "FILE.wasm")]
    pub world_plugin: Option<PathBuf>,
    /// A fluent-extractor component, for the observed relations and the planner's model.
    #[arg(long, value_name = "FILE.wasm")]
    pub extractor_plugin: Option<PathBuf>,
    /// A planner component (it gets `--plugin-config`'s settings, not the built-in planners').
    #[arg(long, value_name = "FILE.wasm")]
    pub planner_plugin: Option<PathBuf>,
    /// A verb-learner component that tracks the verb.
    #[arg(long, value_name = "FILE.wasm")]
    pub learner_plugin: Option<PathBuf>,
    /// A setting handed to the `init` of each component given by file (repeatable).
    #[arg(long = "plugin-config", value_name = "KEY=VALUE", value_parser = crate::plugins::parse_setting)]
    pub plugin_config: Vec<(String, String)>,
    /// Longest one call into any plugin may run, in seconds (at most a day); a call past it is
    /// stopped and the command fails naming the plugin.
    #[arg(long, value_name = "SECONDS", default_value = "30", value_parser = parse_deadline)]
    pub deadline: std::time::Duration,
}

impl Default for UserPlugins {
    fn default() -> Self {
        UserPlugins {
            world_plugin: None,
            extractor_plugin: None,
            planner_plugin: None,
            learner_plugin: None,
            plugin_config: Vec::new(),
            deadline: Sandbox::default().call_deadline,
        }
    }
}

impl UserPlugins {
    fn any(&self) -> bool {
        self.world_plugin.is_some()
            || self.extractor_plugin.is_some()
            || self.planner_plugin.is_some()
            || self.learner_plugin.is_some()
    }

    fn sandbox(&self) -> Sandbox {
        Sandbox {
            call_deadline: self.deadline,
            ..Sandbox::default()
        }
    }
}

/// A plugin deadline in seconds: positive, finite and at most a day.
pub fn parse_deadline(s: &str) -> Result<std::time::Duration, String> {
    let max = enact_cosim::graph::MAX_TIMEOUT_S;
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= max => Ok(std::time::Duration::from_secs_f64(v)),
        _ => Err(format!(
            "`{s}` is not a deadline: give seconds, more than 0 and at most {max} (one day)"
        )),
    }
}

/// `enact execute`.
pub fn run(args: &ExecuteArgs) -> Result<()> {
    let rerun = args.rerun.sink()?;
    let text = crate::files::read(&args.scenario)?;
    let scenario =
        Scenario::parse(&text).map_err(|e| anyhow!("{}: {e}", args.scenario.display()))?;
    let verb: VerbModel = match args.verb.as_deref() {
        Some(path) => files::read_model(path)?,
        None => ground_truth::load(scenario.world, &scenario.command.verb)?,
    };
    let signature = verb.signature().clone();
    let binding_text = scenario.command.binding_pairs();
    let binding = Binding::parse(&binding_text.join(","), &signature).map_err(|e| {
        anyhow!(
            "{}: the command's binding does not fit {signature}: {e}",
            args.scenario.display()
        )
    })?;
    let planner = PlannerChoice::requested(
        scenario.world,
        &signature.name,
        &PlannerRequest {
            algorithm: args.planner.as_deref(),
            max_expansions: Some(args.expansions),
            gamma: args.gamma,
            iterations: Some(args.iterations),
        },
    )?;
    let config = ExecConfig {
        horizon: HORIZON,
        seed: args.seed,
    };
    let is_astar = matches!(planner, PlannerChoice::Astar(_));

    let mut recording = match &rerun {
        Some(sink) => {
            let mut recorder = enact_viewer::Recorder::open(
                sink,
                "execute",
                enact_viewer::Layout::Execution {
                    three_d: scenario.world == WorldKind::ThreeD,
                },
            )
            .context("cannot start the Rerun recording")?;
            recorder.log_machine(&enact_vfsm::dot::describe(&verb))?;
            Some(enact_viewer::LiveRecording::new(
                recorder,
                &scenario,
                &binding.display(&signature),
            ))
        }
        None => None,
    };
    let header = |so_far: &Execution| {
        format!(
            "executing {} with {} in {} (seed {}); start: {}",
            signature,
            so_far.binding,
            args.scenario.display(),
            args.seed,
            so_far.start_fluents.join(", ")
        )
    };
    // A planner of the user's own reports its own count of work done.
    let work = if is_astar || args.plugins.planner_plugin.is_some() {
        "expanded"
    } else {
        "simulations"
    };
    let step_line = |s: &enact_exec::StepRecord| {
        format!(
            "{} planning {:>8.1} ms, {:>6} {work}",
            step_summary(s),
            s.planning_ms,
            s.expanded,
        )
    };
    let execution = run_execution(
        args.engine,
        &args.plugins,
        &text,
        &scenario,
        verb,
        &binding,
        planner,
        &config,
        &mut |so_far| {
            if let Some(r) = recording.as_mut() {
                r.observe(so_far)
            }
            // Each step is printed as it happens (a 3D search may take seconds a step).
            if !args.json {
                if so_far.steps.is_empty() {
                    println!("{}", header(so_far));
                } else if let Some(s) = so_far.steps.last() {
                    println!("{}", step_line(s));
                }
            }
        },
    )?;
    if let Some(r) = recording {
        r.finish().context("recording to Rerun")?;
    }
    if let Some(path) = args.save_trace.as_deref() {
        let mut record = execution.trace();
        record.label = None;
        files::write_atomic(path, &(serde_json::to_string(&record)? + "\n"))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&execution)?);
        return Ok(());
    }
    println!(
        "{} steps, {:.1} ms planning in all",
        execution.steps.len(),
        execution.planning_ms()
    );
    println!("{}", execution.outcome);
    Ok(())
}

/// One step as every command prints it: number, action, Φ and outcome, in aligned columns.
pub fn step_summary(s: &enact_exec::StepRecord) -> String {
    let phi = s.heuristic.map_or("∞".to_string(), |h| h.to_string());
    format!(
        "step {:>2}: {:<14} Φ={phi:<2} {:<10}",
        s.step,
        s.action,
        s.outcome.to_string()
    )
}

/// Runs Algorithm 2 once, with the world, the relations and the planner linked natively or as
/// components (`engine`: the built-in ones, or those `plugins` names); `observe` sees the
/// execution after its start and after every step.
#[allow(clippy::too_many_arguments)]
pub fn run_execution(
    engine: Engine,
    plugins: &UserPlugins,
    text: &str,
    scenario: &Scenario,
    verb: VerbModel,
    binding: &Binding,
    planner: PlannerChoice,
    config: &ExecConfig,
    observe: &mut dyn FnMut(&Execution),
) -> Result<Execution> {
    if engine == Engine::Native && plugins.any() {
        return Err(anyhow!(
            "plugin components (--world-plugin, --extractor-plugin, --planner-plugin, \
             --learner-plugin) run with --engine wasm, not native"
        ));
    }
    if engine == Engine::Native {
        let model = PlannerModel {
            world: Box::new(NativeWorld::new(scenario.clone())),
            relations: Box::new(NativeRelations::default()),
        };
        let mut env = NativeWorld::new(scenario.clone());
        let mut relations = NativeRelations::default();
        let verb: Arc<dyn VerbMachine> = Arc::new(verb);
        return Ok(execute_observed(
            &mut env,
            &mut relations,
            model,
            verb,
            binding,
            config,
            &mut Planning::Native(planner),
            observe,
        )?);
    }
    let runtime = Runtime::new()?;
    // A file the user named, or the built-in component, with the settings each gets.
    let load = |file: &Option<PathBuf>, builtin: &str| -> Result<enact_host::Loaded> {
        Ok(match file {
            Some(path) => runtime.load_file(path)?,
            None => runtime.load_registered(builtin)?,
        })
    };
    let settings = |file: &Option<PathBuf>, builtin: Vec<(String, String)>| match file {
        Some(_) => plugins.plugin_config.clone(),
        None => builtin,
    };
    let sandbox = plugins.sandbox();
    let worlds = load(&plugins.world_plugin, "worlds")?;
    let spatial = load(&plugins.extractor_plugin, "spatial-fluents")?;
    let world = || -> Result<ComponentWorld> {
        Ok(ComponentWorld {
            world: WorldModel::new(
                &worlds,
                sandbox.clone(),
                settings(&plugins.world_plugin, vec![]),
            )?,
            scenario: text.to_string(),
        })
    };
    let relations = || -> Result<ComponentRelations> {
        Ok(ComponentRelations {
            extractor: FluentExtractor::new(
                &spatial,
                sandbox.clone(),
                settings(&plugins.extractor_plugin, vec![]),
            )?,
        })
    };
    let (name, builtin_settings): (&str, Vec<(String, String)>) = match planner {
        PlannerChoice::Astar(c) => (
            "astar",
            vec![("max-expansions".into(), c.max_expansions.to_string())],
        ),
        PlannerChoice::Uct(c) => (
            "uct",
            vec![
                ("gamma".into(), c.gamma.to_string()),
                ("iterations".into(), c.iterations.to_string()),
            ],
        ),
    };
    let mut planner = ComponentPlanner(Planner::new(
        &load(&plugins.planner_plugin, name)?,
        sandbox.clone(),
        settings(&plugins.planner_plugin, builtin_settings),
    )?);
    let model = PlannerModel {
        world: Box::new(world()?),
        relations: Box::new(relations()?),
    };
    let (mut env, mut env_relations) = (world()?, relations()?);
    // The verb is tracked by the verb-learner component too.
    let learner = VerbLearner::new(
        &load(&plugins.learner_plugin, "vfsm-learner")?,
        sandbox,
        settings(&plugins.learner_plugin, vec![]),
    )?;
    let verb: Arc<dyn VerbMachine> = Arc::new(ComponentVerb::load(learner, &verb.to_json())?);
    Ok(execute_observed(
        &mut env,
        &mut env_relations,
        model,
        verb,
        binding,
        config,
        &mut Planning::Component(&mut planner),
        observe,
    )?)
}
