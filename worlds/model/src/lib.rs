//! # enact-worlds: the worlds of the experiments
//!
//! Two worlds, after Section VI of the paper (see `shared/spec/experiments.md`):
//!
//! - [`world2d`]: the stochastic top-down world (after Wubble World 2D). Agents are circles with
//!   a heading, places and obstacles are fixed circles, blocks can be pushed, and a scripted
//!   enemy heads for a goal. Actions take effect with noise drawn from the caller's seed.
//! - [`world3d`]: the deterministic 3D world (after the paper's Gazebo world): a mobile robot on
//!   a ground plane, blocks it picks up, carries and puts down, goal regions and walls.
//!
//! Both simulate contacts with rapier3d (the 2D world with motion locked to the plane), rebuilt
//! from the state at every step, so [`step`] is a pure function of (scenario, state, action,
//! seed): a planner can simulate from any state it holds, and two instances agree bit for bit
//! (rapier's `enhanced-determinism` makes that hold across platforms, native and wasm alike).
//! [`fluents`] computes the spatial relations. The crate does no I/O.

pub mod error;
pub mod fluents;
pub mod math;
pub mod scenario;
pub mod toml_at;
pub mod world2d;
pub mod world3d;

pub use error::WorldError;
pub use scenario::{Scenario, WorldKind};

/// What is fixed about a scenario's world for a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Vocabulary {
    /// `(name, class)` of each object, in state order.
    pub objects: Vec<(String, String)>,
    /// Attribute names; a state has `objects × attributes` values, object-major.
    pub attributes: Vec<String>,
    /// Action names; an action is its index here.
    pub actions: Vec<String>,
}

impl Vocabulary {
    /// The index of an attribute by name.
    pub fn attribute(&self, name: &str) -> Option<usize> {
        self.attributes.iter().position(|a| a == name)
    }

    /// The action that waits (`none` in 2D, `stop` in 3D; the first action otherwise).
    pub fn idle_action(&self) -> u32 {
        self.actions
            .iter()
            .position(|a| a == "none" || a == "stop")
            .unwrap_or(0) as u32
    }
}

/// The world's name for people.
pub fn world_name(kind: WorldKind) -> &'static str {
    match kind {
        WorldKind::TwoD => "2d",
        WorldKind::ThreeD => "3d",
    }
}

/// The object classes a world knows.
pub fn classes(kind: WorldKind) -> &'static [&'static str] {
    match kind {
        WorldKind::TwoD => world2d::CLASSES,
        WorldKind::ThreeD => world3d::CLASSES,
    }
}

/// The attribute layout of a world's states.
pub fn attributes(kind: WorldKind) -> &'static [&'static str] {
    match kind {
        WorldKind::TwoD => world2d::ATTRIBUTES,
        WorldKind::ThreeD => world3d::ATTRIBUTES,
    }
}

/// The actions of a world.
pub fn actions(kind: WorldKind) -> &'static [&'static str] {
    match kind {
        WorldKind::TwoD => world2d::ACTIONS,
        WorldKind::ThreeD => world3d::ACTIONS,
    }
}

/// The vocabulary of a scenario.
pub fn vocabulary(scenario: &Scenario) -> Vocabulary {
    Vocabulary {
        objects: scenario
            .objects
            .iter()
            .map(|o| (o.name.clone(), o.class.clone()))
            .collect(),
        attributes: attributes(scenario.world)
            .iter()
            .map(|s| s.to_string())
            .collect(),
        actions: actions(scenario.world)
            .iter()
            .map(|s| s.to_string())
            .collect(),
    }
}

/// The start state of a scenario; ranges are sampled from `seed`.
pub fn reset(scenario: &Scenario, seed: u64) -> Vec<f64> {
    match scenario.world {
        WorldKind::TwoD => world2d::reset(scenario, seed),
        WorldKind::ThreeD => world3d::reset(scenario, seed),
    }
}

/// The state after `action` in `state`. Pure: the same inputs give the same bits.
pub fn step(
    scenario: &Scenario,
    state: &[f64],
    action: u32,
    seed: u64,
) -> Result<Vec<f64>, WorldError> {
    let (attrs, acts) = (
        attributes(scenario.world).len(),
        actions(scenario.world).len(),
    );
    if state.len() != scenario.objects.len() * attrs {
        return Err(WorldError::State(format!(
            "{} values for {} objects of {} attributes",
            state.len(),
            scenario.objects.len(),
            attrs
        )));
    }
    // A fold, not a search, for the common case: it has no early exit, so it vectorises (a
    // search tested one value at a time, a tenth of a 2D step with 30 objects).
    if !state.iter().fold(true, |finite, v| finite & v.is_finite()) {
        let i = state.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(WorldError::State(format!("value {i} is not finite")));
    }
    if action as usize >= acts {
        return Err(WorldError::Action {
            action,
            count: acts,
        });
    }
    Ok(match scenario.world {
        WorldKind::TwoD => world2d::step(scenario, state, action, seed),
        WorldKind::ThreeD => world3d::step(scenario, state, action),
    })
}

/// Wraps an angle into (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = a % two_pi;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    } else if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

/// A deterministic random stream for one seed.
pub(crate) fn rng(seed: u64) -> rand_pcg::Pcg64 {
    use rand::SeedableRng;
    rand_pcg::Pcg64::seed_from_u64(seed)
}

/// The seed of step `step` (0-based) of a run with seed `run`: runs replay exactly, and steps
/// of one run draw independent noise.
pub fn step_seed(run: u64, step: u64) -> u64 {
    // SplitMix64 of the pair.
    let mut z = run ^ step.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
