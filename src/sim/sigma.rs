//! Monitoring Remark 1's σ_min(J) without an eigen-solve at every tick.
//!
//! Weyl's inequality bounds how far a singular value can move: |σ_min(J) − σ_min(J₀)| ≤ ‖J − J₀‖₂
//! ≤ ‖J − J₀‖_F. So after one exact evaluation at J₀, σ_min(J) ≥ σ_min(J₀) − ‖J − J₀‖_F, for the
//! cost of 42 subtractions. The monitor evaluates exactly (a symmetric eigen-solve of JJᵀ) only
//! when that bound cannot rule out a new running minimum or a value below the threshold δ; on
//! every other tick σ_min is provably at least both, and the bound is reported instead. The
//! running minimum, the first time below δ and every crossing of δ are therefore the same as
//! with an exact evaluation at every tick.

use crate::robot::{Jacobian, smallest_singular_value};

/// Relative allowance for the eigen-solver's rounding in the bound.
const ROUNDING: f64 = 1e-12;

pub struct SigmaMonitor {
    threshold: f64,
    anchor: Option<Jacobian<f64>>,
    anchor_sigma: f64,
    anchor_scale: f64,
    minimum: f64,
    exact_evaluations: usize,
}

impl SigmaMonitor {
    /// A monitor for the threshold δ (`[criteria] min_sigma`).
    pub fn new(threshold: f64) -> Self {
        Self {
            threshold,
            anchor: None,
            anchor_sigma: 0.0,
            anchor_scale: 0.0,
            minimum: f64::INFINITY,
            exact_evaluations: 0,
        }
    }

    /// σ_min(J), exactly when `exact` is asked for or when it could be a new minimum or below
    /// the threshold; otherwise a lower bound of it that is at least the running minimum and the
    /// threshold.
    pub fn observe(&mut self, jacobian: &Jacobian<f64>, exact: bool) -> f64 {
        if !exact && let Some(anchor) = &self.anchor {
            // Both column-major and contiguous: slices, not the matrices' strided iterators.
            let distance = anchor
                .as_slice()
                .iter()
                .zip(jacobian.as_slice())
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let bound = self.anchor_sigma - distance - ROUNDING * self.anchor_scale;
            if bound >= self.minimum && bound >= self.threshold {
                return bound;
            }
        }
        let sigma = smallest_singular_value(jacobian);
        self.exact_evaluations += 1;
        self.anchor_sigma = sigma;
        self.anchor_scale = jacobian.norm();
        match &mut self.anchor {
            Some(anchor) if anchor.shape() == jacobian.shape() => anchor.copy_from(jacobian),
            slot => *slot = Some(jacobian.clone()),
        }
        self.minimum = self.minimum.min(sigma);
        sigma
    }

    /// How many observations needed the eigen-solve.
    pub fn exact_evaluations(&self) -> usize {
        self.exact_evaluations
    }
}
