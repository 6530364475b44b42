//! Scenario files: a start configuration of one world and a verb command.
//!
//! ```toml
//! world = "2d"                      # "2d" (stochastic) or "3d" (deterministic)
//! description = "a place ahead-left, 2.5 m away"
//!
//! [command]
//! verb = "go"
//! binding = { Robot = "agent", Target = "place1" }
//!
//! [[object]]
//! name = "agent"
//! class = "agent"
//! x = 0.0
//! y = 0.0
//! heading = 0.0                     # radians, counter-clockwise from +x
//!
//! [[object]]
//! name = "place1"
//! class = "place"
//! x = [1.5, 2.5]                    # a range: sampled uniformly from the reset seed
//! y = 1.0
//!
//! [enemy]                           # intercept: the enemy's known path
//! object = "enemy"
//! goal = [3.0, 0.0]
//! speed = 0.6                       # m/s
//! ```
//!
//! Units are metres, radians and seconds. Attributes an object does not give take its class's
//! default (see [`crate::world2d`] and [`crate::world3d`]).

use crate::error::WorldError;
use rand::RngExt;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Which world a scenario is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum WorldKind {
    /// The stochastic top-down world (after Wubble World 2D).
    #[serde(rename = "2d")]
    TwoD,
    /// The deterministic 3D world (after the paper's Gazebo world).
    #[serde(rename = "3d")]
    ThreeD,
}

/// An attribute value: exact, or a range sampled uniformly from the seed.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// An exact value.
    Exact(f64),
    /// `[low, high]`.
    Range([f64; 2]),
}

impl Value {
    /// The value for a run with this random stream.
    pub fn sample(&self, rng: &mut impl rand::Rng) -> f64 {
        match *self {
            Value::Exact(v) => v,
            Value::Range([lo, hi]) if hi > lo => rng.random_range(lo..hi),
            Value::Range([lo, _]) => lo,
        }
    }
}

/// One object of a scenario. (Unknown attribute names are refused by [`Scenario::parse`],
/// which knows the world's layout; serde's `deny_unknown_fields` does not combine with
/// `flatten`.)
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct ObjectSpec {
    /// Unique name.
    pub name: String,
    /// Class (`agent`, `enemy`, `place`, `obstacle`, `block` in 2D; `robot`, `block`,
    /// `location`, `wall` in 3D).
    pub class: String,
    /// Attributes by name (`x`, `y`, `heading`, `radius`, `z`, `half_x`, ...).
    #[serde(flatten)]
    pub attributes: BTreeMap<String, Value>,
}

/// The verb the teacher asks for, with its binding of roles to objects.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Command {
    /// The verb's name.
    pub verb: String,
    /// Role name to object name.
    pub binding: BTreeMap<String, String>,
}

impl Command {
    /// The binding as `Role=object` pairs, roles in name order.
    pub fn binding_pairs(&self) -> Vec<String> {
        self.binding
            .iter()
            .map(|(r, o)| format!("{r}={o}"))
            .collect()
    }
}

/// The scripted enemy's known path: straight to `goal` at `speed`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnemySpec {
    /// The enemy object.
    pub object: String,
    /// Where it heads.
    pub goal: [f64; 2],
    /// How fast (m/s).
    pub speed: f64,
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The world.
    pub world: WorldKind,
    /// What the layout is, for people.
    #[serde(default)]
    pub description: String,
    /// The verb command.
    pub command: Command,
    /// The objects.
    #[serde(rename = "object")]
    pub objects: Vec<ObjectSpec>,
    /// The enemy's path, for `intercept`.
    #[serde(default)]
    pub enemy: Option<EnemySpec>,
}

/// The most objects a scenario may have: every step relates every pair of them.
pub const MAX_OBJECTS: usize = 256;

/// How far from the origin a position may be (m).
pub const WORLD_EXTENT: f64 = 1000.0;

