//! The stochastic top-down world, after Wubble World 2D.
//!
//! - Agents and enemies are circles of radius 0.25 m with a heading; places and obstacles are
//!   fixed circles of radius 0.5 m; blocks are pushable circles of radius 0.25 m.
//! - Actions combine forward/back with left/right (never forward+back or left+right), plus
//!   `none`: nine in all. Forward and back move the controlled agent (the first object of class
//!   `agent`) at 1.5 m/s; left and right turn it at π rad/s. One action lasts 10 physics ticks of
//!   15 ms (0.15 s): 0.225 m and 27° at most.
//! - Noise, drawn from the seed the caller passes: the speed of a move is scaled by
//!   `1 + N(0, 0.1)` and the heading change of every action but `none` gets `N(0, 0.05 rad)`.
//! - The enemy moves straight for its goal at its speed (its known path), without noise.
//! - Contacts come from rapier3d with motion locked to the plane; the world is rebuilt from the
//!   state at every step.

use crate::scenario::Scenario;
use crate::{rng, wrap_angle};
use rapier3d::prelude::*;

/// The classes of the 2D world.
pub const CLASSES: &[&str] = &["agent", "enemy", "place", "obstacle", "block"];
/// The attribute layout: position (m), heading (rad), radius (m), and for the enemy its goal
/// and speed (m/s; zero for other objects).
pub const ATTRIBUTES: &[&str] = &["x", "y", "heading", "radius", "goal_x", "goal_y", "speed"];
/// The actions.
pub const ACTIONS: &[&str] = &[
    "none",
    "forward",
    "back",
    "left",
    "right",
    "forward-left",
    "forward-right",
    "back-left",
    "back-right",
];

/// Physics ticks per action.
pub const TICKS: usize = 10;
/// Length of one tick (s).
pub const TICK: f64 = 0.015;
/// Forward and backward speed (m/s).
pub const SPEED: f64 = 1.5;
/// Turning rate (rad/s).
pub const TURN_RATE: f64 = std::f64::consts::PI;
/// Standard deviation of the relative speed noise.
pub const SPEED_NOISE: f64 = 0.1;
/// Standard deviation of the heading noise per action (rad).
pub const HEADING_NOISE: f64 = 0.05;

const STRIDE: usize = 7;
const X: usize = 0;
const Y: usize = 1;
const HEADING: usize = 2;
const RADIUS: usize = 3;
const GOAL_X: usize = 4;
const GOAL_Y: usize = 5;
const ENEMY_SPEED: usize = 6;

fn default_radius(class: &str) -> f64 {
    match class {
        "place" | "obstacle" => 0.5,
        _ => 0.25,
    }
}

/// (forward: -1, 0, 1; turn: -1 right, 0, 1 left) of an action.
pub fn action_effect(action: u32) -> (f64, f64) {
    match action {
        1 => (1.0, 0.0),
        2 => (-1.0, 0.0),
        3 => (0.0, 1.0),
        4 => (0.0, -1.0),
        5 => (1.0, 1.0),
        6 => (1.0, -1.0),
        7 => (-1.0, 1.0),
        8 => (-1.0, -1.0),
        _ => (0.0, 0.0),
    }
}

/// The start state.
pub fn reset(scenario: &Scenario, seed: u64) -> Vec<f64> {
    let mut r = rng(seed);
    let mut state = Vec::with_capacity(scenario.objects.len() * STRIDE);
    for o in &scenario.objects {
        let get = |name: &str, r: &mut rand_pcg::Pcg64, default: f64| {
            o.attributes.get(name).map_or(default, |v| v.sample(r))
        };
        let x = get("x", &mut r, 0.0);
        let y = get("y", &mut r, 0.0);
        let heading = wrap_angle(get("heading", &mut r, 0.0));
        let radius = get("radius", &mut r, default_radius(&o.class));
        let (mut gx, mut gy, mut speed) = (
            get("goal_x", &mut r, 0.0),
            get("goal_y", &mut r, 0.0),
            get("speed", &mut r, 0.0),
        );
        if let Some(e) = scenario.enemy.as_ref().filter(|e| e.object == o.name) {
            (gx, gy, speed) = (e.goal[0], e.goal[1], e.speed);
        }
        state.extend_from_slice(&[x, y, heading, radius, gx, gy, speed]);
    }
    state
}

