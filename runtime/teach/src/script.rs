//! The teacher's scripted demonstrations, as the authors scripted theirs: the agent approaches
//! the objects of a list of roles in turn, facing each until it touches it, then stops. The
//! script of each verb is data (`demonstration` in `worlds/verbs/verbs.toml`).
//!
//! The controller steers with the world's true dynamics: the environment's noise at each step
//! comes from the run's seed, so the teacher (which knows the world) simulates each candidate
//! action exactly and looks two actions ahead. It is not a learner's planner; it only makes the
//! demonstrations a teacher can give. Its trace is still checked against the ground truth.

use crate::scenarios::Task;
use crate::TeachError;
use enact_exec::{Controller, ExecError};
use enact_vfsm::Signature;
use enact_worlds::{Scenario, WorldKind};

/// How much a radian of heading away from the goal costs, in metres of distance: enough that
/// the agent turns to face its goal before closing in (the verbs want the goal in front).
const HEADING_WEIGHT: f64 = 0.4;

/// What reaching a cost one action later costs, and what an action that does not close in
/// costs (m): the second keeps the agent moving, so the state before contact is a closing-in
/// one.
const LATER: f64 = 0.02;
const STALL: f64 = 0.1;

/// Contact, within this gap between the surfaces (m).
const CONTACT: f64 = 0.02;

/// Approaches the script's objects in turn (see the module's documentation).
pub struct Approach {
    scenario: Scenario,
    seed: u64,
    robot: usize,
    goals: Vec<usize>,
    stage: usize,
    actions: u32,
    idle: u32,
    attrs: Layout,
}

/// Where the position, heading and size are in an object's attributes.
#[derive(Clone, Copy)]
struct Layout {
    stride: usize,
    x: usize,
    y: usize,
    heading: usize,
    radius: usize,
}

impl Approach {
    /// The controller for `script` (role names of `signature`) in `task`, for the run seeded
    /// `seed`; `None` when the world has no heading or sizes to steer by (the 3D world), or
    /// a role of the script is not the verb's.
    pub fn new(
        task: &Task,
        signature: &Signature,
        script: &[String],
        seed: u64,
    ) -> Result<Option<Approach>, TeachError> {
        let scenario = &task.scenario;
        if scenario.world != WorldKind::TwoD {
            return Ok(None);
        }
        let binding = task.binding(signature)?;
        let object = |role: &str| -> Option<usize> {
            let r = signature.roles.iter().position(|x| x == role)?;
            scenario.index_of(&binding.objects[r])
        };
        let Some(robot) = signature.roles.first().and_then(|r| object(r)) else {
            return Ok(None);
        };
        let Some(goals) = script.iter().map(|r| object(r)).collect::<Option<Vec<_>>>() else {
            return Ok(None);
        };
        let attributes = enact_worlds::attributes(scenario.world);
        let at = |name: &str| attributes.iter().position(|a| *a == name);
        let (Some(x), Some(y), Some(heading), Some(radius)) =
            (at("x"), at("y"), at("heading"), at("radius"))
        else {
            return Ok(None);
        };
        let vocabulary = enact_worlds::vocabulary(scenario);
        Ok(Some(Approach {
            scenario: scenario.clone(),
            seed,
            robot,
            goals,
            stage: 0,
            actions: enact_worlds::actions(scenario.world).len() as u32,
            idle: vocabulary.idle_action(),
            attrs: Layout {
                stride: attributes.len(),
                x,
                y,
                heading,
                radius,
            },
        }))
    }

    fn get(&self, state: &[f64], object: usize, attr: usize) -> f64 {
        state
            .get(object * self.attrs.stride + attr)
            .copied()
            .unwrap_or(0.0)
    }

    /// The gap between the surfaces of the robot and `goal`, and the angle between the robot's
    /// heading and the direction to the goal.
    fn geometry(&self, state: &[f64], goal: usize) -> (f64, f64) {
        let a = self.attrs;
        let (rx, ry) = (
            self.get(state, self.robot, a.x),
            self.get(state, self.robot, a.y),
        );
        let (gx, gy) = (self.get(state, goal, a.x), self.get(state, goal, a.y));
        let gap = (gx - rx).hypot(gy - ry)
            - self.get(state, self.robot, a.radius)
            - self.get(state, goal, a.radius);
        let bearing = enact_worlds::wrap_angle(
            (gy - ry).atan2(gx - rx) - self.get(state, self.robot, a.heading),
        );
        (gap, bearing.abs())
    }

    fn cost(&self, state: &[f64], goal: usize) -> f64 {
        let (gap, off) = self.geometry(state, goal);
        if gap <= CONTACT {
            // Touching it facing it is the goal; touching it sideways is worth less.
            return HEADING_WEIGHT * off;
        }
        gap + HEADING_WEIGHT * off
    }

    fn next(&self, state: &[f64], action: u32, t: u32) -> Result<Vec<f64>, ExecError> {
        Ok(enact_worlds::step(
            &self.scenario,
            state,
            action,
            enact_worlds::step_seed(self.seed, u64::from(t)),
        )?)
    }
}

impl Controller for Approach {
    fn act(&mut self, state: &[f64], t: u32) -> Result<u32, ExecError> {
        while self
            .goals
            .get(self.stage)
            .is_some_and(|&g| self.geometry(state, g).0 <= CONTACT)
        {
            self.stage += 1;
        }
        let Some(&goal) = self.goals.get(self.stage) else {
            return Ok(self.idle);
        };
        let gap_now = self.geometry(state, goal).0;
        let mut best = (f64::INFINITY, self.idle);
        for first in 0..self.actions {
            let after = self.next(state, first, t)?;
            let gap_after = self.geometry(&after, goal).0;
            // Reaching the goal now beats reaching it later.
            let mut value = self.cost(&after, goal);
            if gap_after > CONTACT {
                for second in 0..self.actions {
                    let then = self.next(&after, second, t + 1)?;
                    value = value.min(self.cost(&then, goal) + LATER);
                }
            }
            // The verbs want the last stage before contact to be a closing-in: an action that
            // does not close in is a detour.
            if gap_after >= gap_now {
                value += STALL;
            }
            if value < best.0 {
                best = (value, first);
            }
        }
        Ok(best.1)
    }
}
