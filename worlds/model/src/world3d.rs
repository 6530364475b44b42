//! The deterministic 3D world, after the paper's Gazebo world.
//!
//! - A mobile robot (a 0.4 m cube by default) on a ground plane under gravity; blocks (0.2 m
//!   cubes) it can pick up, carry and put down; locations (flat goal regions, 0.8 m square by
//!   default, no collision); walls (fixed boxes).
//! - Actions: `forward` (0.5 m: 20 ticks of 15 ms at 5/3 m/s), `turn-left` and `turn-right`
//!   (π/4 each),
//!   `pick-up` (the nearest block within 0.25 m of the robot's side and within ±π/4 of its
//!   heading), `put-down` (the carried block is set on the ground just in front), `stop`.
//! - A carried block rides on top of the robot. Contacts (blocks pushed, walls in the way) come
//!   from rapier3d, rebuilt from the state each step: the same state and action give the same
//!   next state, bit for bit.

use crate::scenario::Scenario;
use crate::{rng, wrap_angle};
use rapier3d::prelude::*;
use std::f64::consts::FRAC_PI_4;

/// The classes of the 3D world.
pub const CLASSES: &[&str] = &["robot", "block", "location", "wall"];
/// The attribute layout: position (m, `z` up), heading (rad), half extents (m), and the
/// 1-based index of the object holding this one (0 when free).
pub const ATTRIBUTES: &[&str] = &[
    "x", "y", "z", "heading", "half_x", "half_y", "half_z", "held_by",
];
/// The actions.
pub const ACTIONS: &[&str] = &[
    "forward",
    "turn-left",
    "turn-right",
    "pick-up",
    "put-down",
    "stop",
];

/// Physics ticks per action. Coarse actions (0.5 m, π/4) keep the shipped `go` scenarios
/// within about 8 actions, which A* with the VFSM heuristic can search within its expansion cap.
pub const TICKS: usize = 20;
/// Length of one tick (s).
pub const TICK: f64 = 0.015;
/// Forward speed (m/s): 0.5 m per action.
pub const SPEED: f64 = 0.5 / (TICKS as f64 * TICK);
/// Turn per turning action (rad).
pub const TURN: f64 = FRAC_PI_4;
/// How far from the robot's side a block can be picked up (m).
pub const REACH: f64 = 0.25;

const STRIDE: usize = 8;
const X: usize = 0;
const Y: usize = 1;
const Z: usize = 2;
const HEADING: usize = 3;
const HX: usize = 4;
const HY: usize = 5;
const HZ: usize = 6;
const HELD_BY: usize = 7;

fn default_half(class: &str) -> [f64; 3] {
    match class {
        "robot" => [0.2, 0.2, 0.2],
        "block" => [0.1, 0.1, 0.1],
        "location" => [0.4, 0.4, 0.0],
        _ => [0.5, 0.05, 0.3],
    }
}

/// The start state.
pub fn reset(scenario: &Scenario, seed: u64) -> Vec<f64> {
    let mut r = rng(seed);
    let mut state = Vec::with_capacity(scenario.objects.len() * STRIDE);
    for o in &scenario.objects {
        let mut get =
            |name: &str, default: f64| o.attributes.get(name).map_or(default, |v| v.sample(&mut r));
        let half = default_half(&o.class);
        let x = get("x", 0.0);
        let y = get("y", 0.0);
        let hx = get("half_x", half[0]);
        let hy = get("half_y", half[1]);
        let hz = get("half_z", half[2]);
        // Objects rest on the ground unless placed higher.
        let z = get("z", hz);
        let heading = wrap_angle(get("heading", 0.0));
        state.extend_from_slice(&[x, y, z, heading, hx, hy, hz, 0.0]);
    }
    state
}

fn attr(state: &[f64], i: usize, a: usize) -> f64 {
    state[i * STRIDE + a]
}

/// Distance in the plane from the robot's side to a block's side, treating both as circles
/// through their corners' inscribed radius (the larger half extent).
fn side_gap(state: &[f64], a: usize, b: usize) -> f64 {
    let (dx, dy) = (
        attr(state, b, X) - attr(state, a, X),
        attr(state, b, Y) - attr(state, a, Y),
    );
    let ra = attr(state, a, HX).max(attr(state, a, HY));
    let rb = attr(state, b, HX).max(attr(state, b, HY));
    crate::math::hypot(dx, dy) - ra - rb
}

