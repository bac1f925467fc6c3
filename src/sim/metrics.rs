//! Running metrics of a closed-loop run, accumulated tick by tick.

use serde::Serialize;

use super::limits::{EffortMetrics, JointLimitMetrics};
use super::lyapunov::{LyapunovAccumulator, LyapunovMetrics};
use crate::control::subtask::theorem2::Theorem2Report;
use crate::control::{SubTask, SubTaskEvaluation};
use crate::scenario::Criteria;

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

    /// The statistics; those of an empty run or window are NaN, so that no criterion passes on
    /// a window that saw nothing.
    fn stats(&self) -> SignalStats {
        let rms = |s: f64, n: usize| {
            if n == 0 {
                f64::NAN
            } else {
                (s / n as f64).sqrt()
            }
        };
        let seen = |count: usize, value: f64| if count == 0 { f64::NAN } else { value };
        SignalStats {
            rms: rms(self.sum_sq, self.count),
            max: seen(self.count, self.max),
            final_value: seen(self.count, self.last),
            window_rms: rms(self.window_sum_sq, self.window_count),
            window_max: seen(self.window_count, self.window_max),
        }
    }
}

/// Everything the summary reports about a run.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    pub ticks: usize,
    /// The time of the last control tick, s.
    pub simulated_time: f64,
    /// The duration the scenario asked for, s.
    pub planned_duration: f64,
    pub final_window: f64,
    /// ‖e_p‖ and ‖e_v‖ of the plant's true end-effector pose (MuJoCo's kinematics) against the
    /// desired pose: what the position and orientation criteria judge.
    pub position_error: SignalStats,
    pub orientation_error: SignalStats,
    /// The same errors as the controller saw them (its URDF model at its measured θ).
    pub controller_position_error: SignalStats,
    pub controller_orientation_error: SignalStats,
    /// ‖r‖ of a law with a filtered error.
    pub filtered_error: Option<SignalStats>,
    /// Fraction of ticks with each joint's torque clamped, and with any joint clamped.
    pub saturation_per_joint: Vec<f64>,
    pub saturation_any: f64,
    /// The first tick with any joint's torque clamped, s.
    pub saturation_started_at: Option<f64>,
    /// Ticks with joints at or beyond the ends of their ranges (the plant's).
    pub joint_limits: JointLimitMetrics,
    /// Applied torques against the URDF's effort limits.
    pub effort: EffortMetrics,
    /// Ticks with |θ̇ᵢ| above the URDF's velocity limit, per joint (MuJoCo does not enforce it).
    pub velocity_limit_violations: Vec<usize>,
    /// Largest |θ̇ᵢ| / limit seen.
    pub max_velocity_ratio: f64,
    pub min_sigma: f64,
    /// Ticks on which σ_min(J) needed an eigen-solve (see `sim::sigma`); on the others it was
    /// provably above both the running minimum and `min_sigma`.
    pub sigma_exact_evaluations: usize,
    /// When σ_min(J) first fell below the criteria's `min_sigma` (Remark 1's δ), s.
    pub sigma_below_min_at: Option<f64>,
    /// Ticks with e₀ < 0 (orientation error past 180°, on the far side of the double cover).
    pub negative_e0_ticks: usize,
    /// ‖φ̂‖ at the end, for a law that adapts φ̂.
    pub final_phi_norm: Option<f64>,
    /// The Lyapunov probe, for a law that has a Lyapunov function: V from what the controller
    /// measured, and (with a measurement disturbance) from the plant's true state.
    pub lyapunov: Option<LyapunovMetrics>,
    pub lyapunov_true_state: Option<LyapunovMetrics>,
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
    /// Ticks of the whole run where ‖J_s(I − J⁺J)‖² ≤ δ̄: condition (46) failed.
    pub condition_46_failed_ticks: usize,
    pub min_js_n_norm_sq: f64,
    pub delta_bar: f64,
    pub delta_2: f64,
    /// k_s1 > 1/(δ̄δ₂), condition (47).
    pub condition_47: bool,
    /// Theorem 2 over its window: whether it applies, and its bound against the y_a seen.
    pub theorem2: Theorem2Report,
    /// The same β on the plant's truth (MuJoCo's M, masses, Jacobian, ranges) at the start and
    /// at the end: whether the sub-task improved the real quantity.
    pub beta_true: BetaTrue,
}

