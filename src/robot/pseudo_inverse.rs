//! The right pseudo-inverse J⁺ = Jᵀ(JJᵀ)⁻¹ (15), the null-space projector N = I − J⁺J (18) and
//! σ_min(J) for Remark 1.

use nalgebra::{DMatrix, Dyn, Matrix6, OMatrix, RealField, U6};

use super::kinematics::Jacobian;

/// J⁺, an n×6 matrix.
pub type PseudoInverse<T> = OMatrix<T, Dyn, U6>;

/// J has lost rank (JJᵀ is not positive definite): Remark 1 fails.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the Jacobian is singular: J·Jᵀ is not positive definite")]
pub struct SingularJacobian;

/// Smallest Cholesky pivot of JJᵀ, relative to its largest diagonal entry, below which J is
/// treated as singular (the solve would only amplify rounding).
const SINGULAR_PIVOT: f64 = 1e-14;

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
    Ok(cholesky.solve(j).transpose())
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
