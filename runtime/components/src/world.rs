//! World-model and fluent-extractor components behind the executor's [`WorldSim`] and
//! [`Relations`].

use crate::plugin;
use enact_exec::{intern, ExecError, Relations, WorldSim};
use enact_host::{FluentExtractor, WorldModel};
use enact_vfsm::BitSet;
use enact_worlds::fluents::GroundFluent;
use enact_worlds::Vocabulary;

/// A world-model component and the scenario text it simulates.
pub struct ComponentWorld {
    /// The component instance.
    pub world: WorldModel,
    /// The scenario's text.
    pub scenario: String,
}

impl WorldSim for ComponentWorld {
    fn vocabulary(&mut self) -> Result<Vocabulary, ExecError> {
        let v = self.world.vocabulary(&self.scenario).map_err(plugin)?;
        Ok(Vocabulary {
            objects: v.objects.into_iter().map(|o| (o.name, o.class)).collect(),
            attributes: v.attributes,
            actions: v.actions,
        })
    }
    fn reset(&mut self, seed: u64) -> Result<Vec<f64>, ExecError> {
        self.world.reset(&self.scenario, seed).map_err(plugin)
    }
    fn step(&mut self, state: &[f64], action: u32, seed: u64) -> Result<Vec<f64>, ExecError> {
        self.world.step(state, action, seed).map_err(plugin)
    }
}

/// A fluent-extractor component.
pub struct ComponentRelations {
    /// The component instance.
    pub extractor: FluentExtractor,
}

impl Relations for ComponentRelations {
    fn declare(&mut self, vocabulary: &Vocabulary) -> Result<Vec<GroundFluent>, ExecError> {
        let v = enact_host::WorldVocabulary {
            objects: vocabulary
                .objects
                .iter()
                .map(|(name, class)| enact_host::ObjectDecl {
                    name: name.clone(),
                    class: class.clone(),
                })
                .collect(),
            attributes: vocabulary.attributes.clone(),
            actions: vocabulary.actions.clone(),
        };
        // Predicates are leaked into 'static names once per declaration; declarations happen
        // once per run and the set of predicate names is small.
        Ok(self
            .extractor
            .declare(&v)
            .map_err(plugin)?
            .into_iter()
            .map(|d| GroundFluent {
                predicate: intern(&d.predicate),
                args: d.args,
            })
            .collect())
    }
    fn extract(&mut self, previous: Option<&[f64]>, current: &[f64]) -> Result<BitSet, ExecError> {
        Ok(BitSet::from_words(
            &self.extractor.extract(previous, current).map_err(plugin)?,
        ))
    }
}
