//! Spatial relations between objects, computed from their attributes (object-oriented MDP).
//!
//! For every *subject* (an object of class `agent`, `enemy` or `robot`) and every other object
//! `b` (walls excepted for the bearing and distance relations):
//!
//! | fluent | holds when |
//! |---|---|
//! | `Collision(a,b)` (2D), `Contact(a,b)` (3D) | the gap between their outlines in the plane is at most [`CONTACT_GAP`] |
//! | `InFrontOf(a,b)` | `b`'s bearing from `a`, relative to `a`'s heading, is within ±π/4 (not while in contact) |
//! | `LeftOf(a,b)` | that bearing is in (π/4, 3π/4] (not while in contact) |
//! | `RightOf(a,b)` | that bearing is in [−3π/4, −π/4) (not while in contact) |
//! | `Behind(a,b)` | otherwise (not while in contact) |
//! | `DistanceDecreased(a,b)` | the centres came closer by more than [`DISTANCE_EPSILON`] since the previous state |
//! | `DistanceIncreased(a,b)` | they moved apart by more than [`DISTANCE_EPSILON`] |
//! | `DistanceConstant(a,b)` | neither (change fluents are not reported at the first step) |
//!
//! In the 3D world also: `Holding(r,o)` when robot `r` holds block `o`; `Carrying(r,o)` when it
//! holds it and moved more than [`MOVE_EPSILON`] since the previous state; `At(o,l)` when robot
//! or free block `o` has its centre over location `l`'s footprint.
//!
//! Outlines: circles in 2D; in 3D robots and blocks are circles of their larger half extent,
//! walls are their rotated rectangles.

use crate::Vocabulary;
use std::f64::consts::{FRAC_PI_4, PI};

/// Largest gap between outlines that counts as contact (m).
pub const CONTACT_GAP: f64 = 0.05;
/// Smallest change of centre distance that counts as closer or farther (m per step).
pub const DISTANCE_EPSILON: f64 = 0.02;
/// Smallest displacement that counts as moving (m per step).
pub const MOVE_EPSILON: f64 = 0.01;

/// A ground fluent: a predicate over object indices.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GroundFluent {
    /// The predicate.
    pub predicate: &'static str,
    /// Object indices.
    pub args: Vec<u32>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Relation {
    Contact,
    InFrontOf,
    LeftOf,
    RightOf,
    Behind,
    Decreased,
    Increased,
    Constant,
    Holding,
    Carrying,
    At,
}

/// The bearing and distance-change relations, declared for every subject and object.
const PLACEMENT: [Relation; 7] = [
    Relation::InFrontOf,
    Relation::LeftOf,
    Relation::RightOf,
    Relation::Behind,
    Relation::Decreased,
    Relation::Increased,
    Relation::Constant,
];

/// The extractor for one world vocabulary: its declared fluents and how to compute them.
#[derive(Clone, Debug)]
pub struct Extractor {
    three_d: bool,
    stride: usize,
    classes: Vec<String>,
    /// Per object: of class `wall` / `location` (tested per fluent, so kept as flags).
    is_wall: Vec<bool>,
    is_location: Vec<bool>,
    at: [usize; 8],
    declared: Vec<(Relation, usize, usize)>,
    fluents: Vec<GroundFluent>,
}

// Attribute slots: x, y, heading, radius/half_x, half_y, held_by, z, half_z.
const AX: usize = 0;
const AY: usize = 1;
const AH: usize = 2;
const AR: usize = 3;
const AHY: usize = 4;
const AHELD: usize = 5;

fn is_subject(class: &str) -> bool {
    matches!(class, "agent" | "enemy" | "robot")
}

/// What the relations of one (subject, object) pair share, each computed at its first use.
struct PairValues {
    a: usize,
    b: usize,
    /// The centres' distance in the current state: the gap and the distance change both need
    /// it (a third of a 2D extraction's square roots had been this one computed twice).
    distance: Option<f64>,
    gap: Option<f64>,
    band: Option<Relation>,
    change: Option<Relation>,
}

impl PairValues {
    fn new(a: usize, b: usize) -> Self {
        PairValues {
            a,
            b,
            distance: None,
            gap: None,
            band: None,
            change: None,
        }
    }

    /// The distance between the centres in `current`.
    fn distance(&mut self, x: &Extractor, current: &[f64]) -> f64 {
        *self
            .distance
            .get_or_insert_with(|| x.centre_distance(current, self.a, self.b))
    }

    /// The gap between the outlines in `current`.
    fn gap(&mut self, x: &Extractor, current: &[f64]) -> f64 {
        if let Some(gap) = self.gap {
            return gap;
        }
        let (a, b) = (self.a, self.b);
        let gap = if x.is_wall[b] {
            x.wall_gap(current, a, b)
        } else {
            self.distance(x, current) - x.radius(current, a) - x.radius(current, b)
        };
        self.gap = Some(gap);
        gap
    }

