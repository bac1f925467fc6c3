//! Running metrics of a closed-loop run, accumulated tick by tick.

use serde::Serialize;

use crate::control::{SubTask, SubTaskEvaluation};

/// RMS, maximum and final value of a non-negative signal, overall and over a final window.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct SignalStats {
    pub rms: f64,
    pub max: f64,
    pub final_value: f64,
    pub window_rms: f64,
    pub window_max: f64,
}

#[derive(Debug, Clone, Default)]
struct Accumulator {
    sum_sq: f64,
    max: f64,
    count: usize,
    window_sum_sq: f64,
    window_max: f64,
    window_count: usize,
    last: f64,
}

impl Accumulator {
    fn add(&mut self, value: f64, in_window: bool) {
        self.sum_sq += value * value;
        self.max = self.max.max(value);
        self.count += 1;
        self.last = value;
        if in_window {
            self.window_sum_sq += value * value;
            self.window_max = self.window_max.max(value);
            self.window_count += 1;
        }
    }

    fn stats(&self) -> SignalStats {
        let rms = |s: f64, n: usize| if n == 0 { 0.0 } else { (s / n as f64).sqrt() };
        SignalStats {
            rms: rms(self.sum_sq, self.count),
            max: self.max,
            final_value: self.last,
            window_rms: rms(self.window_sum_sq, self.window_count),
            window_max: self.window_max,
        }
    }
}

/// Everything the summary reports about a run.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    pub ticks: usize,
    pub simulated_time: f64,
    pub final_window: f64,
    pub position_error: SignalStats,
    pub orientation_error: SignalStats,
    /// ‖r‖ of a law with a filtered error.
    pub filtered_error: Option<SignalStats>,
    /// Fraction of ticks with each joint's torque clamped, and with any joint clamped.
    pub saturation_per_joint: Vec<f64>,
    pub saturation_any: f64,
    /// Ticks with |θ̇ᵢ| above the URDF's velocity limit, per joint (MuJoCo does not enforce it).
    pub velocity_limit_violations: Vec<usize>,
    /// Largest |θ̇ᵢ| / limit seen.
    pub max_velocity_ratio: f64,
    pub min_sigma: f64,
    /// Ticks with e₀ < 0 (orientation error past 180°, on the far side of the double cover).
    pub negative_e0_ticks: usize,
    /// ‖φ̂‖ at the end, for a law that adapts φ̂.
    pub final_phi_norm: Option<f64>,
    /// The Lyapunov probe, for a law that has a Lyapunov function.
    pub lyapunov: Option<LyapunovMetrics>,
    /// Mean |τ| over ticks, per joint, N·m.
    pub mean_abs_torque: Vec<f64>,
    /// Self-motion speed ‖(I − J⁺J)θ̇‖, rad/s.
    pub self_motion: SignalStats,
    /// Smallest distance of any joint from its nearer limit (fraction of its range): over the
    /// run, and at the end.
    pub min_joint_limit_margin: f64,
    pub final_joint_limit_margin: f64,
    /// The sub-task's monitoring, when the scenario has one.
    pub sub_task: Option<SubTaskMetrics>,
}

/// The Lyapunov probe over a run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LyapunovMetrics {
    /// Largest increase of V between consecutive ticks, and how many ticks increased it by more
    /// than the probe's tolerance.
    pub max_increase: f64,
    pub increases: usize,
    pub initial: f64,
    pub final_value: f64,
}

/// What the sub-task did, and whether Theorem 2's conditions held.
#[derive(Debug, Clone, Serialize)]
pub struct SubTaskMetrics {
    pub objective: String,
    /// false: monitored only (h = 0).
    pub active: bool,
    /// n − 6: the dimension of the self-motion the sub-task can use.
    pub redundancy: usize,
    pub beta_initial: f64,
    pub beta_final: f64,
    pub beta_min: f64,
    pub beta_max: f64,
    pub y_a_initial: f64,
    pub y_a_final: f64,
    pub y_a_max: f64,
    /// Ticks where ‖J_s(I − J⁺J)‖² ≤ δ̄: condition (46) failed.
    pub condition_46_failed_ticks: usize,
    pub min_js_n_norm_sq: f64,
    pub delta_bar: f64,
    /// k_s1 > 1/(δ̄δ₂), condition (47).
    pub condition_47: bool,
    /// Largest |J_s(θ̇ − Nh)| seen, and Theorem 2's ultimate bound on |y_a| it gives.
    pub max_disturbance: f64,
    pub ultimate_bound: Option<f64>,
}

