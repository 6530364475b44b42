//! The teacher node: the judge of the finished trace, and in a teaching graph the one who
//! demonstrates and hands the learner its lesson.

use super::*;

pub(super) struct TeacherNode {
    pub(super) teacher: enact_teach::Teacher,
    pub(super) propositions: Vec<String>,
    pub(super) states: Vec<Vec<String>>,
    /// A teaching graph's episode: the scenario to demonstrate in, its seed, and when to.
    pub(super) lesson: Option<(enact_teach::Task, u64, enact_teach::Demonstrations)>,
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
                let mut out = vec![(Port::Label, Body::Label { label })];
                if let Some((task, seed, when)) = &self.lesson {
                    // As `enact teach`'s automatic teacher: demonstrate after a failure (or
                    // always), and say how the demonstration went.
                    let demonstration = match when.after(label) {
                        true => {
                            let demo = self.teacher.demonstrate(task, *seed)?;
                            Some(crate::message::Demonstration {
                                states: demo.execution.trace().states,
                                label: demo.label,
                            })
                        }
                        false => None,
                    };
                    out.push((
                        Port::Lesson,
                        Body::Lesson {
                            execution: std::mem::take(&mut self.states),
                            label,
                            demonstration,
                        },
                    ));
                }
                Ok(out)
            }
            Some(Body::Action { .. }) => Ok(Vec::new()),
            _ => Err(missing(Port::Action)),
        }
    }
}
