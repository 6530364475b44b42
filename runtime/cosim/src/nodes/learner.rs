//! The learner node of a teaching graph: the verb-learner component, given the verb as learned
//! so far at each episode, learns the episode's lesson (the labelled execution, then the
//! teacher's demonstration if it succeeded) and publishes the model it learned.

use super::*;

pub(super) struct LearnerNode {
    pub(super) learner: LearnerEngine,
}

/// Where learning happens: the component, or the model linked in (`plugin = "native"`).
pub(super) enum LearnerEngine {
    Component(Arc<ComponentVerb>),
    Native(Box<VerbModel>),
}

impl Behaviour for LearnerNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::Lesson {
            execution,
            label,
            demonstration,
        }) = inputs.get(&Port::Lesson).map(|e| &e.body)
        else {
            return Err(missing(Port::Lesson));
        };
        let mut examples = vec![(execution, *label)];
        // A failed demonstration teaches nothing (its teacher could not do it either).
        if let Some(d) = demonstration.as_ref().filter(|d| d.label == Label::Success) {
            examples.push((&d.states, d.label));
        }
        let (model, states) = match &mut self.learner {
            LearnerEngine::Component(verb) => {
                for (states, label) in examples {
                    verb.learn(states, label)?;
                }
                (verb.save()?, verb.state_count()?)
            }
            LearnerEngine::Native(model) => {
                for (states, label) in examples {
                    model
                        .learn(states, label)
                        .map_err(|e| CosimError::Plugin(format!("learning: {e}")))?;
                }
                (model.to_json(), model.machine().state_count())
            }
        };
        Ok(vec![(
            Port::Model,
            Body::Model {
                model,
                states: states as u32,
            },
        )])
    }
}