impl SubTaskMetrics {
    fn new(task: &SubTask, redundancy: usize) -> Self {
        Self {
            objective: task.objective.name().to_string(),
            active: task.active,
            redundancy,
            beta_initial: f64::NAN,
            beta_final: f64::NAN,
            beta_min: f64::INFINITY,
            beta_max: f64::NEG_INFINITY,
            y_a_initial: f64::NAN,
            y_a_final: f64::NAN,
            y_a_max: 0.0,
            condition_46_failed_ticks: 0,
            min_js_n_norm_sq: f64::INFINITY,
            delta_bar: task.delta_bar,
            condition_47: task.condition_47(),
            max_disturbance: 0.0,
            ultimate_bound: None,
        }
    }

    fn add(&mut self, e: &SubTaskEvaluation) {
        if self.beta_initial.is_nan() {
            self.beta_initial = e.beta;
            self.y_a_initial = e.y_a;
        }
        self.beta_final = e.beta;
        self.y_a_final = e.y_a;
        self.beta_min = self.beta_min.min(e.beta);
        self.beta_max = self.beta_max.max(e.beta);
        self.y_a_max = self.y_a_max.max(e.y_a);
        self.condition_46_failed_ticks += usize::from(!e.condition_46);
        self.min_js_n_norm_sq = self.min_js_n_norm_sq.min(e.js_n_norm_sq);
        self.max_disturbance = self.max_disturbance.max(e.disturbance.abs());
    }
}

/// Builds [`Metrics`] from per-tick samples.
pub struct MetricsBuilder {
    window_start: f64,
    final_window: f64,
    position: Accumulator,
    orientation: Accumulator,
    filtered: Option<Accumulator>,
    saturated: Vec<usize>,
    saturated_any: usize,
    velocity_violations: Vec<usize>,
    max_velocity_ratio: f64,
    min_sigma: f64,
    negative_e0: usize,
    ticks: usize,
    last_time: f64,
    last_phi_norm: Option<f64>,
    lyapunov_tolerance: f64,
    previous_lyapunov: Option<f64>,
    first_lyapunov: Option<f64>,
    max_lyapunov_increase: f64,
    lyapunov_increases: usize,
    torque_sum: Vec<f64>,
    self_motion: Accumulator,
    min_margin: f64,
    last_margin: f64,
    sub_task: Option<(SubTask, SubTaskMetrics)>,
}

/// One tick, as the metrics see it.
pub struct MetricSample<'a> {
    pub time: f64,
    pub position_error: f64,
    pub orientation_error: f64,
    pub e0: f64,
    pub filtered_error: Option<f64>,
    pub saturated: &'a [bool],
    pub velocities: &'a [f64],
    pub velocity_limits: &'a [f64],
    pub sigma_min: f64,
    pub phi_norm: Option<f64>,
    pub lyapunov: Option<f64>,
    pub torque: &'a [f64],
    pub self_motion: f64,
    pub joint_limit_margin: f64,
    pub sub_task: Option<&'a SubTaskEvaluation>,
}

impl MetricsBuilder {
    /// `sub_task` with the arm's redundancy n − 6, when the run has one.
    pub fn new(
        n: usize,
        duration: f64,
        final_window: f64,
        lyapunov_tolerance: f64,
        sub_task: Option<(&SubTask, usize)>,
    ) -> Self {
        Self {
            window_start: duration - final_window,
            final_window,
            position: Accumulator::default(),
            orientation: Accumulator::default(),
            filtered: None,
            saturated: vec![0; n],
            saturated_any: 0,
            velocity_violations: vec![0; n],
            max_velocity_ratio: 0.0,
            min_sigma: f64::INFINITY,
            negative_e0: 0,
            ticks: 0,
            last_time: 0.0,
            last_phi_norm: None,
            lyapunov_tolerance,
            previous_lyapunov: None,
            first_lyapunov: None,
            max_lyapunov_increase: f64::NEG_INFINITY,
            lyapunov_increases: 0,
            torque_sum: vec![0.0; n],
            self_motion: Accumulator::default(),
            min_margin: f64::INFINITY,
            last_margin: f64::NAN,
            sub_task: sub_task.map(|(t, r)| (t.clone(), SubTaskMetrics::new(t, r))),
        }
    }

