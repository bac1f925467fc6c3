//! Comparing runs: each run's key series (decimated), overlaid per metric in one `.rrd`
//! (`compare/<metric>/<run>`).

use std::path::Path;

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{Blueprint, BlueprintPanel, Grid, SelectionPanel, TimeSeriesView};
use rerun::{RecordingStreamBuilder, Scalars, SeriesLines, TimeColumn};

use super::series::TIMELINE;
use crate::sim::{Observer, TickSample};

/// The compared metrics: entity name, title.
pub const METRICS: [(&str, &str); 6] = [
    ("ep_norm", "‖e_p‖ (m)"),
    ("ev_norm", "‖e_v‖"),
    ("beta", "sub-task β"),
    ("self_motion", "self-motion ‖(I − J⁺J)θ̇‖ (rad/s)"),
    ("friction", "‖plant friction torque‖ (N·m)"),
    ("torque", "‖τ‖ (N·m)"),
];

/// One run's series at about 100 Hz.
#[derive(Debug, Clone, Default)]
pub struct RunSeries {
    pub name: String,
    /// The group the run is shown under in the comparison (its controller, in a matrix over
    /// controllers).
    pub group: Option<String>,
    pub time: Vec<f64>,
    /// Per metric of [`METRICS`], one value per time (NaN where a run has no such signal).
    pub values: [Vec<f64>; 6],
}

/// An [`Observer`] that keeps every `every`-th tick of the compared signals.
pub struct SeriesCollector {
    every: usize,
    tick: usize,
    pub series: RunSeries,
}

impl SeriesCollector {
    pub fn new(name: &str, group: Option<String>, every: usize) -> Self {
        Self {
            every: every.max(1),
            tick: 0,
            series: RunSeries {
                name: name.to_string(),
                group,
                ..RunSeries::default()
            },
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl Observer for SeriesCollector {
    fn tick(&mut self, s: &TickSample<'_>) {
        let due = self.tick.is_multiple_of(self.every);
        self.tick += 1;
        if !due {
            return;
        }
        let v = &mut self.series.values;
        self.series.time.push(s.time);
        v[0].push(s.output.errors.e_p.norm());
        v[1].push(s.output.errors.e_v.norm());
        v[2].push(s.output.sub_task.as_ref().map_or(f64::NAN, |t| t.beta));
        v[3].push(s.output.self_motion.norm());
        v[4].push(norm(s.friction_torque));
        v[5].push(norm(s.applied_torque));
    }
}

/// Writes the overlay recording: `compare/<metric>/<run>` for every run with the metric, and a
/// blueprint with one time-series view per metric.
pub fn write_comparison_rrd(path: &Path, runs: &[RunSeries]) -> Result<(), String> {
    let rec = RecordingStreamBuilder::new("mjharness-compare")
        .save(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let err = |e: rerun::RecordingStreamError| e.to_string();
    for run in runs {
        for (k, (metric, _)) in METRICS.iter().enumerate() {
            let values = &run.values[k];
            if values.iter().all(|x| x.is_nan()) {
                continue;
            }
            let entity = match &run.group {
                Some(group) => format!("compare/{metric}/{group}/{}", run.name),
                None => format!("compare/{metric}/{}", run.name),
            };
            rec.log_static(
                entity.as_str(),
                &SeriesLines::new().with_names([run.name.clone()]),
            )
            .map_err(err)?;
            let time = TimeColumn::new_duration_secs(TIMELINE, run.time.iter().copied());
            let columns = Scalars::new(values.iter().copied())
                .columns_of_unit_batches()
                .map_err(|e| e.to_string())?;
            rec.send_columns(entity.as_str(), [time], columns)
                .map_err(err)?;
        }
    }
    let mut views = METRICS
        .iter()
        .map(|(metric, title)| {
            TimeSeriesView::new(*title)
                .with_origin(format!("/compare/{metric}"))
                .into()
        })
        .collect::<Vec<_>>();
    // One ‖e_p‖ view per group, so each controller's runs can be read on their own.
    let mut groups: Vec<&str> = runs.iter().filter_map(|r| r.group.as_deref()).collect();
    groups.sort_unstable();
    groups.dedup();
    for group in groups {
        views.push(
            TimeSeriesView::new(format!("‖e_p‖ (m), {group}"))
                .with_origin(format!("/compare/ep_norm/{group}"))
                .into(),
        );
    }
    Blueprint::new(Grid::new(views).with_grid_columns(2))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .send(&rec, rerun::blueprint::BlueprintActivation::default())
        .map_err(err)?;
    rec.flush_blocking().map_err(|e| e.to_string())
}