/// One action. The caller has checked the state's length and the action's range.
pub fn step(scenario: &Scenario, state: &[f64], action: u32, seed: u64) -> Vec<f64> {
    let mut next = state.to_vec();
    let n = scenario.objects.len();
    let class = |i: usize| scenario.objects[i].class.as_str();
    let controlled = (0..n).find(|&i| class(i) == "agent");

    // The noisy effect of the action on the controlled agent.
    let (forward, turn) = action_effect(action);
    let mut r = rng(seed);
    let (mut speed_factor, mut heading_noise) = (1.0, 0.0);
    if action != 0 {
        let (a, b) = standard_normals(&mut r);
        speed_factor = 1.0 + SPEED_NOISE * a;
        heading_noise = HEADING_NOISE * b;
    }
    let duration = TICKS as f64 * TICK;
    let turn_total = turn * TURN_RATE * duration + heading_noise;
    let speed = forward * SPEED * speed_factor;

    if let Some(next) = free_motion(scenario, state, controlled, speed, turn_total) {
        return next;
    }

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = TICK as Real;
    let mut handles = Vec::with_capacity(n);
    for i in 0..n {
        let s = &state[i * STRIDE..(i + 1) * STRIDE];
        let body = match class(i) {
            "place" | "obstacle" => RigidBodyBuilder::fixed(),
            "block" => RigidBodyBuilder::dynamic().linear_damping(8.0),
            _ => RigidBodyBuilder::dynamic(),
        }
        .translation(Vector::new(s[X] as Real, s[Y] as Real, 0.0))
        .lock_rotations()
        .enabled_translations(true, true, false)
        .can_sleep(false);
        let collider = ColliderBuilder::ball(s[RADIUS].max(0.01) as Real)
            .friction(0.0)
            .restitution(0.0);
        handles.push(world.insert(body, collider).0);
    }

    let heading0 = controlled.map_or(0.0, |c| state[c * STRIDE + HEADING]);
    for tick in 0..TICKS {
        if let Some(c) = controlled {
            let h = heading0 + turn_total * (tick as f64 + 0.5) / TICKS as f64;
            let v = Vector::new(
                (speed * libm::cos(h)) as Real,
                (speed * libm::sin(h)) as Real,
                0.0,
            );
            world.bodies[handles[c]].set_linvel(v, true);
        }
        for i in (0..n).filter(|&i| class(i) == "enemy") {
            let p = world.bodies[handles[i]].translation();
            let s = &state[i * STRIDE..(i + 1) * STRIDE];
            let (dx, dy) = (s[GOAL_X] - p.x as f64, s[GOAL_Y] - p.y as f64);
            let d = libm::hypot(dx, dy);
            let v = if d < 1e-6 {
                Vector::ZERO
            } else {
                let along = s[ENEMY_SPEED].min(d / TICK);
                Vector::new((dx / d * along) as Real, (dy / d * along) as Real, 0.0)
            };
            world.bodies[handles[i]].set_linvel(v, true);
        }
        world.step();
    }

    for i in 0..n {
        let p = world.bodies[handles[i]].translation();
        let s = &mut next[i * STRIDE..(i + 1) * STRIDE];
        let moved = (p.x as f64 - s[X], p.y as f64 - s[Y]);
        s[X] = p.x as f64;
        s[Y] = p.y as f64;
        if Some(i) == controlled {
            s[HEADING] = wrap_angle(heading0 + turn_total);
        } else if class(i) == "enemy" && libm::hypot(moved.0, moved.1) > 1e-6 {
            s[HEADING] = libm::atan2(moved.1, moved.0);
        }
    }
    next
}

