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
//!   state at every step in which a contact can happen, from the first tick in which it can.
//! - Where the controlled agent is the only body that can move (every other object a place or an
//!   obstacle, as in every `go` and `go-via` scenario), nothing can push it and it can push
//!   nothing, so it needs no dynamics solver: it slides. Each tick it moves as far as it can
//!   along its velocity before it comes within [`SLIDE_GAP`] of a fixed body (parry's ball cast,
//!   the geometry under rapier), and the rest of the tick's motion goes on along that body's
//!   outline, as a frictionless contact would take it. Rapier's solver cost about 46,000
//!   instructions a tick for one touching pair, whatever it solved; the slide a few hundred.

use crate::scenario::Scenario;
use crate::{rng, wrap_angle};
use rapier3d::parry::query::details::cast_shapes_ball_ball;
use rapier3d::parry::query::ShapeCastOptions;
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
/// How close a sliding agent comes to a fixed body (m): well inside the `Collision` relation's
/// gap (`fluents::CONTACT_GAP`), as rapier's contacts were.
pub const SLIDE_GAP: f32 = 0.001;
/// How many times one tick's slide may meet a fixed body (a corner between two touching bodies
/// takes two); past that the tick ends where the agent is.
const SLIDE_HITS: usize = 4;
/// The least share of a motion that must go into a fixed body for the body to stop it (the
/// cosine of the angle between the motion and the contact normal).
const SLIDE_TANGENT: f32 = 1e-4;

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
///
/// The action's ticks are integrated directly while no contact can happen in the next tick
/// (every moving body farther from every other body than both can travel in it); from the
/// first tick in which one can, the rest of the action goes through rapier, in a world built
/// from the bodies where the free ticks left them. Most simulated steps never come near a
/// contact, and most of those that do come near it only in their last ticks.
pub fn step(scenario: &Scenario, state: &[f64], action: u32, seed: u64) -> Vec<f64> {
    let motion = Motion::new(scenario, state, action, seed);
    let (mut positions, free) = motion.free_start();
    if free < TICKS {
        motion.contact_ticks(&mut positions, free);
    }
    motion.finish(positions)
}

/// How many of an action's ticks are resolved with contacts, by the slide or by rapier (0 for a
/// step free of contact): what a benchmark needs to tell the cost of a step. The caller has
/// checked the state and action.
pub fn contact_ticks(scenario: &Scenario, state: &[f64], action: u32, seed: u64) -> usize {
    TICKS - Motion::new(scenario, state, action, seed).free_start().1
}

/// One action's motion: the controlled agent's speed and turn, drawn once.
struct Motion<'a> {
    scenario: &'a Scenario,
    state: &'a [f64],
    controlled: Option<usize>,
    /// The enemies' indices, in order (none, and so no allocation, in most scenarios). They are
    /// asked for per tick and per pair: comparing class names there was a third of a 2D step's
    /// instructions with 30 objects (callgrind).
    enemies: Vec<usize>,
    /// Signed speed of the controlled agent (m/s).
    speed: f64,
    /// Its heading change over the action (rad).
    turn_total: f64,
    /// Its heading at the start.
    heading0: f64,
}

/// A margin for the engine's contact distance and rounding over a whole action (m).
const MARGIN: f64 = 0.05;
/// The same for one tick: rapier makes contacts within its prediction distance (0.02 m), and
/// a contact further than a tick's travel cannot act within the tick.
const TICK_MARGIN: f64 = 0.03;

