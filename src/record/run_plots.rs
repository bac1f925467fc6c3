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
        let flat = |v: f64| vec![v, v];
        let mut figures: Vec<(&str, Figure<'_>)> = Vec::new();
        figures.push((
            "errors",
            Figure {
                title: "End-effector errors (log scale)".into(),
                y_label: "‖e_p‖ (m), ‖e_v‖".into(),
                log_y: true,
                lines: vec![
                    Line {
                        label: "‖e_p‖ (m)".into(),
                        time: &self.time,
                        values: &self.position_error,
                        reference: false,
                        colour: None,
                    },
                    Line {
                        label: "‖e_v‖".into(),
                        time: &self.time,
                        values: &self.orientation_error,
                        reference: false,
                        colour: None,
                    },
                ],
            },
        ));
        // Limits as flat reference lines over the run.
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
        let mut joints = Figure {
            title: "Joint angles and their limits".into(),
            y_label: "θ (rad)".into(),
            log_y: false,
            lines: Vec::new(),
        };
        for (name, values) in self.joint_names.iter().zip(&self.angles) {
            joints.lines.push(Line {
                label: name.clone(),
                time: &self.time,
                values,
                reference: false,
                colour: None,
            });
        }
        for values in &angle_limits {
            joints.lines.push(Line {
                label: String::new(),
                time: &span,
                values,
                reference: true,
                colour: None,
            });
        }
        figures.push(("joints", joints));
        let mut torques = Figure {
            title: "Applied joint torques and their limits".into(),
            y_label: "τ (N·m)".into(),
            log_y: false,
            lines: Vec::new(),
        };
        for (name, values) in self.joint_names.iter().zip(&self.torques) {
            torques.lines.push(Line {
                label: name.clone(),
                time: &self.time,
                values,
                reference: false,
                colour: None,
            });
        }
        for values in &torque_limits {
            torques.lines.push(Line {
                label: String::new(),
                time: &span,
                values,
                reference: true,
                colour: None,
            });
        }
        figures.push(("torques", torques));
        if !self.phi_norm.is_empty() {
            figures.push((
                "adaptation",
                Figure {
                    title: "Parameter estimate".into(),
                    y_label: "‖φ̂‖".into(),
                    log_y: false,
                    lines: vec![Line {
                        label: "‖φ̂‖".into(),
                        time: &self.time,
                        values: &self.phi_norm,
                        reference: false,
                        colour: None,
                    }],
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
                    lines: vec![Line {
                        label: "V".into(),
                        time: &self.time,
                        values: &self.lyapunov,
                        reference: false,
                        colour: None,
                    }],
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
