//! The extractor node: a world state to the fluents that hold in it.

use super::*;

pub(super) struct ExtractorNode {
    pub(super) relations: Box<dyn Relations + Send>,
    pub(super) previous: Option<Vec<f64>>,
}

impl Behaviour for ExtractorNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::State { state, vocabulary }) = inputs.get(&Port::State).map(|e| &e.body)
        else {
            return Err(missing(Port::State));
        };
        let declared = match vocabulary {
            Some(decl) => {
                let vocabulary = vocabulary_of(decl);
                let fluents = self.relations.declare(&vocabulary)?;
                Some(FluentDecl {
                    vocabulary: decl.clone(),
                    names: fluents
                        .iter()
                        .map(|f| enact_worlds::fluents::render(f, &vocabulary))
                        .collect(),
                    fluents: fluents
                        .into_iter()
                        .map(|f| (f.predicate.to_string(), f.args))
                        .collect(),
                })
            }
            None => None,
        };
        let set = self.relations.extract(self.previous.as_deref(), state)?;
        self.previous = Some(state.clone());
        Ok(vec![(
            Port::Fluents,
            Body::Fluents {
                words: set.words().to_vec(),
                declared,
            },
        )])
    }
}

/// The lifting of a run, built from the extractor's declaration.
pub(super) fn lifting_from(
    decl: &FluentDecl,
    verb: &dyn VerbMachine,
    binding: &Binding,
) -> Lifting {
    Lifting::new(
        &fluents_of(decl),
        &vocabulary_of(&decl.vocabulary),
        verb,
        binding,
    )
}