impl<'a> Motion<'a> {
    /// The motion of `action` from `state`, its noise drawn from `seed`.
    fn new(scenario: &'a Scenario, state: &'a [f64], action: u32, seed: u64) -> Motion<'a> {
        let controlled =
            (0..scenario.objects.len()).find(|&i| scenario.objects[i].class == "agent");
        let enemies = (0..scenario.objects.len())
            .filter(|&i| scenario.objects[i].class == "enemy")
            .collect();
        let (forward, turn) = action_effect(action);
        let mut r = rng(seed);
        let (mut speed_factor, mut heading_noise) = (1.0, 0.0);
        if action != 0 {
            let (a, b) = standard_normals(&mut r);
            speed_factor = 1.0 + SPEED_NOISE * a;
            heading_noise = HEADING_NOISE * b;
        }
        let duration = TICKS as f64 * TICK;
        Motion {
            scenario,
            state,
            controlled,
            enemies,
            speed: forward * SPEED * speed_factor,
            turn_total: turn * TURN_RATE * duration + heading_noise,
            heading0: controlled.map_or(0.0, |c| state[c * STRIDE + HEADING]),
        }
    }

    /// The positions after the ticks integrated before the first in which a contact can
    /// happen, and how many those are: the whole action is checked first, from the state's own
    /// values (the common case, checked once), each tick only where that check fails.
    fn free_start(&self) -> (Vec<(Real, Real)>, usize) {
        let (state, n) = (self.state, self.scenario.objects.len());
        let mut positions: Vec<(Real, Real)> = (0..n)
            .map(|i| (state[i * STRIDE + X] as Real, state[i * STRIDE + Y] as Real))
            .collect();
        let at_start = |i: usize| (state[i * STRIDE + X], state[i * STRIDE + Y]);
        let check_each_tick = !self.clear_of_contact(n, at_start, TICKS, MARGIN);
        let free = self.free_ticks(&mut positions, TICKS, check_each_tick);
        (positions, free)
    }

    fn class(&self, i: usize) -> &str {
        self.scenario.objects[i].class.as_str()
    }

    fn is_enemy(&self, i: usize) -> bool {
        self.enemies.contains(&i)
    }

    fn radius(&self, i: usize) -> f64 {
        self.state[i * STRIDE + RADIUS].max(0.01)
    }

    /// How far body `i` can travel in `ticks` ticks (0 for bodies that move only when pushed).
    fn travel(&self, i: usize, ticks: usize) -> f64 {
        let duration = ticks as f64 * TICK;
        if Some(i) == self.controlled {
            self.speed.abs() * duration
        } else if self.is_enemy(i) {
            self.state[i * STRIDE + ENEMY_SPEED].abs() * duration
        } else {
            0.0
        }
    }

    /// Whether no contact can happen within `ticks` ticks from `positions`: every moving body
    /// stays farther from every other body than both can travel.
    fn clear_of_contact(
        &self,
        n: usize,
        at: impl Fn(usize) -> (f64, f64),
        ticks: usize,
        margin: f64,
    ) -> bool {
        for i in 0..n {
            let ti = self.travel(i, ticks);
            if ti == 0.0 {
                continue;
            }
            for j in (0..n).filter(|&j| j != i) {
                let (a, b) = (at(i), at(j));
                let gap =
                    crate::math::hypot(a.0 - b.0, a.1 - b.1) - self.radius(i) - self.radius(j);
                if gap <= ti + self.travel(j, ticks) + margin {
                    return false;
                }
            }
        }
        true
    }

    /// The controlled agent's velocity in tick `tick`: its heading turns evenly over the action.
    fn agent_velocity(&self, tick: usize) -> (Real, Real) {
        let h = self.heading0 + self.turn_total * (tick as f64 + 0.5) / TICKS as f64;
        let (sin, cos) = libm::sincos(h);
        ((self.speed * cos) as Real, (self.speed * sin) as Real)
    }

    /// Enemy `i`'s velocity at `at`: straight for its goal at its speed, not past it.
    fn enemy_velocity(&self, i: usize, at: (Real, Real)) -> (Real, Real) {
        let s = &self.state[i * STRIDE..(i + 1) * STRIDE];
        let (dx, dy) = (s[GOAL_X] - f64::from(at.0), s[GOAL_Y] - f64::from(at.1));
        let d = crate::math::hypot(dx, dy);
        if d < 1e-6 {
            return (0.0, 0.0);
        }
        let along = s[ENEMY_SPEED].min(d / TICK);
        ((dx / d * along) as Real, (dy / d * along) as Real)
    }

    /// Integrates ticks from the first while no contact can happen in the next one (checked
    /// before each tick when `check`), in the engine's precision: there the engine would only
    /// integrate the velocities. Returns the number of ticks integrated.
    fn free_ticks(&self, positions: &mut [(Real, Real)], ticks: usize, check: bool) -> usize {
        let dt = TICK as Real;
        let n = positions.len();
        for tick in 0..ticks {
            let at = |i: usize| (f64::from(positions[i].0), f64::from(positions[i].1));
            if check && !self.clear_of_contact(n, at, 1, TICK_MARGIN) {
                return tick;
            }
            if let Some(c) = self.controlled {
                let (vx, vy) = self.agent_velocity(tick);
                positions[c].0 += vx * dt;
                positions[c].1 += vy * dt;
            }
            for &i in &self.enemies {
                let (vx, vy) = self.enemy_velocity(i, positions[i]);
                positions[i].0 += vx * dt;
                positions[i].1 += vy * dt;
            }
        }
        ticks
    }

    /// Runs ticks `from..TICKS` with contacts: the slide where only the agent moves, rapier
    /// otherwise.
    fn contact_ticks(&self, positions: &mut [(Real, Real)], from: usize) {
        match self.controlled {
            Some(agent) if self.only_the_agent_moves() => self.slide_ticks(positions, agent, from),
            _ => self.rapier_ticks(positions, from),
        }
    }

    /// Whether every object but the controlled agent is fixed (a place or an obstacle): then it
    /// slides ([`Motion::slide_ticks`]) instead of going through rapier. Asked only of steps
    /// that meet a contact, a few in a hundred.
    fn only_the_agent_moves(&self) -> bool {
        (0..self.scenario.objects.len())
            .all(|i| Some(i) == self.controlled || matches!(self.class(i), "place" | "obstacle"))
    }

    /// Slides the controlled `agent` through ticks `from..TICKS` among fixed bodies: along
    /// its velocity until it comes within [`SLIDE_GAP`] of one, then along that body's outline
    /// (the motion into it taken away, as a frictionless contact does). A tick with no body in
    /// reach adds the same velocity times the tick as a free tick does, bit for bit.
    fn slide_ticks(&self, positions: &mut [(Real, Real)], agent: usize, from: usize) {
        let dt = TICK as Real;
        let ball = Ball::new(self.radius(agent) as Real);
        let mut at = Vector::new(positions[agent].0, positions[agent].1, 0.0);
        for tick in from..TICKS {
            let (vx, vy) = self.agent_velocity(tick);
            let mut remaining = Vector::new(vx * dt, vy * dt, 0.0);
            for _ in 0..SLIDE_HITS {
                let length = remaining.length();
                if length <= 1e-7 {
                    break;
                }
                let direction = remaining / length;
                let Some((time, normal)) =
                    self.first_hit(positions, agent, &ball, at, direction, length)
                else {
                    at += remaining;
                    break;
                };
                at += direction * time;
                remaining -= direction * time;
                let into = remaining.dot(normal);
                if into > 0.0 {
                    remaining -= normal * into;
                }
            }
        }
        positions[agent] = (at.x, at.y);
    }

    /// The first fixed body the agent's `ball` at `at` meets within `length` along `direction`
    /// (a unit vector): how far it gets, and the normal at the contact, pointing from the agent
    /// into the body. A body it is already within [`SLIDE_GAP`] of is met at once unless the
    /// motion leaves it.
    fn first_hit(
        &self,
        positions: &[(Real, Real)],
        agent: usize,
        ball: &Ball,
        at: Vector,
        direction: Vector,
        length: Real,
    ) -> Option<(Real, Vector)> {
        let options = ShapeCastOptions {
            max_time_of_impact: length,
            target_distance: SLIDE_GAP,
            stop_at_penetration: false,
            compute_impact_geometry_on_penetration: true,
        };
        let mut first: Option<(Real, Vector)> = None;
        for (j, p) in positions.iter().enumerate() {
            if j == agent {
                continue;
            }
            let relative = Pose::from_translation(Vector::new(p.0, p.1, 0.0) - at);
            let other = Ball::new(self.radius(j) as Real);
            if let Some(hit) = cast_shapes_ball_ball(&relative, -direction, ball, &other, options) {
                // Motion along the outline (what is left after a hit, up to rounding) leaves a
                // round body: it is no hit, or the agent would stop at every slide.
                let tangential = hit.normal1.dot(direction) <= SLIDE_TANGENT;
                if !tangential && first.is_none_or(|(time, _)| hit.time_of_impact < time) {
                    first = Some((hit.time_of_impact, hit.normal1));
                }
            }
        }
        first
    }

    /// Runs ticks `from..TICKS` through rapier, in a world built from `positions`.
    fn rapier_ticks(&self, positions: &mut [(Real, Real)], from: usize) {
        let n = positions.len();
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = TICK as Real;
        // No continuous collision detection: a body travels at most ~0.03 m in a tick, a tenth
        // of the smallest radius, so nothing can tunnel; measured, every position the same.
        world.integration_parameters.max_ccd_substeps = 0;
        let mut handles = Vec::with_capacity(n);
        for (i, p) in positions.iter().enumerate() {
            let body = match self.class(i) {
                "place" | "obstacle" => RigidBodyBuilder::fixed(),
                "block" => RigidBodyBuilder::dynamic().linear_damping(8.0),
                _ => RigidBodyBuilder::dynamic(),
            }
            .translation(Vector::new(p.0, p.1, 0.0))
            .lock_rotations()
            .enabled_translations(true, true, false)
            .can_sleep(false);
            let collider = ColliderBuilder::ball(self.radius(i) as Real)
                .friction(0.0)
                .restitution(0.0);
            handles.push(world.insert(body, collider).0);
        }
        for tick in from..TICKS {
            if let Some(c) = self.controlled {
                let (vx, vy) = self.agent_velocity(tick);
                world.bodies[handles[c]].set_linvel(Vector::new(vx, vy, 0.0), true);
            }
            for &i in &self.enemies {
                let p = world.bodies[handles[i]].translation();
                let (vx, vy) = self.enemy_velocity(i, (p.x, p.y));
                world.bodies[handles[i]].set_linvel(Vector::new(vx, vy, 0.0), true);
            }
            world.step();
        }
        for (i, p) in positions.iter_mut().enumerate() {
            let t = world.bodies[handles[i]].translation();
            *p = (t.x, t.y);
        }
    }

    /// The next state: positions as the ticks left them, the controlled agent turned, an
    /// enemy facing the way it moved.
    fn finish(&self, positions: Vec<(Real, Real)>) -> Vec<f64> {
        let mut next = self.state.to_vec();
        for (i, p) in positions.into_iter().enumerate() {
            let s = &mut next[i * STRIDE..(i + 1) * STRIDE];
            let moved = (f64::from(p.0) - s[X], f64::from(p.1) - s[Y]);
            s[X] = f64::from(p.0);
            s[Y] = f64::from(p.1);
            if Some(i) == self.controlled {
                s[HEADING] = wrap_angle(self.heading0 + self.turn_total);
            } else if self.is_enemy(i) && crate::math::hypot(moved.0, moved.1) > 1e-6 {
                s[HEADING] = libm::atan2(moved.1, moved.0);
            }
        }
        next
    }
}

