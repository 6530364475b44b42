//! Distributed learning experiments over zenoh.
//!
//! The coordinator is a zenoh router. Workers (`enact worker --connect tcp/HOST:PORT`, started
//! by the coordinator or by hand anywhere) join as clients, declare a liveliness token, and run
//! one learning trajectory at a time. The coordinator hands out trajectories, re-issues the one
//! a worker held when its token disappears (the process died or its link dropped), and keeps the
//! first result of each trajectory, so every result counts exactly once. Trajectories are
//! seeded by their index, so the records do not depend on which worker ran them.
//!
//! Key expressions, under `enact/experiment/`:
//! - `worker/<id>`: a worker's liveliness token;
//! - `assign/<id>`: the coordinator's job for that worker;
//! - `result`: a worker's records for a job (or its error);
//! - `done`: the experiment is over, workers exit.

use crate::transport::ZenohSettings;
use crate::{BusError, CosimError};
use enact_teach::experiment::{
    plan, run_trajectory, sort_records, Curve, Record, Settings, Shared,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::{Duration, Instant};
use zenoh::Wait;

const PREFIX: &str = "enact/experiment";

/// One learning trajectory to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// The job's number (its index in the experiment).
    pub id: u64,
    /// The curve.
    pub curve: Curve,
    /// 0-based trajectory.
    pub trajectory: u32,
    /// Its seed.
    pub seed: u64,
    /// Episodes (`None`: the verb's scenario set).
    pub episodes: Option<u32>,
    /// Where the baselines run.
    pub engine: enact_teach::Engine,
}

#[derive(Debug, Serialize, Deserialize)]
struct JobResult {
    worker: String,
    job: u64,
    outcome: Result<Vec<Record>, String>,
}

/// How the coordinator runs.
#[derive(Clone, Debug)]
pub struct CoordinatorOptions {
    /// Where workers connect (`tcp/127.0.0.1:7447`); loopback unless told otherwise.
    pub listen: String,
    /// Local worker processes to start.
    pub local_workers: usize,
    /// The program whose `worker` subcommand runs a worker (the `enact` binary).
    pub program: PathBuf,
    /// Accepted credentials (`user:password` lines); `None` accepts any worker that can reach
    /// the endpoint.
    pub users: Option<PathBuf>,
    /// Give up when no worker has been connected for this long.
    pub idle_limit: Duration,
    /// TLS on a `tls/HOST:PORT` endpoint (the local workers get its authority).
    pub tls: Option<crate::Tls>,
}

/// A trajectory's records, or why the experiment stopped.
pub type Progress<'a> = &'a (dyn Fn(usize, usize, &[Record]) + Sync);

struct LocalWorkers {
    children: Vec<Child>,
}

impl Drop for LocalWorkers {
    fn drop(&mut self) {
        let until = Instant::now() + Duration::from_secs(5);
        for child in &mut self.children {
            crate::run::stop_child(child, until);
        }
    }
}

enum Event {
    Joined(String),
    Left(String),
    Result(Vec<u8>),
}

fn zerr(what: &str) -> impl FnOnce(zenoh::Error) -> CosimError + '_ {
    move |source| {
        CosimError::Bus(BusError::Zenoh {
            what: what.to_string(),
            source,
        })
    }
}

