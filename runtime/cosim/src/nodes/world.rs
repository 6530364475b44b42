//! The world node: the environment that applies actions and publishes states.

use super::*;

pub(super) struct WorldNode {
    pub(super) world: Box<dyn WorldSim + Send>,
    pub(super) seed: u64,
    pub(super) state: Vec<f64>,
}

impl Behaviour for WorldNode {
    fn act(&mut self, step: u32, inputs: &Inputs) -> Result<Vec<(Port, Body)>, CosimError> {
        if step == 0 {
            let vocabulary = self.world.vocabulary()?;
            self.state = self.world.reset(self.seed)?;
            finite(&self.state)?;
            return Ok(vec![(
                Port::State,
                Body::State {
                    state: self.state.clone(),
                    vocabulary: Some(declare_vocabulary(&vocabulary)),
                },
            )]);
        }
        let action = match inputs.get(&Port::Action).map(|e| &e.body) {
            Some(Body::Action { action }) => *action,
            _ => return Err(missing(Port::Action)),
        };
        let Some(action) = action else {
            return Ok(Vec::new());
        };
        let t = u64::from(step - 1);
        self.state = self
            .world
            .step(&self.state, action, enact_worlds::step_seed(self.seed, t))?;
        finite(&self.state)?;
        Ok(vec![(
            Port::State,
            Body::State {
                state: self.state.clone(),
                vocabulary: None,
            },
        )])
    }
}

/// JSON has no NaN or infinity, and no verb can be tracked over them: a world that produces
/// one is stopped here, named, rather than sending a state no reader can decode.
fn finite(state: &[f64]) -> Result<(), CosimError> {
    match state.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(CosimError::Plugin(format!(
            "the world produced a state whose value {i} is {} (values must be finite numbers)",
            state[i]
        ))),
    }
}