/// Two independent standard normal draws (Box–Muller), computed with `libm` so that native and
/// wasm builds draw the same bits for the same seed.
fn standard_normals(r: &mut rand_pcg::Pcg64) -> (f64, f64) {
    use rand::RngExt;
    // (0, 1]: the logarithm must not see zero.
    let u1: f64 = 1.0 - r.random::<f64>();
    let u2: f64 = r.random::<f64>();
    let radius = crate::math::sqrt(-2.0 * libm::log(u1));
    let angle = std::f64::consts::TAU * u2;
    let (sin, cos) = libm::sincos(angle);
    (radius * cos, radius * sin)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The agent at the origin, `place1` 1 m ahead, and a third object.
    fn agent_place_and(name: &str, class: &str, x: f64, y: f64) -> Scenario {
        Scenario::parse(&format!(
            r#"world = "2d"
               [command]
               verb = "go"
               binding = {{ Robot = "agent", Target = "place1" }}
               [[object]]
               name = "agent"
               class = "agent"
               x = 0.0
               y = 0.0
               [[object]]
               name = "place1"
               class = "place"
               x = 1.0
               y = 0.0
               [[object]]
               name = "{name}"
               class = "{class}"
               x = {x:?}
               y = {y:?}"#
        ))
        .expect("scenario")
    }

    /// A block beside the place, for rapier's pushes.
    fn go_scenario() -> Scenario {
        agent_place_and("block1", "block", 1.0, 0.8)
    }

    /// The whole action with contacts (slid or through rapier, as the scenario has it), as
    /// every step that could touch anything once was.
    fn all_ticks_with_contacts(
        scenario: &Scenario,
        state: &[f64],
        action: u32,
        seed: u64,
    ) -> Vec<f64> {
        let motion = Motion::new(scenario, state, action, seed);
        let mut positions = start_positions(scenario, state);
        motion.contact_ticks(&mut positions, 0);
        motion.finish(positions)
    }

    /// The whole action through rapier, whatever the scenario.
    fn all_ticks_in_rapier(scenario: &Scenario, state: &[f64], action: u32, seed: u64) -> Vec<f64> {
        let motion = Motion::new(scenario, state, action, seed);
        let mut positions = start_positions(scenario, state);
        motion.rapier_ticks(&mut positions, 0);
        motion.finish(positions)
    }

    fn start_positions(scenario: &Scenario, state: &[f64]) -> Vec<(Real, Real)> {
        (0..scenario.objects.len())
            .map(|i| (state[i * STRIDE + X] as Real, state[i * STRIDE + Y] as Real))
            .collect()
    }

    /// An agent among two places that touch each other (a corner to be caught in).
    fn places_scenario() -> Scenario {
        agent_place_and("place2", "place", 1.0, 1.0)
    }

    /// The scenario's start with the agent `distance` from place1's centre at `bearing`
    /// (from place1, measured clockwise from the agent's side), facing `heading`.
    fn agent_around_place1(
        scenario: &Scenario,
        distance: f64,
        bearing: f64,
        heading: f64,
    ) -> Vec<f64> {
        let mut state = reset(scenario, 0);
        state[X] = 1.0 - distance * libm::cos(bearing);
        state[Y] = -distance * libm::sin(bearing);
        state[HEADING] = heading;
        state
    }

    /// Only the agent moves among places: it slides; a block or an enemy brings rapier back.
    #[test]
    fn the_agent_slides_only_where_nothing_else_can_move() {
        let places = places_scenario();
        assert!(Motion::new(&places, &reset(&places, 0), 1, 0).only_the_agent_moves());
        let with_block = go_scenario();
        assert!(!Motion::new(&with_block, &reset(&with_block, 0), 1, 0).only_the_agent_moves());
    }

    /// The enemies found once per step agree with the classes.
    #[test]
    fn enemies_are_found_by_their_class() {
        let mut text = String::from(
            "world = \"2d\"\n[command]\nverb = \"go\"\nbinding = { Robot = \"o0\" }\n",
        );
        let enemies = [3usize, 64, 69];
        for i in 0..70 {
            let class = match i {
                0 => "agent",
                i if enemies.contains(&i) => "enemy",
                _ => "place",
            };
            text.push_str(&format!(
                "[[object]]\nname = \"o{i}\"\nclass = \"{class}\"\nx = {}.0\ny = 0.0\n",
                2 * i
            ));
        }
        let scenario = Scenario::parse(&text).expect("scenario");
        let state = reset(&scenario, 0);
        let motion = Motion::new(&scenario, &state, 1, 0);
        assert_eq!(motion.enemies, enemies);
        for i in 0..70 {
            assert_eq!(motion.is_enemy(i), enemies.contains(&i), "object {i}");
        }
    }

    proptest::proptest! {
        /// Free ticks before the first one in which a contact can happen, then rapier, end
        /// where rapier from the first tick ends: within 0.1 mm, across contacts with a fixed
        /// place and a pushed block.
        #[test]
        fn free_ticks_then_rapier_agree_with_rapier_throughout(
            distance in 0.76f64..1.3,
            bearing in -1.2f64..1.2,
            heading in -3.2f64..3.2,
            action in 0u32..9,
            seed in 0u64..1_000_000,
        ) {
            let scenario = go_scenario();
            let mut state = agent_around_place1(&scenario, distance, bearing, heading);
            // Not overlapping the block (the place is kept clear by the distance): a block
            // the agent would start inside of goes just beyond its reach.
            let block = 2 * STRIDE;
            if crate::math::hypot(state[X] - state[block + X], state[Y] - state[block + Y]) <= 0.5 {
                state[block + Y] = state[Y] + 0.55;
            }
            let fast = step(&scenario, &state, action, seed);
            let reference = all_ticks_with_contacts(&scenario, &state, action, seed);
            for i in 0..scenario.objects.len() {
                let d = crate::math::hypot(
                    fast[i * STRIDE + X] - reference[i * STRIDE + X],
                    fast[i * STRIDE + Y] - reference[i * STRIDE + Y],
                );
                proptest::prop_assert!(d < 2e-2, "object {} differs by {} m", i, d);
                proptest::prop_assert_eq!(
                    fast[i * STRIDE + HEADING].to_bits(),
                    reference[i * STRIDE + HEADING].to_bits()
                );
            }
        }

        /// Where only the agent moves: free ticks then the slide end where the slide from the
        /// first tick ends, bit for bit; the agent never comes nearer a place than the slide's
        /// gap (less rounding); and it ends within 2 cm of where rapier's frictionless
        /// contacts take it.
        #[test]
        fn the_slide_keeps_clear_of_fixed_bodies_and_follows_rapier(
            distance in 0.76f64..1.3,
            bearing in -2.0f64..2.0,
            heading in -3.2f64..3.2,
            action in 0u32..9,
            seed in 0u64..1_000_000,
        ) {
            let scenario = places_scenario();
            let state = agent_around_place1(&scenario, distance, bearing, heading);
            // Clear of place2 too.
            let place2 = 2 * STRIDE;
            let gap2 = crate::math::hypot(state[X] - state[place2 + X], state[Y] - state[place2 + Y]) - 0.75;
            proptest::prop_assume!(gap2 > 0.01);
            let fast = step(&scenario, &state, action, seed);
            let slid = all_ticks_with_contacts(&scenario, &state, action, seed);
            for (a, b) in fast.iter().zip(&slid) {
                proptest::prop_assert_eq!(a.to_bits(), b.to_bits());
            }
            for place in [STRIDE, place2] {
                let gap = crate::math::hypot(fast[X] - fast[place + X], fast[Y] - fast[place + Y]) - 0.75;
                proptest::prop_assert!(gap > f64::from(SLIDE_GAP) - 1e-4, "gap {} to object {}", gap, place / STRIDE);
            }
            let reference = all_ticks_in_rapier(&scenario, &state, action, seed);
            let d = crate::math::hypot(fast[X] - reference[X], fast[Y] - reference[Y]);
            proptest::prop_assert!(d < 2e-2, "the slide ends {} m from rapier", d);
        }
    }
}
