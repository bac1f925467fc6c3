//! The Lyapunov probe's statistics: how often, and by how much relative to V, the law's
//! Lyapunov function rose between ticks (Theorem 1 gives V̇ ≤ 0 without unmodelled effects).

use nalgebra::DVector;
use serde::Serialize;

use crate::control::LyapunovTerms;
use crate::robot::Chain;

/// V = ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v + ½rᵀMr + ½φ̃ᵀΓ⁻¹φ̃ at θ = `q`: the law's plant-free
/// terms completed with the plant's true M and φ, which only the harness knows (the proof of
/// Theorem 1). ½rᵀMr is `true_kinetic_energy` when the plant gave it from its own M at θ;
/// otherwise `chain`'s kinematics with the true φ compute it (the kinetic energy at joint
/// velocity r: one forward pass, no M). `tests/it/mujoco_dynamics.rs` checks that the two agree.
pub(super) fn complete(
    chain: &Chain,
    true_phi: &DVector<f64>,
    q: &[f64],
    terms: &LyapunovTerms<'_>,
    true_kinetic_energy: Option<f64>,
) -> f64 {
    let kinetic = true_kinetic_energy
        .unwrap_or_else(|| chain.kinetic_energy(q, terms.r.as_slice(), true_phi));
    let estimation: f64 = true_phi
        .as_slice()
        .iter()
        .zip(terms.phi_hat.as_slice())
        .zip(terms.gamma_inverse.as_slice())
        .map(|((phi, phi_hat), g)| (phi - phi_hat) * (phi - phi_hat) * g)
        .sum();
    terms.tracking + kinetic + 0.5 * estimation
}

/// The Lyapunov probe over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LyapunovMetrics {
    /// Largest increase of V between consecutive ticks relative to V before it, ΔV/V.
    pub max_increase: f64,
    /// The same increase in V's own units.
    pub max_absolute_increase: f64,
    /// Ticks where ΔV/V exceeded the probe's tolerance.
    pub increases: usize,
    /// Ticks left out because the desired trajectory jumps there (`allow_jumps`).
    pub excluded_ticks: usize,
    pub initial: f64,
    pub final_value: f64,
}

/// Accumulates V tick by tick.
#[derive(Debug, Clone)]
pub struct LyapunovAccumulator {
    /// Relative tolerance of an increase, ΔV/V.
    tolerance: f64,
    first: Option<f64>,
    previous: Option<f64>,
    max_relative: f64,
    max_absolute: f64,
    increases: usize,
    excluded: usize,
}

impl LyapunovAccumulator {
    pub fn new(tolerance: f64) -> Self {
        Self {
            tolerance,
            first: None,
            previous: None,
            max_relative: 0.0,
            max_absolute: 0.0,
            increases: 0,
            excluded: 0,
        }
    }

    /// Adds V at a tick and returns ΔV since the last one (0 at the first). An `excluded` tick
    /// (a jump of the desired trajectory) moves V without counting as an increase.
    pub fn add(&mut self, v: f64, excluded: bool) -> f64 {
        self.first.get_or_insert(v);
        let increase = self.previous.map_or(0.0, |p| v - p);
        if let Some(previous) = self.previous {
            if excluded {
                self.excluded += 1;
            } else {
                let relative = increase / previous.abs().max(f64::MIN_POSITIVE);
                self.max_relative = self.max_relative.max(relative);
                self.max_absolute = self.max_absolute.max(increase);
                self.increases += usize::from(relative > self.tolerance);
            }
        }
        self.previous = Some(v);
        increase
    }

    pub fn finish(&self) -> Option<LyapunovMetrics> {
        Some(LyapunovMetrics {
            max_increase: self.max_relative,
            max_absolute_increase: self.max_absolute,
            increases: self.increases,
            excluded_ticks: self.excluded,
            initial: self.first?,
            final_value: self.previous?,
        })
    }
}