/// β on the plant's truth at the start and the end of the run.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BetaTrue {
    pub initial: f64,
    #[serde(rename = "final")]
    pub final_value: f64,
    pub gained: f64,
}

impl BetaTrue {
    pub fn new(initial: f64, final_value: f64) -> Self {
        Self {
            initial,
            final_value,
            gained: final_value - initial,
        }
    }
}

impl SubTaskMetrics {
    fn new(task: &SubTask, redundancy: usize, theorem2: Theorem2Report) -> Self {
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
            delta_2: task.delta_2,
            condition_47: task.condition_47(),
            theorem2,
            beta_true: BetaTrue::new(f64::NAN, f64::NAN),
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
    }
}

/// Relative increase ΔV/V above which a tick counts as increasing V, when the criteria set no
/// `max_lyapunov_increase`.
pub const LYAPUNOV_TOLERANCE: f64 = 1e-6;

/// Builds [`Metrics`] from per-tick samples.
pub struct MetricsBuilder {
    duration: f64,
    window_start: f64,
    final_window: f64,
    position: Accumulator,
    orientation: Accumulator,
    controller_position: Accumulator,
    controller_orientation: Accumulator,
    filtered: Option<Accumulator>,
    saturated: Vec<usize>,
    saturated_any: usize,
    saturation_started_at: Option<f64>,
    velocity_violations: Vec<usize>,
    max_velocity_ratio: f64,
    min_sigma: f64,
    sigma_threshold: f64,
    sigma_below_min_at: Option<f64>,
    negative_e0: usize,
    ticks: usize,
    last_time: f64,
    last_phi_norm: Option<f64>,
    lyapunov: Option<LyapunovAccumulator>,
    lyapunov_true_state: Option<LyapunovAccumulator>,
    lyapunov_tolerance: f64,
    torque_sum: Vec<f64>,
    self_motion: Accumulator,
    min_margin: f64,
    last_margin: f64,
    sub_task: Option<SubTaskMetrics>,
}

/// What the metrics derive from one tick, for the observers.
#[derive(Debug, Clone, Copy, Default)]
pub struct TickMetrics {
    /// The increase of V since the last tick, for a law with a V (and from the true state).
    pub lyapunov_increase: Option<f64>,
    pub lyapunov_true_increase: Option<f64>,
}

/// The plant's true state at a tick: the true end-effector errors and, with disturbed
/// measurements, V from the true state.
#[derive(Debug, Clone, Copy)]
pub struct TrueStateSample {
    pub position_error: f64,
    pub orientation_error: f64,
    pub lyapunov: Option<f64>,
}

/// One tick, as the metrics see it.
pub struct MetricSample<'a> {
    pub time: f64,
    /// The errors as the controller computed them.
    pub controller_position_error: f64,
    pub controller_orientation_error: f64,
    pub e0: f64,
    pub filtered_error: Option<f64>,
    pub saturated: &'a [bool],
    pub velocities: &'a [f64],
    pub velocity_limits: &'a [f64],
    pub sigma_min: f64,
    pub phi_norm: Option<f64>,
    pub lyapunov: Option<f64>,
    /// The errors from the plant's true pose (and V from its true state, when measured apart).
    pub truth: TrueStateSample,
    /// The desired trajectory jumps at this tick: V's change is not an increase.
    pub trajectory_jump: bool,
    pub torque: &'a [f64],
    pub self_motion: f64,
    pub joint_limit_margin: f64,
    pub sub_task: Option<&'a SubTaskEvaluation>,
}

