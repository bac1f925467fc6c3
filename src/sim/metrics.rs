//! Running metrics of a closed-loop run, accumulated tick by tick.

use serde::Serialize;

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
    pub filtered_error: SignalStats,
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
    pub final_phi_norm: f64,
    /// Largest increase of the Lyapunov function between consecutive ticks, and how many ticks
    /// increased it by more than the probe's tolerance.
    pub max_lyapunov_increase: f64,
    pub lyapunov_increases: usize,
    pub lyapunov_initial: f64,
    pub lyapunov_final: f64,
    /// Mean |τ| over ticks, per joint, N·m.
    pub mean_abs_torque: Vec<f64>,
}

/// Builds [`Metrics`] from per-tick samples.
pub struct MetricsBuilder {
    window_start: f64,
    final_window: f64,
    position: Accumulator,
    orientation: Accumulator,
    filtered: Accumulator,
    saturated: Vec<usize>,
    saturated_any: usize,
    velocity_violations: Vec<usize>,
    max_velocity_ratio: f64,
    min_sigma: f64,
    negative_e0: usize,
    ticks: usize,
    last_time: f64,
    last_phi_norm: f64,
    lyapunov_tolerance: f64,
    previous_lyapunov: Option<f64>,
    first_lyapunov: Option<f64>,
    max_lyapunov_increase: f64,
    lyapunov_increases: usize,
    torque_sum: Vec<f64>,
}

/// One tick, as the metrics see it.
pub struct MetricSample<'a> {
    pub time: f64,
    pub position_error: f64,
    pub orientation_error: f64,
    pub e0: f64,
    pub filtered_error: f64,
    pub saturated: &'a [bool],
    pub velocities: &'a [f64],
    pub velocity_limits: &'a [f64],
    pub sigma_min: f64,
    pub phi_norm: f64,
    pub lyapunov: f64,
    pub torque: &'a [f64],
}

impl MetricsBuilder {
    pub fn new(n: usize, duration: f64, final_window: f64, lyapunov_tolerance: f64) -> Self {
        Self {
            window_start: duration - final_window,
            final_window,
            position: Accumulator::default(),
            orientation: Accumulator::default(),
            filtered: Accumulator::default(),
            saturated: vec![0; n],
            saturated_any: 0,
            velocity_violations: vec![0; n],
            max_velocity_ratio: 0.0,
            min_sigma: f64::INFINITY,
            negative_e0: 0,
            ticks: 0,
            last_time: 0.0,
            last_phi_norm: 0.0,
            lyapunov_tolerance,
            previous_lyapunov: None,
            first_lyapunov: None,
            max_lyapunov_increase: f64::NEG_INFINITY,
            lyapunov_increases: 0,
            torque_sum: vec![0.0; n],
        }
    }

    /// Adds a tick and returns the increase of V since the previous tick (0 for the first).
    pub fn add(&mut self, s: &MetricSample<'_>) -> f64 {
        let in_window = s.time >= self.window_start - 1e-12;
        self.position.add(s.position_error, in_window);
        self.orientation.add(s.orientation_error, in_window);
        self.filtered.add(s.filtered_error, in_window);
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
        self.min_sigma = self.min_sigma.min(s.sigma_min);
        self.negative_e0 += usize::from(s.e0 < 0.0);
        self.ticks += 1;
        self.last_time = s.time;
        self.last_phi_norm = s.phi_norm;
        self.first_lyapunov.get_or_insert(s.lyapunov);
        let increase = self.previous_lyapunov.map_or(0.0, |v| s.lyapunov - v);
        if self.previous_lyapunov.is_some() {
            self.max_lyapunov_increase = self.max_lyapunov_increase.max(increase);
            if increase > self.lyapunov_tolerance {
                self.lyapunov_increases += 1;
            }
        }
        self.previous_lyapunov = Some(s.lyapunov);
        increase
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
            filtered_error: self.filtered.stats(),
            saturation_per_joint: self.saturated.iter().map(|&c| fraction(c)).collect(),
            saturation_any: fraction(self.saturated_any),
            velocity_limit_violations: self.velocity_violations.clone(),
            max_velocity_ratio: self.max_velocity_ratio,
            min_sigma: if self.ticks == 0 { 0.0 } else { self.min_sigma },
            negative_e0_ticks: self.negative_e0,
            final_phi_norm: self.last_phi_norm,
            max_lyapunov_increase: self.max_lyapunov_increase.max(0.0),
            lyapunov_increases: self.lyapunov_increases,
            lyapunov_initial: self.first_lyapunov.unwrap_or(0.0),
            lyapunov_final: self.previous_lyapunov.unwrap_or(0.0),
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
        }
    }
}
