//! The right pseudo-inverse J⁺ = Jᵀ(JJᵀ)⁻¹ (15), the null-space projector N = I − J⁺J (18) and
//! σ_min(J) for Remark 1.
//!
//! J⁺ comes from a Cholesky solve of JJᵀ, chosen on evidence (`tests/pseudo_inverse.rs`, figures
//! in docs/reports.md): its residual |J J⁺ − I| stays below 1e-10 down to σ_min(J) ≈ 1e-3, more than a
//! decade inside Remark 1's default δ = 0.02, and it is the cheapest; a QR factorisation of Jᵀ
//! holds to σ_min ≈ 1e-6, which no run that meets its σ criterion needs. Below 1e-10 the residual
//! check refuses J.

use nalgebra::{DMatrix, Dyn, Matrix, Matrix6, OMatrix, RealField, Storage, U6};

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
    let mut pinv = PseudoInverse::zeros(j.ncols());
    let mut scratch = j.clone();
    pseudo_inverse_into(j, &mut pinv, &mut scratch)?;
    Ok(pinv)
}

/// [`pseudo_inverse`] into `out` (n×6), with `scratch` (6×n) for (J⁺)ᵀ, which it holds on
/// success: no allocation once both have their shapes. Both are unspecified on error.
pub fn pseudo_inverse_into<T: RealField + Copy>(
    j: &Jacobian<T>,
    out: &mut PseudoInverse<T>,
    scratch: &mut Jacobian<T>,
) -> Result<(), SingularJacobian> {
    let jjt = gram(j);
    let largest = (0..6).map(|i| jjt[(i, i)]).fold(T::zero(), |a, b| a.max(b));
    let cholesky = jjt.cholesky().ok_or(SingularJacobian)?;
    let l = cholesky.l_dirty();
    let smallest_pivot = (0..6)
        .map(|i| l[(i, i)] * l[(i, i)])
        .fold(largest, |a, b| a.min(b));
    if smallest_pivot <= largest * T::from_subset(&SINGULAR_PIVOT) {
        return Err(SingularJacobian);
    }
    if scratch.shape() != j.shape() {
        *scratch = j.clone();
    } else {
        scratch.copy_from(j);
    }
    cholesky.solve_mut(scratch);
    if out.nrows() != j.ncols() {
        *out = PseudoInverse::zeros(j.ncols());
    }
    scratch.transpose_to(out);
    // J J⁺ − I, as a sum of outer products (a dynamic-size matrix product would allocate).
    // J⁺'s row k is column k of (J⁺)ᵀ, left in `scratch`: contiguous, unlike `out`'s rows.
    let residual = (0..j.ncols()).fold(-Matrix6::identity(), |acc, k| {
        acc + j.fixed_view::<6, 1>(0, k) * scratch.fixed_view::<6, 1>(0, k).transpose()
    });
    let tolerance = T::from_subset(&RIGHT_INVERSE_TOLERANCE);
    if !residual.as_slice().iter().all(|x| x.abs() <= tolerance) {
        return Err(SingularJacobian);
    }
    Ok(())
}

/// N = Iₙ − J⁺J (18): symmetric, idempotent, J N = 0.
pub fn null_space_projector<T: RealField + Copy>(
    j: &Jacobian<T>,
    j_pinv: &PseudoInverse<T>,
) -> DMatrix<T> {
    let n = j.ncols();
    let mut out = DMatrix::zeros(n, n);
    null_space_projector_into(j, &j_pinv.transpose(), &mut out);
    out
}

/// [`null_space_projector`] into an n×n matrix (resized if needed) from (J⁺)ᵀ = (JJᵀ)⁻¹J, as
/// [`pseudo_inverse_into`] leaves it in its scratch: entry (r, c) is δ_rc − J_rᵀ(JJᵀ)⁻¹J_c, the
/// dot product of two contiguous 6-vectors, symmetric in r and c, so each pair is formed once
/// and N is exactly symmetric. Allocates nothing once `out` has its shape.
pub fn null_space_projector_into<T: RealField + Copy>(
    j: &Jacobian<T>,
    j_pinv_transposed: &Jacobian<T>,
    out: &mut DMatrix<T>,
) {
    let n = j.ncols();
    if out.shape() != (n, n) {
        *out = DMatrix::zeros(n, n);
    }
    let entries = out.as_mut_slice();
    for (c, column) in j.as_slice().chunks_exact(6).enumerate() {
        for (r, row) in j_pinv_transposed
            .as_slice()
            .chunks_exact(6)
            .enumerate()
            .take(c + 1)
        {
            let product = row
                .iter()
                .zip(column)
                .fold(T::zero(), |acc, (&a, &b)| acc + a * b);
            let value = if r == c { T::one() } else { T::zero() } - product;
            entries[c * n + r] = value;
            entries[r * n + c] = value;
        }
    }
}

/// JJᵀ as Σ_c J_c J_cᵀ: a 6×6 result with no heap temporary. Each product J_ic J_jc is formed
/// once for i ≤ j and mirrored (the same number either way round, so JJᵀ is exactly symmetric).
fn gram<T: RealField + Copy, S: Storage<T, U6, Dyn>>(j: &Matrix<T, U6, Dyn, S>) -> Matrix6<T> {
    let mut out = Matrix6::zeros();
    for column in j.column_iter() {
        let c: [T; 6] = std::array::from_fn(|i| column[i]);
        for col in 0..6 {
            for row in col..6 {
                out[(row, col)] += c[row] * c[col];
            }
        }
    }
    for col in 0..6 {
        for row in col + 1..6 {
            out[(col, row)] = out[(row, col)];
        }
    }
    out
}

/// The smallest singular value of J (a 6×n matrix, or a view of one): √λ_min(JJᵀ), from
/// [`super::eigen::smallest_symmetric_eigenvalue6`]. NaN when J holds a non-finite entry.
pub fn smallest_singular_value<S: Storage<f64, U6, Dyn>>(j: &Matrix<f64, U6, Dyn, S>) -> f64 {
    super::eigen::smallest_symmetric_eigenvalue6(&gram(j)).map_or(f64::NAN, |l| l.max(0.0).sqrt())
}