/// One action. The caller has checked the state's length and the action's range.
pub fn step(scenario: &Scenario, state: &[f64], action: u32) -> Vec<f64> {
    let mut next = state.to_vec();
    let n = scenario.objects.len();
    let class = |i: usize| scenario.objects[i].class.as_str();
    let Some(robot) = (0..n).find(|&i| class(i) == "robot") else {
        return next;
    };
    let holder = (robot + 1) as f64;
    let carried = (0..n).find(|&i| class(i) == "block" && attr(state, i, HELD_BY) == holder);
    let heading = attr(state, robot, HEADING);

    match ACTIONS.get(action as usize).copied() {
        Some("pick-up") if carried.is_none() => {
            let reachable = (0..n)
                .filter(|&i| class(i) == "block" && attr(state, i, HELD_BY) == 0.0)
                .filter(|&i| side_gap(state, robot, i) <= REACH)
                .filter(|&i| {
                    let bearing = libm::atan2(
                        attr(state, i, Y) - attr(state, robot, Y),
                        attr(state, i, X) - attr(state, robot, X),
                    );
                    wrap_angle(bearing - heading).abs() <= FRAC_PI_4
                })
                .min_by(|&a, &b| side_gap(state, robot, a).total_cmp(&side_gap(state, robot, b)));
            if let Some(b) = reachable {
                next[b * STRIDE + HELD_BY] = holder;
                ride(&mut next, robot, b);
            }
            return next;
        }
        Some("put-down") => {
            if let Some(b) = carried {
                let reach = attr(state, robot, HX) + attr(state, b, HX) + 0.05;
                let s = &mut next[b * STRIDE..(b + 1) * STRIDE];
                s[X] = attr(state, robot, X) + reach * libm::cos(heading);
                s[Y] = attr(state, robot, Y) + reach * libm::sin(heading);
                s[Z] = s[HZ];
                s[HELD_BY] = 0.0;
            }
            return next;
        }
        Some("pick-up") | Some("stop") => return next,
        _ => {}
    }
    let (speed, turn_rate) = match action {
        0 => (SPEED, 0.0),
        1 => (0.0, TURN / (TICKS as f64 * TICK)),
        _ => (0.0, -TURN / (TICKS as f64 * TICK)),
    };

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = TICK as Real;
    world.insert(
        RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)),
        ColliderBuilder::cuboid(100.0, 100.0, 0.05).friction(0.8),
    );
    let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
    for i in 0..n {
        let s = &state[i * STRIDE..(i + 1) * STRIDE];
        let body = match class(i) {
            "location" => continue,
            "block" if s[HELD_BY] != 0.0 => continue,
            "wall" => RigidBodyBuilder::fixed(),
            "robot" => RigidBodyBuilder::dynamic().enabled_rotations(false, false, true),
            _ => RigidBodyBuilder::dynamic(),
        }
        .translation(Vector::new(s[X] as Real, s[Y] as Real, s[Z] as Real))
        .rotation(Vector::new(0.0, 0.0, s[HEADING] as Real))
        .can_sleep(false);
        let collider =
            ColliderBuilder::cuboid(s[HX] as Real, s[HY] as Real, s[HZ].max(0.01) as Real)
                .friction(if class(i) == "robot" { 0.0 } else { 0.6 })
                .restitution(0.0);
        handles[i] = Some(world.insert(body, collider).0);
    }
    let Some(robot_body) = handles[robot] else {
        return next;
    };
    for _ in 0..TICKS {
        let b = &mut world.bodies[robot_body];
        let h = yaw(b.rotation());
        let vz = b.linvel().z;
        b.set_linvel(
            Vector::new(
                (speed * libm::cos(h)) as Real,
                (speed * libm::sin(h)) as Real,
                vz,
            ),
            true,
        );
        b.set_angvel(Vector::new(0.0, 0.0, turn_rate as Real), true);
        world.step();
    }
    for i in 0..n {
        if let Some(h) = handles[i] {
            let b = &world.bodies[h];
            let p = b.translation();
            let s = &mut next[i * STRIDE..(i + 1) * STRIDE];
            s[X] = p.x as f64;
            s[Y] = p.y as f64;
            s[Z] = p.z as f64;
            s[HEADING] = wrap_angle(yaw(b.rotation()));
        }
    }
    // Turning actions end on the exact multiple of π/4 they aim for, so headings stay on the
    // grid the planner searches (the physics integrates the turn in f32).
    if turn_rate != 0.0 {
        let aimed = wrap_angle(heading + turn_rate.signum() * TURN);
        next[robot * STRIDE + HEADING] = aimed;
    }
    if let Some(b) = carried {
        ride(&mut next, robot, b);
    }
    next
}

/// Puts a carried block on top of its robot.
fn ride(state: &mut [f64], robot: usize, block: usize) {
    let (x, y, z, h, hz) = (
        attr(state, robot, X),
        attr(state, robot, Y),
        attr(state, robot, Z),
        attr(state, robot, HEADING),
        attr(state, robot, HZ),
    );
    let bz = attr(state, block, HZ);
    let s = &mut state[block * STRIDE..(block + 1) * STRIDE];
    s[X] = x;
    s[Y] = y;
    s[Z] = z + hz + bz;
    s[HEADING] = h;
}

/// The heading (rotation about `z`) of a body.
fn yaw(rotation: &Rotation) -> f64 {
    let forward = *rotation * Vector::X;
    libm::atan2(forward.y as f64, forward.x as f64)
}
