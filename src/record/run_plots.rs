//! The figures of one run: errors (log scale), joint angles against their limits, torques against
//! theirs, and, for a law that has them, ‖φ̂‖ and the Lyapunov function V.

use std::path::Path;

use super::plots::{Figure, FigureFiles, Line, write_figure};
use crate::sim::{Observer, Run, TickSample};

/// Control ticks per kept sample (200 Hz at 1 kHz).
const DECIMATION: usize = 5;

/// An [`Observer`] that keeps every few ticks of what the run's figures show.
#[derive(Debug, Default)]
pub struct RunPlotCollector {
    tick: usize,
    time: Vec<f64>,
    position_error: Vec<f64>,
    orientation_error: Vec<f64>,
    /// Per joint.
    angles: Vec<Vec<f64>>,
    torques: Vec<Vec<f64>>,
    phi_norm: Vec<f64>,
    lyapunov: Vec<f64>,
    angle_limits: Vec<(f64, f64)>,
    torque_limits: Vec<f64>,
    joint_names: Vec<String>,
}

impl RunPlotCollector {
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the figures into `folder` (SVG and PNG each); returns (title, files) in order.
    pub fn write(&self, folder: &Path) -> Result<Vec<(String, FigureFiles)>, String> {
        std::fs::create_dir_all(folder)
            .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
        let span = [
            self.time.first().copied().unwrap_or(0.0),
            self.time.last().copied().unwrap_or(0.0),
        ];
        // Limits as flat reference lines over the run.
        let flat = |v: f64| vec![v, v];
        let angle_limits: Vec<Vec<f64>> = self
            .angle_limits
            .iter()
            .flat_map(|&(lo, hi)| [flat(lo), flat(hi)])
            .filter(|v| v[0].is_finite())
            .collect();
        let torque_limits: Vec<Vec<f64>> = self
            .torque_limits
            .iter()
            .flat_map(|&l| [flat(-l), flat(l)])
            .collect();
        let time = self.time.as_slice();
        let mut figures: Vec<(&str, Figure<'_>)> = vec![
            (
                "errors",
                Figure {
                    title: "End-effector errors (log scale)".into(),
                    y_label: "‖e_p‖ (m), ‖e_v‖".into(),
                    log_y: true,
                    lines: vec![
                        signal("‖e_p‖ (m)", time, &self.position_error),
                        signal("‖e_v‖", time, &self.orientation_error),
                    ],
                },
            ),
            (
                "joints",
                per_joint_with_limits(
                    ("Joint angles and their limits", "θ (rad)"),
                    (&self.joint_names, time, &self.angles),
                    (&span, &angle_limits),
                ),
            ),
            (
                "torques",
                per_joint_with_limits(
                    ("Applied joint torques and their limits", "τ (N·m)"),
                    (&self.joint_names, time, &self.torques),
                    (&span, &torque_limits),
                ),
            ),
        ];
        if !self.phi_norm.is_empty() {
            figures.push((
                "adaptation",
                Figure {
                    title: "Parameter estimate".into(),
                    y_label: "‖φ̂‖".into(),
                    log_y: false,
                    lines: vec![signal("‖φ̂‖", time, &self.phi_norm)],
                },
            ));
        }
        if !self.lyapunov.is_empty() {
            figures.push((
                "lyapunov",
                Figure {
                    title: "Lyapunov function V (log scale)".into(),
                    y_label: "V".into(),
                    log_y: true,
                    lines: vec![signal("V", time, &self.lyapunov)],
                },
            ));
        }
        figures
            .into_iter()
            .map(|(stem, figure)| {
                let files = write_figure(&figure, &folder.join(stem))?;
                Ok((figure.title, files))
            })
            .collect()
    }
}

/// A signal's line, in the figure's next colour.
fn signal<'a>(label: &str, time: &'a [f64], values: &'a [f64]) -> Line<'a> {
    Line {
        label: label.to_string(),
        time,
        values,
        reference: false,
        colour: None,
    }
}

/// A figure of one line per joint (`names`, `time`, `series`) with the limits as grey
/// references over `span`.
fn per_joint_with_limits<'a>(
    (title, y_label): (&str, &str),
    (names, time, series): (&[String], &'a [f64], &'a [Vec<f64>]),
    (span, limits): (&'a [f64], &'a [Vec<f64>]),
) -> Figure<'a> {
    let signals = names
        .iter()
        .zip(series)
        .map(|(name, values)| signal(name, time, values));
    let references = limits.iter().map(|values| Line {
        label: String::new(),
        time: span,
        values,
        reference: true,
        colour: None,
    });
    Figure {
        title: title.into(),
        y_label: y_label.into(),
        log_y: false,
        lines: signals.chain(references).collect(),
    }
}

impl Observer for RunPlotCollector {
    fn start(&mut self, run: &Run) {
        let chain = run.controller.chain();
        self.joint_names = chain.joints().iter().map(|j| j.name.clone()).collect();
        self.angle_limits = chain.position_limits();
        self.torque_limits = run.plant.torque_limits().to_vec();
        self.angles = vec![Vec::new(); chain.dof()];
        self.torques = vec![Vec::new(); chain.dof()];
    }

    fn tick(&mut self, s: &TickSample<'_>) {
        let due = self.tick.is_multiple_of(DECIMATION);
        self.tick += 1;
        if !due {
            return;
        }
        self.time.push(s.time);
        self.position_error.push(s.output.errors.e_p.norm());
        self.orientation_error.push(s.output.errors.e_v.norm());
        for (series, &q) in self.angles.iter_mut().zip(s.q) {
            series.push(q);
        }
        for (series, &t) in self.torques.iter_mut().zip(s.applied_torque) {
            series.push(t);
        }
        if let Some(phi) = s.phi_hat {
            self.phi_norm.push(phi.norm());
        }
        if let Some(v) = s.lyapunov {
            self.lyapunov.push(v);
        }
    }
}
