//! The layout a recording opens with.

use crate::rerun::blueprint::{
    components::PanelState, Blueprint, BlueprintPanel, ContainerLike, GraphView, Horizontal,
    SelectionPanel, Spatial2DView, Spatial3DView, StateTimelineView, Tabs, TextDocumentView,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};

/// What a recording holds, which decides its layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// One execution (`enact execute`): the world, the machine, the fluents, the planner.
    Execution {
        /// Whether the world is drawn in 3D.
        three_d: bool,
    },
    /// A teaching run: the execution views plus the episodes' labels and machine size.
    Teaching {
        /// Whether the world is drawn in 3D.
        three_d: bool,
    },
    /// An experiment: the learning curves and each trajectory's results.
    Experiment,
}

fn world_view(three_d: bool) -> ContainerLike {
    if three_d {
        Spatial3DView::new("World").with_origin("/world").into()
    } else {
        Spatial2DView::new("World").with_origin("/world").into()
    }
}

fn execution_views(three_d: bool) -> Vec<ContainerLike> {
    vec![
        Vertical::new([
            world_view(three_d),
            TimeSeriesView::new("Planner")
                .with_origin("/planner")
                .into(),
        ])
        .with_row_shares([3.0, 1.0])
        .into(),
        Vertical::new([
            GraphView::new("Verb machine")
                .with_origin("/verb/machine")
                .into(),
            StateTimelineView::new("Verb stages and relations")
                .with_contents(["/verb/active", "/verb/outcome", "/verb/relations/**"])
                .into(),
        ])
        .with_row_shares([3.0, 2.0])
        .into(),
        Vertical::new([
            TextDocumentView::new("Relations the verb reads")
                .with_origin("/fluents/verb")
                .into(),
            TextDocumentView::new("True fluents")
                .with_origin("/fluents/world")
                .into(),
            TimeSeriesView::new("Φ")
                .with_origin("/verb/heuristic")
                .into(),
            TextLogView::new("Actions")
                .with_origin("/planner/action")
                .into(),
        ])
        .into(),
    ]
}

impl Layout {
    /// The blueprint of this layout.
    pub fn blueprint(self) -> Blueprint {
        let (root, timeline): (ContainerLike, &str) = match self {
            Layout::Execution { three_d } => (
                Horizontal::new(execution_views(three_d))
                    .with_column_shares([2.0, 2.0, 1.0])
                    .into(),
                crate::STEP,
            ),
            Layout::Teaching { three_d } => (
                Tabs::new([
                    Horizontal::new(execution_views(three_d))
                        .with_column_shares([2.0, 2.0, 1.0])
                        .with_name("Executions")
                        .into(),
                    Horizontal::new([
                        Vertical::new([
                            TimeSeriesView::new("Machine states")
                                .with_origin("/teaching/machine_states")
                                .into(),
                            TimeSeriesView::new("Success")
                                .with_origin("/teaching/success")
                                .into(),
                        ])
                        .into(),
                        Vertical::new([
                            StateTimelineView::new("Labels")
                                .with_contents(["/teaching/label"])
                                .into(),
                            TextLogView::new("Episodes")
                                .with_origin("/teaching/log")
                                .into(),
                        ])
                        .into(),
                    ])
                    .with_name("Teaching")
                    .into(),
                ])
                .into(),
                crate::EPISODE,
            ),
            Layout::Experiment => (
                Horizontal::new([
                    TimeSeriesView::new("Success rate")
                        .with_origin("/curves/success")
                        .into(),
                    TimeSeriesView::new("Planning time (ms)")
                        .with_origin("/curves/planning_ms")
                        .into(),
                    TimeSeriesView::new("Trajectories")
                        .with_origin("/experiment")
                        .into(),
                ])
                .into(),
                crate::EPISODE,
            ),
        };
        // The side panels start collapsed: the views need the room on a laptop screen.
        Blueprint::new(root)
            .with_auto_views(false)
            .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
            .with_time_panel(TimePanel::new().with_timeline(timeline))
    }
}
