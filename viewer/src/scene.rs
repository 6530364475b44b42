//! The world view: objects as shapes, headings, trails, the enemy's goal and the plan.

use crate::rerun::{self, EntityPath, RecordingStream};
use crate::ViewerError;
use enact_worlds::{Scenario, Vocabulary, WorldKind};

/// One scenario's drawing state: what the objects are and where the movers have been.
pub struct Scene {
    scenario: Scenario,
    vocabulary: Vocabulary,
    /// The object bound to the verb's first role (the one the plan moves).
    robot: Option<usize>,
    /// Positions each mover has visited in this execution.
    trails: Vec<Vec<[f32; 3]>>,
    attribute: Attributes,
}

/// Where each drawn attribute sits in an object's slice of the state.
struct Attributes {
    stride: usize,
    x: usize,
    y: usize,
    z: Option<usize>,
    heading: usize,
    /// 3D: half extents and `held_by`; 2D: the radius.
    half: Option<[usize; 3]>,
    held_by: Option<usize>,
    radius: Option<usize>,
    goal: Option<[usize; 2]>,
}

fn color(class: &str) -> rerun::Color {
    let [r, g, b, a] = match class {
        "robot" | "agent" => [40, 110, 230, 255],
        "enemy" => [220, 50, 50, 255],
        "block" => [230, 160, 30, 255],
        "place" | "location" => [60, 180, 90, 110],
        "obstacle" | "wall" => [120, 120, 120, 200],
        _ => [180, 180, 180, 255],
    };
    rerun::Color::from_unmultiplied_rgba(r, g, b, a)
}

fn moves(class: &str) -> bool {
    matches!(class, "robot" | "agent" | "enemy")
}

fn object_path(kind: &str, name: &str) -> EntityPath {
    EntityPath::from(vec!["world".into(), kind.into(), name.into()])
}

