//! The layout a recording opens with: the 3D scene and the event log on the left, the time
//! series in a grid on the right.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, Grid, Horizontal, SelectionPanel, Spatial3DView, TextLogView,
    TimeSeriesView, Vertical,
};

use super::scene::WORLD;

/// The views of every run, plus the sub-task and friction views when the run has them.
pub fn blueprint(has_sub_task: bool, has_friction: bool) -> Blueprint {
    let series = |title: &str, contents: &[&str]| {
        TimeSeriesView::new(title)
            .with_origin("/")
            .with_contents(contents.iter().map(|c| c.to_string()))
            .into()
    };
    let left = Vertical::new([
        Spatial3DView::new("arm")
            .with_origin(format!("/{WORLD}"))
            .into(),
        TextLogView::new("events").with_origin("/events").into(),
    ])
    .with_row_shares([3.0, 1.0]);
    let mut views = vec![
        series("position error e_p (m)", &["/errors/position"]),
        series(
            "orientation error e_v, e₀",
            &["/errors/orientation", "/errors/e0"],
        ),
        series("joint angles θ and limits (rad)", &["/joints/**"]),
        series("joint torques τ and limits (N·m)", &["/torque/**"]),
        series("filtered error ‖r‖ (rad/s)", &["/errors/filtered"]),
        series("adaptation ‖φ̂‖ and link masses (kg)", &["/adaptation/**"]),
        series("Lyapunov V and its increase", &["/lyapunov/**"]),
        series("σ_min(J) and self-motion", &["/jacobian/**"]),
    ];
    if has_friction {
        views.push(series(
            "plant-side friction torque (N·m)",
            &["/friction/**"],
        ));
    }
    if has_sub_task {
        views.push(series(
            "sub-task β and y_a",
            &["/subtask/beta", "/subtask/y_a"],
        ));
        views.push(series(
            "condition (46): ‖J_s(I − J⁺J)‖² vs δ̄",
            &["/subtask/condition_46"],
        ));
    }
    let right = Grid::new(views).with_grid_columns(2);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([2.0, 3.0]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
}