impl MetricsBuilder {
    /// `sub_task` with the arm's redundancy n − 6 and Theorem 2's report before any tick (the
    /// Theorem 2 monitor completes it), when the run has one.
    pub fn new(
        n: usize,
        duration: f64,
        criteria: &Criteria,
        sub_task: Option<(&SubTask, usize, Theorem2Report)>,
    ) -> Self {
        Self {
            duration,
            window_start: duration - criteria.final_window,
            final_window: criteria.final_window,
            position: Accumulator::default(),
            orientation: Accumulator::default(),
            controller_position: Accumulator::default(),
            controller_orientation: Accumulator::default(),
            filtered: None,
            saturated: vec![0; n],
            saturated_any: 0,
            saturation_started_at: None,
            velocity_violations: vec![0; n],
            max_velocity_ratio: 0.0,
            min_sigma: f64::INFINITY,
            sigma_threshold: criteria.min_sigma,
            sigma_below_min_at: None,
            negative_e0: 0,
            ticks: 0,
            last_time: 0.0,
            last_phi_norm: None,
            lyapunov: None,
            lyapunov_true_state: None,
            lyapunov_tolerance: criteria.max_lyapunov_increase.unwrap_or(LYAPUNOV_TOLERANCE),
            torque_sum: vec![0.0; n],
            self_motion: Accumulator::default(),
            min_margin: f64::INFINITY,
            last_margin: f64::NAN,
            sub_task: sub_task.map(|(task, redundancy, theorem2)| {
                SubTaskMetrics::new(task, redundancy, theorem2)
            }),
        }
    }

    /// Adds a tick; returns the increase of V since the previous tick (0 for the first), when
    /// the law has a V.
    pub fn add(&mut self, s: &MetricSample<'_>) -> TickMetrics {
        let in_window = s.time >= self.window_start - 1e-12;
        self.position.add(s.truth.position_error, in_window);
        self.orientation.add(s.truth.orientation_error, in_window);
        self.controller_position
            .add(s.controller_position_error, in_window);
        self.controller_orientation
            .add(s.controller_orientation_error, in_window);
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
        if any {
            self.saturation_started_at.get_or_insert(s.time);
        }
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
        if let (Some(m), Some(e)) = (self.sub_task.as_mut(), s.sub_task) {
            m.add(e);
        }
        self.min_sigma = self.min_sigma.min(s.sigma_min);
        if s.sigma_min < self.sigma_threshold && self.sigma_below_min_at.is_none() {
            self.sigma_below_min_at = Some(s.time);
        }
        self.negative_e0 += usize::from(s.e0 < 0.0);
        self.ticks += 1;
        self.last_time = s.time;
        self.last_phi_norm = s.phi_norm;
        let tolerance = self.lyapunov_tolerance;
        let lyapunov_increase = s.lyapunov.map(|v| {
            self.lyapunov
                .get_or_insert_with(|| LyapunovAccumulator::new(tolerance))
                .add(v, s.trajectory_jump)
        });
        let lyapunov_true_increase = s.truth.lyapunov.map(|v| {
            self.lyapunov_true_state
                .get_or_insert_with(|| LyapunovAccumulator::new(tolerance))
                .add(v, s.trajectory_jump)
        });
        TickMetrics {
            lyapunov_increase,
            lyapunov_true_increase,
        }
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
            planned_duration: self.duration,
            final_window: self.final_window,
            position_error: self.position.stats(),
            orientation_error: self.orientation.stats(),
            controller_position_error: self.controller_position.stats(),
            controller_orientation_error: self.controller_orientation.stats(),
            filtered_error: self.filtered.as_ref().map(Accumulator::stats),
            saturation_per_joint: self.saturated.iter().map(|&c| fraction(c)).collect(),
            saturation_any: fraction(self.saturated_any),
            saturation_started_at: self.saturation_started_at,
            joint_limits: JointLimitMetrics::default(),
            effort: EffortMetrics::default(),
            velocity_limit_violations: self.velocity_violations.clone(),
            max_velocity_ratio: self.max_velocity_ratio,
            min_sigma: if self.ticks == 0 { 0.0 } else { self.min_sigma },
            sigma_exact_evaluations: 0,
            sigma_below_min_at: self.sigma_below_min_at,
            negative_e0_ticks: self.negative_e0,
            final_phi_norm: self.last_phi_norm,
            lyapunov: self.lyapunov.as_ref().and_then(LyapunovAccumulator::finish),
            lyapunov_true_state: self
                .lyapunov_true_state
                .as_ref()
                .and_then(LyapunovAccumulator::finish),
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
            sub_task: self.sub_task.clone(),
        }
    }
}
