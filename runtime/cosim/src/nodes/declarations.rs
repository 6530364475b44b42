//! The names a run declares once, in step 0's messages, and their decoding.

use super::*;

/// The vocabulary as a message.
pub fn declare_vocabulary(v: &Vocabulary) -> VocabularyDecl {
    VocabularyDecl {
        objects: v.objects.clone(),
        attributes: v.attributes.clone(),
        actions: v.actions.clone(),
    }
}

pub(super) fn vocabulary_of(d: &VocabularyDecl) -> Vocabulary {
    Vocabulary {
        objects: d.objects.clone(),
        attributes: d.attributes.clone(),
        actions: d.actions.clone(),
    }
}

pub(super) fn fluents_of(d: &FluentDecl) -> Vec<GroundFluent> {
    d.fluents
        .iter()
        .map(|(p, args)| GroundFluent {
            predicate: enact_exec::intern(p),
            args: args.clone(),
        })
        .collect()
}
