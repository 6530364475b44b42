//! `enact experiment`: the paper's experiments, with their figures and tables.

use crate::args::RerunArgs;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use enact_teach::experiment::{self, Curve, Experiment, Settings};

use enact_vfsm::Label;
use std::path::PathBuf;

/// `enact experiment`: an experiment file, or one of the built-in experiments.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    /// A built-in experiment.
    #[command(subcommand)]
    pub command: Option<ExperimentCommand>,
    /// An experiment file (TOML): the curves to run, each a verb, a world, a learner or
    /// baseline, and optionally a scenario folder, episodes, trajectories and a seed
    /// (`experiments/figure2.toml` is one).
    #[arg(value_name = "FILE.toml", required = true)]
    pub file: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// Figure 2: learning curves of VFSM, ML and IRL (CSV, JSON, PNG, SVG, a planning-time
    /// table); the short form of `enact experiment experiments/figure2.toml`.
    Figure2(Box<Figure2Args>),
    /// How often the teacher's demonstrations succeed: per verb and scenario, the fraction of
    /// episode seeds whose demonstration the ground truth labels `success` (a Markdown table).
    Demonstrations(DemonstrationsArgs),
}

/// `enact experiment demonstrations`.
#[derive(Args)]
pub struct DemonstrationsArgs {
    /// Verbs as VERB-WORLD, comma-separated (e.g. `go-2d,deliver-3d`); default: every verb with
    /// a built-in scenario set.
    #[arg(long)]
    pub verbs: Option<String>,
    /// Episode seeds per scenario.
    #[arg(long, default_value_t = 5)]
    pub episodes: u32,
    /// The teaching run's seed (the episode seeds are drawn from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `enact experiment figure2`.
#[derive(Args)]
pub struct Figure2Args {
    /// Only VFSM and ML on go (a quick look).
    #[arg(long)]
    pub quick: bool,
    #[command(flatten)]
    pub run: RunArgs,
}

/// How an experiment runs, whichever file it comes from.
#[derive(Args)]
pub struct RunArgs {
    /// Learning trajectories per curve (default: the file's; 15 for Figure 2). Overrides every
    /// curve's own.
    #[arg(long)]
    pub trajectories: Option<u32>,
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// The run's seed (default: the file's). Overrides every curve's own.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Comma-separated curve ids (e.g. `go-2d-vfsm,go-3d-ml`; for Figure 2 also
    /// `go-2d-irl-unpadded`, `go-3d-irl-unpadded`); default: every curve of the experiment.
    #[arg(long)]
    pub curves: Option<String>,
    /// Episodes per trajectory (default: the file's, else the size of each curve's scenario
    /// set). Overrides every curve's own.
    #[arg(long)]
    pub episodes: Option<u32>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// `native`: the ML and IRL baselines linked in (the default, for speed); `wasm`: as
    /// their policy-learner components (the same results, tested).
    #[arg(long, value_name = "native|wasm", default_value_t = enact_teach::Engine::Native)]
    pub engine: enact_teach::Engine,
    /// Run the trajectories on N local worker processes over zenoh (0: only workers that
    /// join with `enact worker --connect`).
    #[arg(long, value_name = "N")]
    pub workers: Option<usize>,
    /// Where workers connect (zenoh endpoint; loopback unless told otherwise).
    #[arg(
        long,
        value_name = "tcp/HOST:PORT",
        default_value = "tcp/127.0.0.1:7447"
    )]
    pub listen: String,
    /// Accept only workers with these credentials (`user:password` lines).
    #[arg(long, value_name = "FILE")]
    pub users: Option<PathBuf>,
    #[command(flatten)]
    pub tls: crate::cosim::TlsArgs,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// `enact experiment`.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    match (&args.command, &args.file) {
        (Some(ExperimentCommand::Figure2(a)), _) => figure2(a),
        (Some(ExperimentCommand::Demonstrations(a)), _) => demonstrations(a),
        (None, Some(path)) => {
            let text = crate::files::read(path)?;
            let stem = path
                .file_stem()
                .map_or_else(|| "experiment".into(), |s| s.to_string_lossy().into_owned());
            let base = path.parent().unwrap_or(std::path::Path::new("."));
            let experiment =
                Experiment::parse(&text, &path.display().to_string(), &stem, Some(base))?;
            let curves =
                experiment::filter_curves(experiment.curves.clone(), args.run.curves.as_deref())?;
            run_experiment(&experiment, curves, &args.run)
        }
        (None, None) => anyhow::bail!("give an experiment file, `figure2` or `demonstrations`"),
    }
}

