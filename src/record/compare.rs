//! Comparing runs: each run's key series (decimated), overlaid per metric in one `.rrd`
//! (`compare/<metric>/<run>`), and a Markdown report with SVG plots.

use std::fmt::Write as _;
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

/// A small SVG line plot of several series (log-scale y, four decades, when all values are
/// positive).
#[allow(non_snake_case)]
pub fn svg_plot(title: &str, series: &[(&str, &[f64], &[f64])]) -> String {
    let (W, H, L, R, T, B) = (
        640.0_f64, 360.0_f64, 70.0_f64, 170.0_f64, 30.0_f64, 40.0_f64,
    );
    let finite = |v: &&f64| v.is_finite();
    let xs: Vec<f64> = series
        .iter()
        .flat_map(|(_, t, _)| t.iter().copied())
        .collect();
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|(_, _, y)| y.iter().filter(finite).copied())
        .collect();
    let (x0, x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let log = ys.iter().all(|&y| y > 0.0);
    let map_y = |y: f64| if log { y.log10() } else { y };
    let ys_mapped: Vec<f64> = ys.iter().map(|&y| map_y(y)).collect();
    let (y0, y1) = (
        ys_mapped.iter().copied().fold(f64::INFINITY, f64::min),
        ys_mapped.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    // A log axis spans at most four decades below the largest value.
    let y0 = if log { y0.max(y1 - 4.0) } else { y0 };
    let (x1, y1) = (
        if x1 > x0 { x1 } else { x0 + 1.0 },
        if y1 > y0 { y1 } else { y0 + 1.0 },
    );
    let px = |x: f64| L + (x - x0) / (x1 - x0) * (W - L - R);
    let py = |y: f64| H - B - (map_y(y).max(y0) - y0) / (y1 - y0) * (H - T - B);
    let colours = [
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
    ];
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{L}\" y=\"18\" font-size=\"14\">{title}</text>\n"
    );
    let _ = writeln!(
        svg,
        "<rect x=\"{L}\" y=\"{T}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>",
        W - L - R,
        H - T - B
    );
    for (label, value) in [(y0, y0), (y1, y1)] {
        let shown = if log { 10f64.powf(label) } else { label };
        let _ = writeln!(
            svg,
            "<text x=\"4\" y=\"{:.1}\">{shown:.2e}</text>",
            H - B - (value - y0) / (y1 - y0) * (H - T - B) + 4.0
        );
    }
    let _ = writeln!(
        svg,
        "<text x=\"{L}\" y=\"{}\">t = {x0:.1} s</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{x1:.1} s</text>",
        H - 12.0,
        W - R,
        H - 12.0
    );
    for (i, (name, t, y)) in series.iter().enumerate() {
        let colour = colours[i % colours.len()];
        let points: Vec<String> = t
            .iter()
            .zip(y.iter())
            .filter(|(_, y)| y.is_finite() && (!log || **y > 0.0))
            .map(|(&t, &y)| format!("{:.1},{:.1}", px(t), py(y)))
            .collect();
        let _ = writeln!(
            svg,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.2\" points=\"{}\"/>",
            points.join(" ")
        );
        let _ = writeln!(
            svg,
            "<text x=\"{}\" y=\"{}\" fill=\"{colour}\">{name}</text>",
            W - R + 8.0,
            T + 16.0 * (i as f64 + 1.0)
        );
    }
    svg.push_str("</svg>\n");
    svg
}