/// Runs every (curve, trajectory) on workers over zenoh. Records come back sorted as
/// [`enact_teach::experiment::run`] sorts them.
pub fn run(
    curves: &[Curve],
    settings: &Settings,
    options: &CoordinatorOptions,
    progress: Progress<'_>,
) -> Result<Vec<Record>, CosimError> {
    let jobs: Vec<Job> = plan(curves, settings)
        .into_iter()
        .enumerate()
        .map(|(id, p)| Job {
            id: id as u64,
            curve: curves[p.curve].clone(),
            trajectory: p.trajectory,
            seed: p.seed,
            episodes: p.episodes,
            engine: settings.engine,
        })
        .collect();

    let credentials = options
        .users
        .as_deref()
        .map(crate::credentials::Credentials::with_local)
        .transpose()?;
    let session = ZenohSettings {
        router: true,
        listen: vec![options.listen.clone()],
        dictionary: credentials.as_ref().map(|c| c.dictionary().to_path_buf()),
        tls: options.tls.clone(),
        ..ZenohSettings::default()
    }
    .open()?;

    let (tx, rx) = channel::<Event>();
    let liveliness_tx = tx.clone();
    // With history: a worker that joined between the session opening and this subscriber
    // (a worker started the moment the port listens) is seen too, not left waiting forever.
    let _workers_seen = session
        .liveliness()
        .declare_subscriber(format!("{PREFIX}/worker/*"))
        .history(true)
        .callback(move |sample| {
            let id = sample
                .key_expr()
                .as_str()
                .rsplit('/')
                .next()
                .unwrap_or_default()
                .to_string();
            let _ = liveliness_tx.send(match sample.kind() {
                zenoh::sample::SampleKind::Put => Event::Joined(id),
                zenoh::sample::SampleKind::Delete => Event::Left(id),
            });
        })
        .wait()
        .map_err(zerr("liveliness subscriber"))?;
    let _results = session
        .declare_subscriber(format!("{PREFIX}/result"))
        .callback(move |sample| {
            let _ = tx.send(Event::Result(sample.payload().to_bytes().to_vec()));
        })
        .wait()
        .map_err(zerr("result subscriber"))?;
    tracing::info!(endpoint = %options.listen, jobs = jobs.len(), "experiment coordinator listening");

    let mut local = LocalWorkers {
        children: Vec::new(),
    };
    for _ in 0..options.local_workers {
        let mut command = Command::new(&options.program);
        command
            .args(["worker", "--connect", &options.listen, "--watch-stdin"])
            .stdin(Stdio::piped())
            .stdout(Stdio::null());
        if let Some(c) = &credentials {
            c.hand_to(&mut command);
        }
        if let Some(tls) = &options.tls {
            command.arg("--tls-ca").arg(&tls.ca);
        }
        local
            .children
            .push(command.spawn().map_err(|e| CosimError::Io {
                what: format!("cannot start a worker ({})", options.program.display()),
                source: e,
            })?);
    }

    let mut queue: VecDeque<u64> = jobs.iter().map(|j| j.id).collect();
    let mut idle: BTreeSet<String> = BTreeSet::new();
    let mut busy: BTreeMap<String, u64> = BTreeMap::new();
    let mut results: BTreeMap<u64, Vec<Record>> = BTreeMap::new();
    let mut last_worker_seen = Instant::now();
    while results.len() < jobs.len() {
        // Hand out work to idle workers.
        while let (Some(worker), Some(&job)) = (idle.iter().next().cloned(), queue.front()) {
            let message =
                serde_json::to_vec(&jobs[job as usize]).map_err(|source| CosimError::Json {
                    what: "an assignment".into(),
                    source,
                })?;
            session
                .put(format!("{PREFIX}/assign/{worker}"), message)
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .wait()
                .map_err(zerr("assigning a job"))?;
            tracing::info!(%worker, job, "assigned");
            queue.pop_front();
            idle.remove(&worker);
            busy.insert(worker, job);
        }
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(Event::Joined(w)) => {
                tracing::info!(worker = %w, "worker joined");
                if !busy.contains_key(&w) {
                    idle.insert(w);
                }
            }
            Ok(Event::Left(w)) => {
                idle.remove(&w);
                if let Some(job) = busy.remove(&w) {
                    if !results.contains_key(&job) {
                        tracing::warn!(worker = %w, job, "worker left; re-issuing its trajectory");
                        queue.push_front(job);
                    }
                } else {
                    tracing::info!(worker = %w, "worker left");
                }
            }
            Ok(Event::Result(bytes)) => {
                let result: JobResult =
                    serde_json::from_slice(&bytes).map_err(|source| CosimError::Json {
                        what: "a worker's result".into(),
                        source,
                    })?;
                if busy.get(&result.worker) == Some(&result.job) {
                    busy.remove(&result.worker);
                    idle.insert(result.worker.clone());
                }
                match result.outcome {
                    Ok(records) => {
                        // The first result of a job counts; a re-issued job's second is dropped.
                        if !results.contains_key(&result.job) {
                            progress(results.len() + 1, jobs.len(), &records);
                            results.insert(result.job, records);
                            queue.retain(|&j| j != result.job);
                        }
                    }
                    Err(e) => {
                        let job = &jobs[result.job as usize];
                        return Err(CosimError::Protocol(format!(
                            "worker `{}`: {} trajectory {}: {e}",
                            result.worker, job.curve.id, job.trajectory
                        )));
                    }
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                return Err(CosimError::Bus(BusError::Disconnected))
            }
        }
        if !idle.is_empty() || !busy.is_empty() {
            last_worker_seen = Instant::now();
        } else if last_worker_seen.elapsed() > options.idle_limit {
            return Err(CosimError::Protocol(format!(
                "no worker connected to {} for {:.0} s ({} of {} trajectories done)",
                options.listen,
                options.idle_limit.as_secs_f64(),
                results.len(),
                jobs.len()
            )));
        }
    }
    let _ = session
        .put(format!("{PREFIX}/done"), Vec::<u8>::new())
        .wait();
    drop(local);
    let mut records: Vec<Record> = results.into_values().flatten().collect();
    sort_records(curves, &mut records);
    Ok(records)
}