/// `enact experiment figure2`: its embedded file, with the extra curves selectable by id.
pub fn figure2(args: &Figure2Args) -> Result<()> {
    let experiment = Experiment::figure2()?;
    let curves = experiment::select_curves(args.run.curves.as_deref(), args.quick)?;
    run_experiment(&experiment, curves, &args.run)
}

/// `enact experiment demonstrations`.
pub fn demonstrations(args: &DemonstrationsArgs) -> Result<()> {
    use enact_teach::teacher::{self, Teacher, DEMONSTRATION_ATTEMPTS};
    let verbs: Vec<(enact_worlds::WorldKind, String)> = match &args.verbs {
        None => teacher::demonstrable()?,
        Some(list) => list
            .split(',')
            .map(|v| {
                let v = v.trim();
                let (name, world) = v
                    .rsplit_once('-')
                    .ok_or_else(|| anyhow::anyhow!("`{v}` is not VERB-WORLD (e.g. go-2d)"))?;
                Ok((enact_teach::lexicon::parse_world(world)?, name.to_string()))
            })
            .collect::<Result<_>>()?,
    };
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    println!(
        "Demonstrations the ground truth labels `success`, {} episode seeds per scenario (run \
         seed {}): the verb's script first where it has one, then at most \
         {DEMONSTRATION_ATTEMPTS} planned attempts.\n",
        args.episodes, args.seed
    );
    println!("| verb | world | scenario | succeeded | first attempt | attempts |");
    println!("|---|---|---|---|---|---|");
    let mut work = Vec::new();
    for (world, verb) in verbs {
        let tasks = enact_teach::scenarios::builtin(world, &verb)?;
        work.push((world, verb, tasks));
    }
    // Planned demonstrations (deliver in 3D) take seconds each: the bar (on stderr, on a
    // terminal) says how far the survey is.
    let total: u64 = work
        .iter()
        .map(|(_, _, tasks)| tasks.len() as u64 * u64::from(args.episodes))
        .sum();
    let bar = crate::progress::Progress::new(total, 0, "demonstrations");
    for (world, verb, tasks) in work {
        let world_name = enact_worlds::world_name(world);
        let teacher = Teacher::builtin(world, &verb)?;
        let rows = teacher::survey(&teacher, &tasks, args.seed, args.episodes, threads, &|| {
            bar.inc(None)
        })
        .with_context(|| format!("demonstrating {verb} in the {world_name} world"))?;
        // Rows go to stdout between the bar's redraws.
        bar.suspend(|| {
            for r in &rows {
                println!(
                    "| {verb} | {world_name} | {} | {}/{} | {}/{} | {} |",
                    r.scenario, r.succeeded, r.asked, r.first_attempt, r.asked, r.attempts
                );
            }
            let sum = |f: fn(&teacher::SurveyRow) -> u32| rows.iter().map(f).sum::<u32>();
            let (succeeded, asked, first) = (
                sum(|r| r.succeeded),
                sum(|r| r.asked),
                sum(|r| r.first_attempt),
            );
            let percent = |n: u32| 100.0 * f64::from(n) / f64::from(asked.max(1));
            println!(
                "| **{verb}** | {world_name} | all | **{succeeded}/{asked} ({:.0}%)** | {first}/{asked} ({:.0}%) | {} |",
                percent(succeeded),
                percent(first),
                sum(|r| r.attempts)
            );
        });
    }
    bar.finish();
    Ok(())
}