/// The values an attribute may take, and how to say so.
struct Allowed {
    holds: fn(f64) -> bool,
    text: &'static str,
}

impl Allowed {
    fn holds(&self, x: f64) -> bool {
        (self.holds)(x)
    }
}

/// What a scenario may give an attribute (any finite number unless said otherwise), or, for
/// `held_by`, nothing: the world sets it when a block is picked up.
fn allowed(attribute: &str) -> Allowed {
    match attribute {
        "x" | "y" | "z" | "goal_x" | "goal_y" => Allowed {
            holds: |x| x.is_finite() && x.abs() <= WORLD_EXTENT,
            text: "a finite number of metres within 1000 of the origin",
        },
        "radius" | "half_x" | "half_y" | "half_z" => Allowed {
            holds: |x| x.is_finite() && x > 0.0 && x <= 100.0,
            text: "more than 0 and at most 100 metres",
        },
        "speed" => Allowed {
            holds: |x| x.is_finite() && (0.0..=100.0).contains(&x),
            text: "from 0 to 100 metres per second",
        },
        "held_by" => Allowed {
            holds: |_| false,
            text: "left out: the world sets it when a block is picked up",
        },
        _ => Allowed {
            holds: f64::is_finite,
            text: "a finite number",
        },
    }
}

impl Scenario {
    /// Parses and checks a scenario. Every error carries the line and column of what it is
    /// about (the value out of range, the object, the binding).
    pub fn parse(text: &str) -> Result<Scenario, WorldError> {
        let scenario: Scenario =
            toml::from_str(text).map_err(|e| WorldError::Scenario(e.to_string()))?;
        scenario.check().map_err(|(at, message)| {
            WorldError::Scenario(match at.locate(text) {
                Some((line, column)) => format!("line {line}, column {column}: {message}"),
                None => message,
            })
        })?;
        Ok(scenario)
    }

