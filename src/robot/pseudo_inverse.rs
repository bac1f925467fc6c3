//! The right pseudo-inverse J⁺ = Jᵀ(JJᵀ)⁻¹ (15), the null-space projector N = I − J⁺J (18) and
//! σ_min(J) for Remark 1.
//!
//! J⁺ comes from a Cholesky solve of JJᵀ, chosen on evidence (`tests/pseudo_inverse.rs`, figures
//! in the README): its residual |J J⁺ − I| stays below 1e-10 down to σ_min(J) ≈ 1e-3, more than a
//! decade inside Remark 1's default δ = 0.02, and it is the cheapest; a QR factorisation of Jᵀ
//! holds to σ_min ≈ 1e-6, which no run that meets its σ criterion needs. Below 1e-10 the residual
//! check refuses J.

use nalgebra::{DMatrix, Dyn, Matrix6, OMatrix, RealField, U6};

use super::kinematics::Jacobian;

/// J⁺, an n×6 matrix.
pub type PseudoInverse<T> = OMatrix<T, Dyn, U6>;

/// J has lost rank, or is so close to it that J J⁺ = I no longer holds to 1e-10: Remark 1 fails.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the Jacobian is singular: J J⁺ = I no longer holds to 1e-10")]
pub struct SingularJacobian;

/// Smallest Cholesky pivot of JJᵀ, relative to its largest diagonal entry, below which the
/// factorisation itself is meaningless.
const SINGULAR_PIVOT: f64 = 1e-14;

/// Largest |J J⁺ − I| entry accepted. Solving with JJᵀ squares J's condition number κ, so the
/// residual grows like 1e-16 κ²; past this the pseudo-inverse cannot be trusted and J counts as
/// singular (Cholesky pivots overestimate λ_min(JJᵀ), so they cannot tell). The check costs one
/// 6 × n × 6 product.
pub const RIGHT_INVERSE_TOLERANCE: f64 = 1e-10;

/// J⁺ = Jᵀ(JJᵀ)⁻¹ through a Cholesky solve of JJᵀ X = J, X = (J⁺)ᵀ (15).
pub fn pseudo_inverse<T: RealField + Copy>(
    j: &Jacobian<T>,
) -> Result<PseudoInverse<T>, SingularJacobian> {
    let jjt: Matrix6<T> = j * j.transpose();
    let largest = (0..6).map(|i| jjt[(i, i)]).fold(T::zero(), |a, b| a.max(b));
    let cholesky = jjt.cholesky().ok_or(SingularJacobian)?;
    let l = cholesky.l_dirty();
    let smallest_pivot = (0..6)
        .map(|i| l[(i, i)] * l[(i, i)])
        .fold(largest, |a, b| a.min(b));
    if smallest_pivot <= largest * T::from_subset(&SINGULAR_PIVOT) {
        return Err(SingularJacobian);
    }
    let pinv: PseudoInverse<T> = cholesky.solve(j).transpose();
    let residual: Matrix6<T> = j * &pinv - Matrix6::identity();
    let tolerance = T::from_subset(&RIGHT_INVERSE_TOLERANCE);
    if !residual.iter().all(|x| x.abs() <= tolerance) {
        return Err(SingularJacobian);
    }
    Ok(pinv)
}

/// N = Iₙ − J⁺J (18): symmetric, idempotent, J N = 0.
pub fn null_space_projector<T: RealField + Copy>(
    j: &Jacobian<T>,
    j_pinv: &PseudoInverse<T>,
) -> DMatrix<T> {
    let n = j.ncols();
    DMatrix::identity(n, n) - j_pinv * j
}

/// The smallest singular value of J: √λ_min(JJᵀ).
pub fn smallest_singular_value(j: &Jacobian<f64>) -> f64 {
    let jjt: Matrix6<f64> = j * j.transpose();
    jjt.symmetric_eigenvalues().min().max(0.0).sqrt()
}