/// Runs an experiment's `curves` and writes its outputs, named after the experiment.
fn run_experiment(experiment: &Experiment, mut curves: Vec<Curve>, args: &RunArgs) -> Result<()> {
    if args.workers.is_some() {
        args.tls.fits(Some(&args.listen), "listen")?;
    }
    let distributed = match args.workers {
        Some(n) => Some(enact_cosim::distributed::CoordinatorOptions {
            listen: args.listen.clone(),
            local_workers: n,
            program: std::env::current_exe().context("cannot find the enact binary")?,
            users: args.users.clone(),
            idle_limit: std::time::Duration::from_secs(120),
            tls: args.tls.router()?,
        }),
        None => None,
    };
    // A flag given on the command line is the user's last word, over every curve's own value.
    for c in &mut curves {
        if args.trajectories.is_some() {
            c.trajectories = None;
        }
        if args.seed.is_some() {
            c.seed = None;
        }
        if args.episodes.is_some() {
            c.episodes = None;
        }
    }
    let settings = Settings {
        trajectories: args.trajectories.unwrap_or(experiment.trajectories),
        seed: args.seed.unwrap_or(experiment.seed),
        episodes: args.episodes.or(experiment.episodes),
        threads: args
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        engine: args.engine,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let total = experiment::plan(&curves, &settings).len() as u64;
    let bar = crate::progress::Progress::new(total, 0, "trajectories");
    let recorder = match &args.rerun.sink()? {
        Some(sink) => Some(
            enact_viewer::Recorder::open(sink, "experiment", enact_viewer::Layout::Experiment)
                .context("cannot start the Rerun recording")?,
        ),
        None => None,
    };
    let logging_failed = std::sync::Mutex::new(None);
    let clock = std::time::Instant::now();
    let progress = |_: usize, _: usize, records: &[experiment::Record]| {
        if let (Some(r), Some(first)) = (&recorder, records.first()) {
            let successes: Vec<(u32, bool)> = records
                .iter()
                .map(|x| (x.episode, x.label == Label::Success))
                .collect();
            if let Err(e) = r.log_trajectory(&first.curve, first.trajectory, &successes) {
                *logging_failed.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            }
        }
        let message = records.first().map(|first| {
            let ok = records.iter().filter(|r| r.label == Label::Success).count();
            format!(
                "{} #{}: {ok}/{} successful",
                first.curve,
                first.trajectory,
                records.len()
            )
        });
        bar.inc(message);
    };
    let records = match &distributed {
        None => experiment::run(&curves, &settings, &progress)?,
        Some(options) => enact_cosim::distributed::run(&curves, &settings, options, &progress)
            .context("running the experiment on workers")?,
    };
    bar.finish();
    let wall = clock.elapsed().as_secs_f64();
    let points = experiment::summarise(&curves, &records);
    if let Some(r) = recorder {
        if let Some(e) = logging_failed
            .into_inner()
            .unwrap_or_else(|p| p.into_inner())
        {
            return Err(e).context("recording to Rerun");
        }
        for c in &curves {
            let mine: Vec<(u32, f64, f64)> = points
                .iter()
                .filter(|p| p.curve == c.id)
                .map(|p| (p.episode, p.success, p.planning_ms))
                .collect();
            r.log_curve(&c.id, &mine)?;
        }
        r.finish().context("finishing the Rerun recording")?;
    }
    let write = |name: &str, text: &str| -> Result<()> {
        let path = args.out.join(name);
        crate::files::write_atomic(&path, text)
    };
    let name = &experiment.name;
    write(&format!("{name}.csv"), &experiment::to_csv(&records))?;
    write(
        &format!("{name}-curves.csv"),
        &experiment::points_csv(&points),
    )?;
    let json = serde_json::json!({
        "experiment": name,
        "description": experiment.description,
        "settings": settings,
        "wall_seconds": wall,
        "curves": curves,
        "points": points,
        "records": records,
    });
    write(
        &format!("{name}.json"),
        &serde_json::to_string_pretty(&json)?,
    )?;
    let table = experiment::planning_table(&curves, &points);
    write(
        "planning-time.md",
        &format!(
            "Mean planning time per episode (s), {} trajectories, seed {}.\n\n{table}",
            settings.trajectories, settings.seed
        ),
    )?;
    enact_teach::figure::write(
        &curves,
        &points,
        &args.out.join(format!("{name}.png")),
        &args.out.join(format!("{name}.svg")),
    )?;
    let episodes = points.iter().map(|p| p.episode).max().unwrap_or(0);
    println!(
        "\nsuccess rate by episode (fraction of trajectories; ±1 sd and 95% intervals in {name}-curves.csv)"
    );
    let numbers: Vec<String> = (1..=episodes).map(|k| format!("{k:>4}")).collect();
    println!("{:<30} {}", "curve \\ episode", numbers.join(" "));
    for c in &curves {
        let mine: Vec<_> = points.iter().filter(|p| p.curve == c.id).collect();
        let curve: Vec<String> = mine.iter().map(|p| format!("{:.2}", p.success)).collect();
        println!("{:<30} {}", c.id, curve.join(" "));
    }
    println!("\nmean planning time per episode, in seconds (`all`: the sum over episodes)\n");
    println!("{table}");
    println!(
        "{} trajectories in {wall:.1} s on {}; wrote {name}.csv, {name}-curves.csv, {name}.json, {name}.png, {name}.svg and planning-time.md in {}",
        total,
        match &distributed {
            Some(d) if d.local_workers > 0 => format!("{} worker processes", d.local_workers),
            Some(_) => "remote workers".to_string(),
            None => format!("{} threads", settings.threads),
        },
        args.out.display()
    );
    Ok(())
}
