//! The teacher node: the judge of the finished trace.

use super::*;

pub(super) struct TeacherNode {
    pub(super) teacher: enact_teach::Teacher,
    pub(super) propositions: Vec<String>,
    pub(super) states: Vec<Vec<String>>,
}

impl Behaviour for TeacherNode {
    fn act(&mut self, _step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        let Some(Body::Stage {
            observed,
            propositions,
            ..
        }) = inputs.get(&Port::Stage).map(|e| &e.body)
        else {
            return Err(missing(Port::Stage));
        };
        if let Some(p) = propositions {
            self.propositions = p.clone();
        }
        self.states
            .push(render_observed(observed, &self.propositions));
        match inputs.get(&Port::Action).map(|e| &e.body) {
            Some(Body::Action { action: None }) => {
                let label = self.teacher.label(&self.states)?;
                Ok(vec![(Port::Label, Body::Label { label })])
            }
            Some(Body::Action { .. }) => Ok(Vec::new()),
            _ => Err(missing(Port::Action)),
        }
    }
}