    fn band(&mut self, x: &Extractor, s: &[f64]) -> Relation {
        *self.band.get_or_insert_with(|| x.band(s, self.a, self.b))
    }

    /// Closer, farther or the same since `previous`.
    fn change(&mut self, x: &Extractor, previous: &[f64], current: &[f64]) -> Relation {
        if let Some(change) = self.change {
            return change;
        }
        let (a, b) = (self.a, self.b);
        let moved = self.distance(x, current) - x.centre_distance(previous, a, b);
        let change = if moved < -DISTANCE_EPSILON {
            Relation::Decreased
        } else if moved > DISTANCE_EPSILON {
            Relation::Increased
        } else {
            Relation::Constant
        };
        self.change = Some(change);
        change
    }
}

impl Extractor {
    /// Declares the fluents of a world from its vocabulary. The 3D world is recognised by its
    /// `z` attribute. Fails if an attribute the relations need is missing.
    pub fn new(vocabulary: &Vocabulary) -> Result<Extractor, String> {
        let need = |name: &str| {
            vocabulary
                .attribute(name)
                .ok_or_else(|| format!("the world has no `{name}` attribute"))
        };
        let three_d = vocabulary.attribute("z").is_some();
        let at = if three_d {
            [
                need("x")?,
                need("y")?,
                need("heading")?,
                need("half_x")?,
                need("half_y")?,
                need("held_by")?,
                need("z")?,
                need("half_z")?,
            ]
        } else {
            let r = need("radius")?;
            [
                need("x")?,
                need("y")?,
                need("heading")?,
                r,
                r,
                usize::MAX,
                usize::MAX,
                usize::MAX,
            ]
        };
        let classes: Vec<String> = vocabulary.objects.iter().map(|(_, c)| c.clone()).collect();
        let n = classes.len();
        let mut declared = Vec::new();
        for a in (0..n).filter(|&a| is_subject(&classes[a])) {
            for b in (0..n).filter(|&b| b != a && classes[b] != "location") {
                declared.push((Relation::Contact, a, b));
                if classes[b] == "wall" {
                    continue;
                }
                for r in PLACEMENT {
                    declared.push((r, a, b));
                }
            }
            if three_d {
                for b in (0..n).filter(|&b| classes[b] == "location") {
                    for r in PLACEMENT {
                        declared.push((r, a, b));
                    }
                }
                for b in (0..n).filter(|&b| classes[b] == "block") {
                    declared.push((Relation::Holding, a, b));
                    declared.push((Relation::Carrying, a, b));
                }
            }
        }
        if three_d {
            for o in (0..n).filter(|&o| matches!(classes[o].as_str(), "robot" | "block")) {
                for l in (0..n).filter(|&l| classes[l] == "location") {
                    declared.push((Relation::At, o, l));
                }
            }
        }
        let fluents = declared
            .iter()
            .map(|&(r, a, b)| GroundFluent {
                predicate: match r {
                    Relation::Contact if three_d => "Contact",
                    Relation::Contact => "Collision",
                    Relation::InFrontOf => "InFrontOf",
                    Relation::LeftOf => "LeftOf",
                    Relation::RightOf => "RightOf",
                    Relation::Behind => "Behind",
                    Relation::Decreased => "DistanceDecreased",
                    Relation::Increased => "DistanceIncreased",
                    Relation::Constant => "DistanceConstant",
                    Relation::Holding => "Holding",
                    Relation::Carrying => "Carrying",
                    Relation::At => "At",
                },
                args: vec![a as u32, b as u32],
            })
            .collect();
        Ok(Extractor {
            three_d,
            stride: vocabulary.attributes.len(),
            is_wall: classes.iter().map(|c| c == "wall").collect(),
            is_location: classes.iter().map(|c| c == "location").collect(),
            classes,
            at,
            declared,
            fluents,
        })
    }

    /// The declared fluents; [`extract`](Self::extract) answers with indices into this list.
    pub fn fluents(&self) -> &[GroundFluent] {
        &self.fluents
    }

    fn get(&self, state: &[f64], o: usize, slot: usize) -> f64 {
        state[o * self.stride + self.at[slot]]
    }

    fn centre_distance(&self, s: &[f64], a: usize, b: usize) -> f64 {
        crate::math::hypot(
            self.get(s, b, AX) - self.get(s, a, AX),
            self.get(s, b, AY) - self.get(s, a, AY),
        )
    }

    fn radius(&self, s: &[f64], o: usize) -> f64 {
        self.get(s, o, AR).max(self.get(s, o, AHY))
    }

