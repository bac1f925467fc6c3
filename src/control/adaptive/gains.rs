//! Gains and options of the tracking law.

use nalgebra::{DVector, Vector3};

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