/// A worker's identity on the network: host and process, unique per run.
fn worker_id() -> String {
    let host = std::fs::read_to_string("/etc/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "host".into());
    let clean: String = host
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect();
    format!(
        "{clean}-{}-{}",
        std::process::id(),
        &crate::credentials::local_secret()[..6]
    )
}

/// Runs a worker until the coordinator says the experiment is done. Fails at once when the
/// coordinator cannot be reached or refuses the credentials.
pub fn work(settings: &ZenohSettings) -> Result<(), CosimError> {
    let session = settings.open()?;
    let id = worker_id();
    let (tx, rx) = channel::<Option<Vec<u8>>>();
    let done_tx = tx.clone();
    // Subscriptions first: when the coordinator sees the token, it can already assign work.
    let _assignments = session
        .declare_subscriber(format!("{PREFIX}/assign/{id}"))
        .callback(move |sample| {
            let _ = tx.send(Some(sample.payload().to_bytes().to_vec()));
        })
        .wait()
        .map_err(zerr("assignment subscriber"))?;
    let _done = session
        .declare_subscriber(format!("{PREFIX}/done"))
        .callback(move |_| {
            let _ = done_tx.send(None);
        })
        .wait()
        .map_err(zerr("done subscriber"))?;
    let _token = session
        .liveliness()
        .declare_token(format!("{PREFIX}/worker/{id}"))
        .wait()
        .map_err(zerr("liveliness token"))?;
    tracing::info!(worker = %id, "worker joined");
    // What this worker's trajectories share (the same teaching, the same demonstrations).
    let shared = Shared::default();
    while let Ok(Some(bytes)) = rx.recv() {
        let job: Job = serde_json::from_slice(&bytes).map_err(|source| CosimError::Json {
            what: "an assignment".into(),
            source,
        })?;
        tracing::info!(worker = %id, curve = %job.curve.id, trajectory = job.trajectory, "running");
        let outcome = run_trajectory(
            &job.curve,
            job.trajectory,
            job.seed,
            job.episodes,
            job.engine,
            &shared,
        )
        .map_err(|e| e.to_string());
        let message = serde_json::to_vec(&JobResult {
            worker: id.clone(),
            job: job.id,
            outcome,
        })
        .map_err(|source| CosimError::Json {
            what: "a job's result".into(),
            source,
        })?;
        session
            .put(format!("{PREFIX}/result"), message)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .map_err(zerr("sending a result"))?;
    }
    shared.log_reuse();
    tracing::info!(worker = %id, "experiment done");
    Ok(())
}