    /// Where `a`'s centre is in `b`'s frame: along and across `b`'s heading, from `b`'s centre.
    fn in_frame_of(&self, s: &[f64], a: usize, b: usize) -> (f64, f64) {
        let (dx, dy) = (
            self.get(s, a, AX) - self.get(s, b, AX),
            self.get(s, a, AY) - self.get(s, b, AY),
        );
        let (sin, cos) = libm::sincos(self.get(s, b, AH));
        (dx * cos + dy * sin, -dx * sin + dy * cos)
    }

    /// The gap between the outline of subject `a` and wall `b` in the plane: the distance from
    /// a's centre to the rotated rectangle, minus a's radius.
    fn wall_gap(&self, s: &[f64], a: usize, b: usize) -> f64 {
        let (lx, ly) = self.in_frame_of(s, a, b);
        let ox = (lx.abs() - self.get(s, b, AR)).max(0.0);
        let oy = (ly.abs() - self.get(s, b, AHY)).max(0.0);
        crate::math::hypot(ox, oy) - self.radius(s, a)
    }

    fn held_by(&self, s: &[f64], o: usize) -> f64 {
        if self.three_d {
            self.get(s, o, AHELD)
        } else {
            0.0
        }
    }

    /// The indices of the fluents true in `current`, given the previous state (`None` at the
    /// first step, when change fluents are not reported). Fails on a state of the wrong length.
    pub fn extract(&self, previous: Option<&[f64]>, current: &[f64]) -> Result<Vec<u32>, String> {
        let expected = self.classes.len() * self.stride;
        for s in std::iter::once(current).chain(previous) {
            if s.len() != expected {
                return Err(format!(
                    "a state of {} values; the world has {expected}",
                    s.len()
                ));
            }
        }
        let mut out = Vec::new();
        // The declared fluents come grouped by pair (contact, then the placements), and the
        // relations of one pair share a gap, a bearing band and a distance change: each is
        // computed once per pair, by the same expressions, so the answers are the same bits.
        let mut pair = PairValues::new(usize::MAX, usize::MAX);
        for (i, &(r, a, b)) in self.declared.iter().enumerate() {
            if (pair.a, pair.b) != (a, b) {
                pair = PairValues::new(a, b);
            }
            let holds = match r {
                Relation::Contact => pair.gap(self, current) <= CONTACT_GAP,
                Relation::InFrontOf | Relation::LeftOf | Relation::RightOf | Relation::Behind => {
                    let contact = !self.is_location[b] && pair.gap(self, current) <= CONTACT_GAP;
                    !contact && pair.band(self, current) == r
                }
                Relation::Decreased | Relation::Increased | Relation::Constant => match previous {
                    None => false,
                    Some(p) => pair.change(self, p, current) == r,
                },
                Relation::Holding => self.held_by(current, b) == (a + 1) as f64,
                Relation::Carrying => {
                    self.held_by(current, b) == (a + 1) as f64
                        && previous.is_some_and(|p| {
                            crate::math::hypot(
                                self.get(current, a, AX) - self.get(p, a, AX),
                                self.get(current, a, AY) - self.get(p, a, AY),
                            ) > MOVE_EPSILON
                        })
                }
                Relation::At => {
                    self.held_by(current, a) == 0.0 && {
                        let (lx, ly) = self.in_frame_of(current, a, b);
                        lx.abs() <= self.get(current, b, AR)
                            && ly.abs() <= self.get(current, b, AHY)
                    }
                }
            };
            if holds {
                out.push(i as u32);
            }
        }
        Ok(out)
    }

    fn band(&self, s: &[f64], a: usize, b: usize) -> Relation {
        let bearing = libm::atan2(
            self.get(s, b, AY) - self.get(s, a, AY),
            self.get(s, b, AX) - self.get(s, a, AX),
        );
        let rel = crate::wrap_angle(bearing - self.get(s, a, AH));
        if rel.abs() <= FRAC_PI_4 {
            Relation::InFrontOf
        } else if rel > 0.0 && rel <= 3.0 * PI / 4.0 {
            Relation::LeftOf
        } else if (-3.0 * PI / 4.0..0.0).contains(&rel) {
            Relation::RightOf
        } else {
            Relation::Behind
        }
    }

    /// Renders fluent `i` over object names.
    pub fn render(&self, i: u32, vocabulary: &Vocabulary) -> String {
        self.fluents
            .get(i as usize)
            .map_or(format!("#{i}"), |f| render(f, vocabulary))
    }
}

/// A ground fluent over object names: `InFrontOf(robot,block2)`.
pub fn render(fluent: &GroundFluent, vocabulary: &Vocabulary) -> String {
    let args: Vec<&str> = fluent
        .args
        .iter()
        .map(|&o| {
            vocabulary
                .objects
                .get(o as usize)
                .map_or("?", |(n, _)| n.as_str())
        })
        .collect();
    format!("{}({})", fluent.predicate, args.join(","))
}