    /// Adds a tick and returns the increase of V since the previous tick (0 for the first), when
    /// the law has a V.
    pub fn add(&mut self, s: &MetricSample<'_>) -> Option<f64> {
        let in_window = s.time >= self.window_start - 1e-12;
        self.position.add(s.position_error, in_window);
        self.orientation.add(s.orientation_error, in_window);
        if let Some(r) = s.filtered_error {
            self.filtered
                .get_or_insert_with(Accumulator::default)
                .add(r, in_window);
        }
        let mut any = false;
        for (count, &sat) in self.saturated.iter_mut().zip(s.saturated) {
            if sat {
                *count += 1;
                any = true;
            }
        }
        self.saturated_any += usize::from(any);
        for (i, (&v, &limit)) in s.velocities.iter().zip(s.velocity_limits).enumerate() {
            let ratio = v.abs() / limit;
            self.max_velocity_ratio = self.max_velocity_ratio.max(ratio);
            if ratio > 1.0 {
                self.velocity_violations[i] += 1;
            }
        }
        for (sum, &t) in self.torque_sum.iter_mut().zip(s.torque) {
            *sum += t.abs();
        }
        self.self_motion.add(s.self_motion, in_window);
        self.min_margin = self.min_margin.min(s.joint_limit_margin);
        self.last_margin = s.joint_limit_margin;
        if let (Some((_, m)), Some(e)) = (self.sub_task.as_mut(), s.sub_task) {
            m.add(e);
        }
        self.min_sigma = self.min_sigma.min(s.sigma_min);
        self.negative_e0 += usize::from(s.e0 < 0.0);
        self.ticks += 1;
        self.last_time = s.time;
        self.last_phi_norm = s.phi_norm;
        let lyapunov = s.lyapunov?;
        self.first_lyapunov.get_or_insert(lyapunov);
        let increase = self.previous_lyapunov.map_or(0.0, |v| lyapunov - v);
        if self.previous_lyapunov.is_some() {
            self.max_lyapunov_increase = self.max_lyapunov_increase.max(increase);
            if increase > self.lyapunov_tolerance {
                self.lyapunov_increases += 1;
            }
        }
        self.previous_lyapunov = Some(lyapunov);
        Some(increase)
    }

    pub fn finish(&self) -> Metrics {
        let fraction = |count: usize| {
            if self.ticks == 0 {
                0.0
            } else {
                count as f64 / self.ticks as f64
            }
        };
        Metrics {
            ticks: self.ticks,
            simulated_time: self.last_time,
            final_window: self.final_window,
            position_error: self.position.stats(),
            orientation_error: self.orientation.stats(),
            filtered_error: self.filtered.as_ref().map(Accumulator::stats),
            saturation_per_joint: self.saturated.iter().map(|&c| fraction(c)).collect(),
            saturation_any: fraction(self.saturated_any),
            velocity_limit_violations: self.velocity_violations.clone(),
            max_velocity_ratio: self.max_velocity_ratio,
            min_sigma: if self.ticks == 0 { 0.0 } else { self.min_sigma },
            negative_e0_ticks: self.negative_e0,
            final_phi_norm: self.last_phi_norm,
            lyapunov: self.first_lyapunov.map(|initial| LyapunovMetrics {
                max_increase: self.max_lyapunov_increase.max(0.0),
                increases: self.lyapunov_increases,
                initial,
                final_value: self.previous_lyapunov.unwrap_or(initial),
            }),
            mean_abs_torque: self
                .torque_sum
                .iter()
                .map(|&s| {
                    if self.ticks == 0 {
                        0.0
                    } else {
                        s / self.ticks as f64
                    }
                })
                .collect(),
            self_motion: self.self_motion.stats(),
            min_joint_limit_margin: self.min_margin,
            final_joint_limit_margin: self.last_margin,
            sub_task: self.sub_task.as_ref().map(|(task, m)| SubTaskMetrics {
                ultimate_bound: task.ultimate_bound(m.max_disturbance),
                ..m.clone()
            }),
        }
    }
}
