//! Singularity avoidance: Yoshikawa's manipulability β = √det(JJᵀ).

use nalgebra::{DVector, Matrix6, RealField, Vector3};
use num_dual::Dual64;

use super::BetaDerivatives;
use crate::robot::Chain;

/// β = √det(JJᵀ) = Π Lᵢᵢ for the Cholesky factor L of JJᵀ (0 at a singularity).
pub fn beta<T: RealField + Copy>(chain: &Chain, q: &[T]) -> T {
    let j = chain.kinematics(q).jacobian;
    let jjt: Matrix6<T> = &j * j.transpose();
    match jjt.cholesky() {
        Some(c) => {
            let l = c.l_dirty();
            (0..6).fold(T::one(), |acc, i| acc * l[(i, i)])
        }
        None => T::zero(),
    }
}

/// β and ∇β analytically: ∂β/∂θᵢ = β ⟨(JJᵀ)⁻¹J, ∂J/∂θᵢ⟩ (from ∂ log det A = tr(A⁻¹∂A)), with the
/// geometric Jacobian's own derivative, column j of ∂J/∂θᵢ being
/// [zᵢ × (z_j × (p − o_j)); zᵢ × z_j] for i ≤ j and [z_j × (zᵢ × (p − oᵢ)); 0] for i > j.
/// `None` at a singularity.
fn beta_and_gradient<T: RealField + Copy>(chain: &Chain, q: &[T]) -> Option<(T, DVector<T>)> {
    let kin = chain.kinematics(q);
    let j = &kin.jacobian;
    let n = q.len();
    let jjt: Matrix6<T> = j * j.transpose();
    let cholesky = jjt.cholesky()?;
    let l = cholesky.l_dirty();
    let beta = (0..6).fold(T::one(), |acc, i| acc * l[(i, i)]);
    let weights = cholesky.solve(j); // (JJᵀ)⁻¹J, 6 × n
    let lever: Vec<Vector3<T>> = (0..n).map(|k| kin.tip_position - kin.origins[k]).collect();
    let gradient = DVector::from_fn(n, |i, _| {
        let zi = kin.axes[i];
        let mut sum = T::zero();
        for c in 0..n {
            let (linear, angular) = if i <= c {
                let zc = kin.axes[c];
                (zi.cross(&zc.cross(&lever[c])), zi.cross(&zc))
            } else {
                (kin.axes[c].cross(&zi.cross(&lever[i])), Vector3::zeros())
            };
            let w = weights.column(c);
            sum += w[0] * linear.x + w[1] * linear.y + w[2] * linear.z;
            sum += w[3] * angular.x + w[4] * angular.y + w[5] * angular.z;
        }
        sum * beta
    });
    Some((beta, gradient))
}

/// β, ∇β and ∇²βθ̇ in one dual-number evaluation of the analytic gradient along θ̇.
pub fn derivatives(chain: &Chain, q: &[f64], qd: &[f64]) -> Option<BetaDerivatives> {
    let along: Vec<Dual64> = q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
    let (beta, gradient) = beta_and_gradient(chain, &along)?;
    Some(BetaDerivatives {
        beta: beta.re,
        gradient: gradient.map(|g| g.re),
        hessian_times_velocity: gradient.map(|g| g.eps),
    })
}