/// The step when no contact can happen during it: every moving body (the controlled agent, the
/// enemy) stays farther from every other body than both can travel in the step, so the physics
/// engine would only integrate the velocities. That is done here directly, tick by tick in the
/// engine's precision, which is what makes planning fast (most simulated steps are free
/// motion); a step where a contact is possible goes through rapier. `None` when a contact is
/// possible.
fn free_motion(
    scenario: &Scenario,
    state: &[f64],
    controlled: Option<usize>,
    speed: f64,
    turn_total: f64,
) -> Option<Vec<f64>> {
    let n = scenario.objects.len();
    let class = |i: usize| scenario.objects[i].class.as_str();
    let duration = TICKS as f64 * TICK;
    let travel = |i: usize| -> f64 {
        if Some(i) == controlled {
            speed.abs() * duration
        } else if class(i) == "enemy" {
            state[i * STRIDE + ENEMY_SPEED].abs() * duration
        } else {
            0.0
        }
    };
    // A margin for the engine's contact distance and rounding.
    const MARGIN: f64 = 0.05;
    for i in 0..n {
        let ti = travel(i);
        if ti == 0.0 {
            continue;
        }
        for j in 0..n {
            if j == i {
                continue;
            }
            let (a, b) = (&state[i * STRIDE..], &state[j * STRIDE..]);
            let gap =
                libm::hypot(a[X] - b[X], a[Y] - b[Y]) - a[RADIUS].max(0.01) - b[RADIUS].max(0.01);
            if gap <= ti + travel(j) + MARGIN {
                return None;
            }
        }
    }
    let mut next = state.to_vec();
    let dt = TICK as Real;
    if let Some(c) = controlled {
        let heading0 = state[c * STRIDE + HEADING];
        let (mut x, mut y) = (state[c * STRIDE + X] as Real, state[c * STRIDE + Y] as Real);
        for tick in 0..TICKS {
            let h = heading0 + turn_total * (tick as f64 + 0.5) / TICKS as f64;
            x += (speed * libm::cos(h)) as Real * dt;
            y += (speed * libm::sin(h)) as Real * dt;
        }
        let s = &mut next[c * STRIDE..(c + 1) * STRIDE];
        s[X] = f64::from(x);
        s[Y] = f64::from(y);
        s[HEADING] = wrap_angle(heading0 + turn_total);
    }
    for i in (0..n).filter(|&i| class(i) == "enemy") {
        let s0 = &state[i * STRIDE..(i + 1) * STRIDE];
        let (mut x, mut y) = (s0[X] as Real, s0[Y] as Real);
        for _ in 0..TICKS {
            let (dx, dy) = (s0[GOAL_X] - f64::from(x), s0[GOAL_Y] - f64::from(y));
            let d = libm::hypot(dx, dy);
            if d >= 1e-6 {
                let along = s0[ENEMY_SPEED].min(d / TICK);
                x += (dx / d * along) as Real * dt;
                y += (dy / d * along) as Real * dt;
            }
        }
        let moved = (f64::from(x) - s0[X], f64::from(y) - s0[Y]);
        let s = &mut next[i * STRIDE..(i + 1) * STRIDE];
        s[X] = f64::from(x);
        s[Y] = f64::from(y);
        if libm::hypot(moved.0, moved.1) > 1e-6 {
            s[HEADING] = libm::atan2(moved.1, moved.0);
        }
    }
    Some(next)
}

/// Two independent standard normal draws (Box–Muller), computed with `libm` so that native and
/// wasm builds draw the same bits for the same seed.
fn standard_normals(r: &mut rand_pcg::Pcg64) -> (f64, f64) {
    use rand::RngExt;
    // (0, 1]: the logarithm must not see zero.
    let u1: f64 = 1.0 - r.random::<f64>();
    let u2: f64 = r.random::<f64>();
    let radius = libm::sqrt(-2.0 * libm::log(u1));
    let angle = std::f64::consts::TAU * u2;
    (radius * libm::cos(angle), radius * libm::sin(angle))
}
