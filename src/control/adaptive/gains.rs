//! Gains and options of the tracking law.

use nalgebra::{DVector, Vector3};
use serde::Serialize;

use crate::robot::parameters::PARAMS_PER_JOINT;

/// Positive-definite diagonal gains of (29)–(32).
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// K₁, position error gain of u_d (32).
    pub k1: Vector3<f64>,
    /// K₂, orientation error gain of u_d (32).
    pub k2: Vector3<f64>,
    /// K_r, the filtered-error gain of τ (29), one per joint.
    pub kr: DVector<f64>,
    /// Γ, the adaptation gain of (30), one per entry of φ.
    pub gamma: DVector<f64>,
}

/// Which Λ of (33) the law uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LambdaConvention {
    /// Λ = blockdiag(I₃, −R_dᵀ): the verified correction; the closed loop converges.
    Corrected,
    /// Λ = blockdiag(−I₃, R_dᵀ) as printed in the paper; kept to show that it fails.
    AsPrinted,
}

impl LambdaConvention {
    /// Both conventions differ by an overall sign of Λ.
    pub(crate) fn sign(self) -> f64 {
        match self {
            Self::Corrected => 1.0,
            Self::AsPrinted => -1.0,
        }
    }
}

/// How u̇_d, needed by the regressor Y(θ, θ̇, u_d, u̇_d) (34), is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UdDotMethod {
    /// Exactly, from θ, θ̇ and the trajectory's derivatives (u_d depends on θ and t only).
    Exact,
    /// A backward difference of u_d between control ticks, for comparison.
    BackwardDifference,
}

/// Γ by kind of parameter: every joint's block of φ shares these five.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GammaByKind {
    pub mass: f64,
    pub first_moment: f64,
    pub inertia: f64,
    pub viscous: f64,
    pub armature: f64,
}

impl GammaByKind {
    /// Γ laid out like φ for `n` joints (the layout of `robot::parameters`).
    pub fn per_parameter(&self, n: usize) -> DVector<f64> {
        let block = [
            self.mass,
            self.first_moment,
            self.first_moment,
            self.first_moment,
            self.inertia,
            self.inertia,
            self.inertia,
            self.inertia,
            self.inertia,
            self.inertia,
            self.viscous,
            self.armature,
        ];
        DVector::from_iterator(PARAMS_PER_JOINT * n, (0..n).flat_map(|_| block))
    }
}