impl Scene {
    /// The scene of a scenario; `robot` names the object whose plan is drawn (the object bound
    /// to the verb's first role).
    pub fn new(scenario: &Scenario, robot: Option<&str>) -> Scene {
        let vocabulary = enact_worlds::vocabulary(scenario);
        let at = |name: &str| vocabulary.attribute(name);
        let attribute = Attributes {
            stride: vocabulary.attributes.len(),
            x: at("x").unwrap_or(0),
            y: at("y").unwrap_or(1),
            z: at("z"),
            heading: at("heading").unwrap_or(2),
            half: match (at("half_x"), at("half_y"), at("half_z")) {
                (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                _ => None,
            },
            held_by: at("held_by"),
            radius: at("radius"),
            goal: match (at("goal_x"), at("goal_y")) {
                (Some(a), Some(b)) => Some([a, b]),
                _ => None,
            },
        };
        let robot = robot.and_then(|r| vocabulary.objects.iter().position(|(n, _)| n == r));
        let trails = vec![Vec::new(); vocabulary.objects.len()];
        Scene {
            scenario: scenario.clone(),
            vocabulary,
            robot,
            trails,
            attribute,
        }
    }

    /// The scene of an execution's scenario, its robot taken from the execution's binding
    /// (`Role=object,...`, the verb's first role first).
    pub fn for_binding(scenario: &Scenario, binding: &str) -> Scene {
        let robot = binding
            .split(',')
            .next()
            .and_then(|p| p.split_once('='))
            .map(|(_, o)| o.trim());
        Scene::new(scenario, robot)
    }

    /// Whether the world is drawn in 3D.
    pub fn is_3d(&self) -> bool {
        self.scenario.world == WorldKind::ThreeD
    }

    /// Forgets the movers' trails (a new execution starts).
    pub fn clear_trails(&mut self) {
        for t in &mut self.trails {
            t.clear();
        }
    }

    fn position(&self, state: &[f64], i: usize) -> [f32; 3] {
        let a = &self.attribute;
        let base = i * a.stride;
        let get = |k: usize| state.get(base + k).copied().unwrap_or(0.0) as f32;
        [get(a.x), get(a.y), a.z.map_or(0.0, get)]
    }

    fn value(&self, state: &[f64], i: usize, k: usize) -> f64 {
        state
            .get(i * self.attribute.stride + k)
            .copied()
            .unwrap_or(0.0)
    }

    /// Logs every object at the current time, and extends the movers' trails.
    pub fn log_world(
        &mut self,
        stream: &RecordingStream,
        state: &[f64],
    ) -> Result<(), ViewerError> {
        for (i, (name, class)) in self.vocabulary.objects.iter().enumerate() {
            let p = self.position(state, i);
            let heading = self.value(state, i, self.attribute.heading) as f32;
            let mut label = name.clone();
            if let Some(k) = self.attribute.held_by {
                let holder = self.value(state, i, k) as usize;
                if holder > 0 {
                    let by = self
                        .vocabulary
                        .objects
                        .get(holder - 1)
                        .map_or("?", |(n, _)| n.as_str());
                    label = format!("{name} (carried by {by})");
                }
            }
            let path = object_path("objects", name);
            if let Some([hx, hy, hz]) = self.attribute.half {
                let half = [
                    self.value(state, i, hx) as f32,
                    self.value(state, i, hy) as f32,
                    // Goal regions are flat; give them a sliver so they show.
                    (self.value(state, i, hz) as f32).max(0.005),
                ];
                stream.log(
                    path,
                    &rerun::Boxes3D::from_centers_and_half_sizes([p], [half])
                        .with_rotation_axis_angles([rerun::RotationAxisAngle::new(
                            [0.0, 0.0, 1.0],
                            rerun::Angle::from_radians(heading),
                        )])
                        .with_colors([color(class)])
                        .with_labels([label])
                        .with_fill_mode(if matches!(class.as_str(), "location") {
                            rerun::FillMode::MajorWireframe
                        } else {
                            rerun::FillMode::Solid
                        }),
                )?;
            } else {
                let radius = self
                    .attribute
                    .radius
                    .map_or(0.25, |k| self.value(state, i, k)) as f32;
                stream.log(
                    path,
                    &rerun::Points2D::new([[p[0], p[1]]])
                        .with_radii([radius])
                        .with_colors([color(class)])
                        .with_labels([label]),
                )?;
                if class == "enemy" {
                    if let Some([gx, gy]) = self.attribute.goal {
                        let goal = [
                            self.value(state, i, gx) as f32,
                            self.value(state, i, gy) as f32,
                        ];
                        stream.log(
                            EntityPath::from(vec![
                                "world".into(),
                                "objects".into(),
                                name.as_str().into(),
                                "goal".into(),
                            ]),
                            &rerun::LineStrips2D::new([vec![[p[0], p[1]], goal]])
                                .with_colors([color("enemy")])
                                .with_labels([format!("{name}'s goal")]),
                        )?;
                    }
                }
            }
            if moves(class) {
                let reach = 0.4_f32;
                let v = [heading.cos() * reach, heading.sin() * reach];
                let three_d = self.is_3d();
                let trail = &mut self.trails[i];
                trail.push(p);
                if three_d {
                    stream.log(
                        object_path("headings", name),
                        &rerun::Arrows3D::from_vectors([[v[0], v[1], 0.0]])
                            .with_origins([p])
                            .with_colors([color(class)]),
                    )?;
                    stream.log(
                        object_path("trails", name),
                        &rerun::LineStrips3D::new([trail.clone()]).with_colors([color(class)]),
                    )?;
                } else {
                    stream.log(
                        object_path("headings", name),
                        &rerun::Arrows2D::from_vectors([v])
                            .with_origins([[p[0], p[1]]])
                            .with_colors([color(class)]),
                    )?;
                    let flat: Vec<[f32; 2]> = trail.iter().map(|q| [q[0], q[1]]).collect();
                    stream.log(
                        object_path("trails", name),
                        &rerun::LineStrips2D::new([flat]).with_colors([color(class)]),
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Logs the path the robot would take following `intended` from `state` (decided at step
    /// `step`, 0-based), simulating the world with the noise the real steps would draw.
    pub fn log_plan(
        &self,
        stream: &RecordingStream,
        state: &[f64],
        intended: &[String],
        seed: u64,
        step: u32,
    ) -> Result<(), ViewerError> {
        let Some(robot) = self.robot else {
            return Ok(());
        };
        let mut path = vec![self.position(state, robot)];
        let mut at = state.to_vec();
        for (i, name) in intended.iter().enumerate() {
            let Some(action) = self.vocabulary.actions.iter().position(|a| a == name) else {
                break;
            };
            let t = u64::from(step) + i as u64;
            at = enact_worlds::step(
                &self.scenario,
                &at,
                action as u32,
                enact_worlds::step_seed(seed, t),
            )?;
            path.push(self.position(&at, robot));
        }
        let plan = rerun::Color::from_rgb(250, 210, 0);
        if self.is_3d() {
            stream.log(
                "world/plan",
                &rerun::LineStrips3D::new([path])
                    .with_colors([plan])
                    .with_radii([0.02]),
            )?;
        } else {
            let flat: Vec<[f32; 2]> = path.iter().map(|q| [q[0], q[1]]).collect();
            stream.log(
                "world/plan",
                &rerun::LineStrips2D::new([flat])
                    .with_colors([plan])
                    .with_radii([0.03]),
            )?;
        }
        Ok(())
    }
}