    fn check(&self) -> Result<(), (At<'_>, String)> {
        if self.objects.is_empty() {
            return Err((At::Root, "a scenario needs at least one object".into()));
        }
        for (i, o) in self.objects.iter().enumerate() {
            let bad = |key: Option<&'static str>, m: String| Err((At::Object(i, key), m));
            if self.objects[..i].iter().any(|p| p.name == o.name) {
                return bad(Some("name"), format!("two objects are called `{}`", o.name));
            }
            let classes = crate::classes(self.world);
            if !classes.contains(&o.class.as_str()) {
                return bad(
                    Some("class"),
                    format!(
                        "object `{}` has class `{}`; the {} world knows {}",
                        o.name,
                        o.class,
                        crate::world_name(self.world),
                        classes.join(", ")
                    ),
                );
            }
            let attrs = crate::attributes(self.world);
            if let Some(a) = o.attributes.keys().find(|a| !attrs.contains(&a.as_str())) {
                return Err((
                    At::Attribute(i, a),
                    format!(
                        "object `{}` has attribute `{a}`; the {} world's attributes are {}",
                        o.name,
                        crate::world_name(self.world),
                        attrs.join(", ")
                    ),
                ));
            }
            for (a, v) in &o.attributes {
                let bad = |m: String| Err((At::Attribute(i, a), m));
                let (lo, hi) = match v {
                    Value::Exact(x) => (*x, *x),
                    Value::Range([lo, hi]) => (*lo, *hi),
                };
                let allowed = allowed(a);
                for x in [lo, hi] {
                    if !allowed.holds(x) {
                        return bad(format!(
                            "object `{}`: {a} = {x} is out of range; {a} must be {}",
                            o.name, allowed.text
                        ));
                    }
                }
                if lo > hi {
                    return bad(format!(
                        "object `{}`: range {a} = [{lo}, {hi}] is empty",
                        o.name
                    ));
                }
            }
        }
        let bad = |at: At<'static>, m: String| Err((at, m));
        if self.objects.len() > MAX_OBJECTS {
            return bad(
                At::Object(MAX_OBJECTS, None),
                format!(
                    "{} objects are more than a scenario may have ({MAX_OBJECTS})",
                    self.objects.len()
                ),
            );
        }
        // The object the world's actions move: the first of the world's controlled class.
        let controlled_class = match self.world {
            WorldKind::TwoD => "agent",
            WorldKind::ThreeD => "robot",
        };
        let controlled = self.objects.iter().find(|o| o.class == controlled_class);
        if controlled.is_none() {
            return bad(At::Root, format!(
                "no object of class `{controlled_class}`: the {} world's actions move the first one, \
                 and this scenario has none",
                crate::world_name(self.world)
            ));
        }
        for (role, object) in &self.command.binding {
            if self.index_of(object).is_none() {
                return Err((
                    At::Binding(role),
                    format!("the command binds {role} to `{object}`, which is not an object"),
                ));
            }
            if let Some((other, _)) = self
                .command
                .binding
                .iter()
                .find(|(r, o)| *r < role && *o == object)
            {
                return Err((
                    At::Binding(role),
                    format!(
                        "the command binds both {other} and {role} to `{object}`; each role \
                         needs an object of its own"
                    ),
                ));
            }
        }
        if let (Some(robot), Some(agent)) = (self.command.binding.get("Robot"), controlled) {
            if *robot != agent.name {
                return Err((
                    At::Binding("Robot"),
                    format!(
                        "the command binds Robot to `{robot}`, but the agent the actions move is \
                     `{}` (the first object of class `{controlled_class}`)",
                        agent.name
                    ),
                ));
            }
        }
        if let Some(e) = &self.enemy {
            match self.index_of(&e.object) {
                None => {
                    return bad(
                        At::Enemy("object"),
                        format!("the enemy `{}` is not an object", e.object),
                    )
                }
                Some(i) if self.objects[i].class != "enemy" => {
                    return bad(
                        At::Enemy("object"),
                        format!("the enemy `{}` is not of class `enemy`", e.object),
                    )
                }
                _ => {}
            }
            if !(0.0..=100.0).contains(&e.speed) {
                return bad(At::Enemy("speed"), format!(
                    "the enemy's speed {} is out of range; it must be from 0 to 100 metres per second",
                    e.speed
                ));
            }
            if e.goal
                .iter()
                .any(|g| !g.is_finite() || g.abs() > WORLD_EXTENT)
            {
                return bad(At::Enemy("goal"), format!(
                    "the enemy's goal {:?} is out of range; it must be finite, within 1000 m of the origin",
                    e.goal
                ));
            }
        }
        Ok(())
    }

    /// The index of an object by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }
}

/// What a scenario error is about, to find its line and column in the file.
#[derive(Clone, Copy, Debug)]
enum At<'a> {
    /// The file as a whole.
    Root,
    /// The `i`th `[[object]]` table, or one of its keys.
    Object(usize, Option<&'static str>),
    /// An attribute of the `i`th object.
    Attribute(usize, &'a str),
    /// A role of the command's binding.
    Binding(&'a str),
    /// A key of the `[enemy]` table.
    Enemy(&'static str),
}

impl At<'_> {
    /// The line and column (from 1) where what the error is about starts in `text`.
    fn locate(&self, text: &str) -> Option<(usize, usize)> {
        use crate::toml_at::{locate, Key};
        match *self {
            At::Root => None,
            At::Object(i, key) => {
                let mut path = vec![Key::Name("object"), Key::Index(i)];
                path.extend(key.map(Key::Name));
                locate(text, &path)
            }
            At::Attribute(i, a) => {
                locate(text, &[Key::Name("object"), Key::Index(i), Key::Name(a)])
            }
            At::Binding(role) => locate(
                text,
                &[Key::Name("command"), Key::Name("binding"), Key::Name(role)],
            ),
            At::Enemy(key) => locate(text, &[Key::Name("enemy"), Key::Name(key)]),
        }
    }
}
