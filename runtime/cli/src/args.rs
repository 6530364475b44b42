//! Arguments several commands share: where verb models run, and where a run streams to Rerun.

use crate::backend::EngineChoice;
use clap::Args;
use enact_exec::Engine;
use std::path::PathBuf;

/// Where verb models are learned and tracked.
#[derive(Args, Clone)]
pub struct EngineArgs {
    /// `wasm`: in the verb-learner component (the default); `native`: linked into the binary.
    #[arg(long, value_name = "native|wasm", default_value_t = Engine::Wasm, global = true)]
    pub engine: Engine,
    /// Use this verb-learner component instead of the built-in one.
    #[arg(long, value_name = "FILE.wasm", global = true)]
    pub learner_plugin: Option<PathBuf>,
}

impl EngineArgs {
    /// The verb learner these arguments name.
    pub fn choice(&self) -> EngineChoice {
        match (self.engine, &self.learner_plugin) {
            (Engine::Native, _) => EngineChoice::Native,
            (Engine::Wasm, Some(path)) => EngineChoice::File(path.clone()),
            (Engine::Wasm, None) => EngineChoice::Builtin,
        }
    }
}

/// Where a run is streamed to Rerun (off unless asked).
#[derive(Args, Clone, Default)]
pub struct RerunArgs {
    /// Stream to Rerun: `save FILE.rrd`, `spawn [PORT]` (start a local viewer) or
    /// `connect [HOST:PORT]` (a running viewer; default 127.0.0.1:9876).
    #[arg(long, num_args = 1..=2, value_names = ["SINK", "TARGET"])]
    pub rerun: Option<Vec<String>>,
}

impl RerunArgs {
    pub fn sink(&self) -> anyhow::Result<Option<enact_viewer::Sink>> {
        self.rerun
            .as_deref()
            .map(enact_viewer::Sink::parse)
            .transpose()
            .map_err(Into::into)
    }
}
