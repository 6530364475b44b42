//! The verb machine as a Rerun graph. Rerun's graph edges carry no text, so each edge's label
//! is a small node of its own on the way from source to target.

use crate::rerun::{self, RecordingStream};
use crate::ViewerError;
use enact_vfsm::dot::MachineDescription;
use enact_vfsm::StateKind;

/// Where the machine is drawn.
pub const MACHINE: &str = "verb/machine";

/// A machine ready to draw, and to light its active states.
#[derive(Clone, Debug)]
pub struct MachineView {
    /// Node ids: the states (`s<id>`), then one node per edge (`e<n>`).
    ids: Vec<String>,
    labels: Vec<String>,
    /// The kind of each state node (`None` for edge-label nodes).
    kinds: Vec<Option<StateKind>>,
    edges: Vec<(String, String)>,
    /// A fixed left-to-right layout: states in layers by their depth from the starts, each
    /// edge's label between its ends (a force layout of a 50-state machine never settles).
    positions: Vec<[f32; 2]>,
    states: usize,
}

/// Horizontal and vertical spacing of the layout (graph-view units).
const LAYER: f32 = 260.0;
const ROW: f32 = 110.0;

/// Each state's layer: its breadth-first depth from the start states (unreachable states go
/// one layer past the deepest).
fn layers(d: &MachineDescription) -> Vec<usize> {
    let n = d.states.len();
    let mut depth = vec![usize::MAX; n];
    let mut queue = std::collections::VecDeque::new();
    for s in d.states.iter().filter(|s| s.kind == StateKind::Start) {
        depth[s.id as usize] = 0;
        queue.push_back(s.id as usize);
    }
    while let Some(at) = queue.pop_front() {
        for e in d.edges.iter().filter(|e| e.from as usize == at) {
            let to = e.to as usize;
            if to < n && depth[to] == usize::MAX {
                depth[to] = depth[at] + 1;
                queue.push_back(to);
            }
        }
    }
    let deepest = depth
        .iter()
        .filter(|&&x| x != usize::MAX)
        .max()
        .copied()
        .unwrap_or(0);
    depth
        .into_iter()
        .map(|x| if x == usize::MAX { deepest + 1 } else { x })
        .collect()
}

fn kind_name(kind: StateKind, entry: bool) -> &'static str {
    match kind {
        StateKind::Start => "start",
        StateKind::Stage if entry => "entry",
        StateKind::Stage => "stage",
        StateKind::Accepting => "accepting",
        StateKind::Violation => "violation",
    }
}

fn kind_color(kind: Option<StateKind>) -> rerun::Color {
    match kind {
        Some(StateKind::Start) => rerun::Color::from_rgb(150, 150, 150),
        Some(StateKind::Stage) => rerun::Color::from_rgb(70, 120, 220),
        Some(StateKind::Accepting) => rerun::Color::from_rgb(40, 170, 70),
        Some(StateKind::Violation) => rerun::Color::from_rgb(210, 50, 50),
        None => rerun::Color::from_unmultiplied_rgba(200, 200, 200, 120),
    }
}

/// The colour of an active state.
fn active_color() -> rerun::Color {
    rerun::Color::from_rgb(255, 200, 0)
}

impl MachineView {
    /// The graph of a machine.
    pub fn new(d: &MachineDescription) -> MachineView {
        let mut ids = Vec::new();
        let mut labels = Vec::new();
        let mut kinds = Vec::new();
        for s in &d.states {
            ids.push(format!("s{}", s.id));
            let distance = s.distance.map_or("∞".to_string(), |v| v.to_string());
            let track = if s.track > 0 {
                format!(" t{}", s.track)
            } else {
                String::new()
            };
            labels.push(format!(
                "s{} {}{track} Φ={distance}",
                s.id,
                kind_name(s.kind, s.entry)
            ));
            kinds.push(Some(s.kind));
        }
        let layer = layers(d);
        let mut in_layer = std::collections::HashMap::<usize, usize>::new();
        let mut positions: Vec<[f32; 2]> = layer
            .iter()
            .map(|&l| {
                let row = in_layer.entry(l).or_default();
                *row += 1;
                [l as f32 * LAYER, (*row - 1) as f32 * ROW]
            })
            .collect();
        // Edges between the same pair of states (or loops on one) fan out.
        let mut between = std::collections::HashMap::<(u32, u32), usize>::new();
        let mut edges = Vec::new();
        for (n, e) in d.edges.iter().enumerate() {
            let (a, b) = (
                positions.get(e.from as usize).copied().unwrap_or_default(),
                positions.get(e.to as usize).copied().unwrap_or_default(),
            );
            let k = between.entry((e.from, e.to)).or_default();
            let fan = *k as f32 * 28.0;
            *k += 1;
            let at = if e.from == e.to {
                [a[0], a[1] - 55.0 - fan]
            } else {
                [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0 - 20.0 - fan]
            };
            let id = format!("e{n}");
            ids.push(id.clone());
            labels.push(if e.label.is_empty() {
                "∅".to_string()
            } else {
                e.label.join(" & ")
            });
            kinds.push(None);
            edges.push((format!("s{}", e.from), id.clone()));
            edges.push((id, format!("s{}", e.to)));
            positions.push(at);
        }
        MachineView {
            ids,
            labels,
            kinds,
            edges,
            positions,
            states: d.states.len(),
        }
    }

    /// The ids of the start states.
    pub fn starts(&self) -> Vec<u32> {
        self.kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == Some(StateKind::Start))
            .map(|(i, _)| i as u32)
            .collect()
    }

    /// The number of states (not counting edge-label nodes).
    pub fn state_count(&self) -> usize {
        self.states
    }

    /// Logs the whole graph at the current time.
    pub fn log(&self, stream: &RecordingStream) -> Result<(), ViewerError> {
        stream.log(
            MACHINE,
            &rerun::GraphNodes::new(self.ids.iter().map(String::as_str))
                .with_labels(self.labels.iter().map(String::as_str))
                .with_positions(self.positions.iter().copied())
                .with_colors(self.kinds.iter().map(|k| kind_color(*k)))
                .with_radii(
                    self.kinds
                        .iter()
                        .map(|k| if k.is_some() { 12.0 } else { 3.0 }),
                ),
        )?;
        stream.log(
            MACHINE,
            &rerun::GraphEdges::new(self.edges.iter().map(|(a, b)| (a.as_str(), b.as_str())))
                .with_directed_edges(),
        )?;
        Ok(())
    }

    /// Lights the active states at the current time (the other columns stay as logged).
    pub fn log_active(&self, stream: &RecordingStream, active: &[u32]) -> Result<(), ViewerError> {
        let lit = |i: usize| i < self.states && active.contains(&(i as u32));
        stream.log(
            MACHINE,
            &rerun::GraphNodes::update_fields()
                .with_colors((0..self.ids.len()).map(|i| {
                    if lit(i) {
                        active_color()
                    } else {
                        kind_color(self.kinds[i])
                    }
                }))
                .with_radii((0..self.ids.len()).map(|i| {
                    if lit(i) {
                        18.0
                    } else if self.kinds[i].is_some() {
                        12.0
                    } else {
                        3.0
                    }
                })),
        )?;
        Ok(())
    }
}
