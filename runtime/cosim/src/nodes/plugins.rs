//! Loading a node's components into its sandbox.

use super::*;

/// Loads components once per node, each instance in the node's sandbox.
pub(super) struct Plugins {
    pub(super) runtime: Option<Runtime>,
    pub(super) sandbox: Sandbox,
}

impl Plugins {
    pub(super) fn runtime(&mut self) -> Result<&Runtime, CosimError> {
        let runtime = match self.runtime.take() {
            Some(runtime) => runtime,
            None => Runtime::new()?,
        };
        Ok(self.runtime.insert(runtime))
    }

    pub(super) fn load(&mut self, source: &PluginSource) -> Result<enact_host::Loaded, CosimError> {
        let runtime = self.runtime()?;
        Ok(match source {
            PluginSource::Builtin(name) => runtime.load_registered(name)?,
            PluginSource::File(path) => runtime.load_file(path)?,
            PluginSource::Native => {
                return Err(CosimError::Plugin("a native part has no component".into()))
            }
        })
    }

    pub(super) fn world(
        &mut self,
        source: &PluginSource,
        context: &RunContext,
        settings: &BTreeMap<String, String>,
    ) -> Result<Box<dyn WorldSim + Send>, CosimError> {
        Ok(match source {
            PluginSource::Native => Box::new(NativeWorld::new(context.scenario.clone())),
            other => Box::new(ComponentWorld {
                world: WorldModel::new(&self.load(other)?, self.sandbox.clone(), pairs(settings))?,
                scenario: context.scenario_text.clone(),
            }),
        })
    }

    pub(super) fn relations(
        &mut self,
        source: &PluginSource,
        settings: &BTreeMap<String, String>,
    ) -> Result<Box<dyn Relations + Send>, CosimError> {
        Ok(match source {
            PluginSource::Native => Box::new(NativeRelations::default()),
            other => Box::new(ComponentRelations {
                extractor: FluentExtractor::new(
                    &self.load(other)?,
                    self.sandbox.clone(),
                    pairs(settings),
                )?,
            }),
        })
    }

    pub(super) fn verb(
        &mut self,
        source: &PluginSource,
        context: &RunContext,
        settings: &BTreeMap<String, String>,
    ) -> Result<Arc<dyn VerbMachine>, CosimError> {
        Ok(match source {
            PluginSource::Native => Arc::new(context.verb.clone()),
            other => {
                let learner =
                    VerbLearner::new(&self.load(other)?, self.sandbox.clone(), pairs(settings))?;
                Arc::new(ComponentVerb::load(learner, &context.verb.to_json())?)
            }
        })
    }
}

pub(super) fn pairs(settings: &BTreeMap<String, String>) -> Vec<(String, String)> {
    settings
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

pub(super) fn source(spec: Option<&str>, default: &str) -> PluginSource {
    PluginSource::parse(spec.unwrap_or(default))
}
