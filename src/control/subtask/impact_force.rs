//! Impact-force bounding along a unit direction u: β = uᵀ J_p M₀⁻¹ J_pᵀ u, the inverse of the
//! effective mass the arm presents along u (Walker 1994; Khatib 1995). M₀ is the mass matrix of
//! the URDF's nominal inertias: larger β, a lighter arm along u, a smaller impact force.

use nalgebra::{DVector, RealField, Vector3};
use num_dual::{Dual64, HyperDual64};

use super::BetaDerivatives;
use crate::robot::Chain;
use crate::robot::spatial::lift_vector;

pub fn beta<T: RealField + Copy>(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[T],
) -> T {
    let kin = chain.kinematics(q);
    let u = lift_vector::<T>(direction);
    let jp = kin.jacobian.fixed_rows::<3>(0);
    let jtu: DVector<T> = jp.tr_mul(&u);
    let m = chain.mass_matrix(q, nominal);
    match m.cholesky() {
        Some(c) => jtu.dot(&c.solve(&jtu)),
        None => T::zero(),
    }
}

/// β and ∇β analytically. With w = J_pᵀu and x = M₀⁻¹w, β = wᵀx and
/// ∂β/∂θᵢ = 2(∂J_p/∂θᵢ x)·u − xᵀ(∂M₀/∂θᵢ)x, where column c of ∂J_p/∂θᵢ is zᵢ × (z_c × (p − o_c))
/// for i ≤ c and z_c × (zᵢ × (p − oᵢ)) for i > c, and xᵀ(∂M₀/∂θᵢ)x = 2[(Ṁ₀x)ᵢ − c(θ, x)ᵢ]: Ṁ₀
/// along x (a dual-number pass of M₀x) minus the Coriolis/centripetal torque at velocity x, from
/// ½∂(xᵀM₀x)/∂θ = Ṁ₀x − c(θ, x). `None` if M₀ is not positive definite.
fn beta_and_gradient(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[Dual64],
) -> Option<(Dual64, DVector<Dual64>)> {
    type T = Dual64;
    let n = q.len();
    let kin = chain.kinematics(q);
    let u = lift_vector::<T>(direction);
    let w: DVector<T> = kin.jacobian.fixed_rows::<3>(0).tr_mul(&u);
    let x = chain.mass_matrix(q, nominal).cholesky()?.solve(&w);
    let beta = w.dot(&x);
    // Ṁ₀x along x: M₀(θ + εx)x, differentiated in ε.
    // Hyper-dual numbers carry both directions: ε₁ along x (for Ṁ₀x), ε₂ along time (θ̇, ẋ).
    let along: Vec<HyperDual64> = q
        .iter()
        .zip(x.iter())
        .map(|(a, v)| HyperDual64::new(a.re, v.re, a.eps, v.eps))
        .collect();
    let x_h: Vec<HyperDual64> = x
        .iter()
        .map(|v| HyperDual64::new(v.re, 0.0, v.eps, 0.0))
        .collect();
    let m_x = chain.mass_times(&along, &x_h, nominal);
    let m_dot_x: Vec<T> = m_x
        .iter()
        .map(|d| Dual64::new(d.eps1, d.eps1eps2))
        .collect();
    let coriolis = chain.coriolis_times(q, x.as_slice(), x.as_slice(), nominal);
    let lever: Vec<Vector3<T>> = (0..n).map(|k| kin.tip_position - kin.origins[k]).collect();
    let two = Dual64::from_re(2.0);
    let gradient = DVector::from_fn(n, |i, _| {
        let zi = kin.axes[i];
        let mut dj_x = Vector3::<T>::zeros();
        for c in 0..n {
            let column = if i <= c {
                zi.cross(&kin.axes[c].cross(&lever[c]))
            } else {
                kin.axes[c].cross(&zi.cross(&lever[i]))
            };
            dj_x += column * x[c];
        }
        two * dj_x.dot(&u) - two * (m_dot_x[i] - coriolis[i])
    });
    Some((beta, gradient))
}

/// β, ∇β and ∇²βθ̇ in one dual-number evaluation of the analytic gradient along θ̇.
pub fn derivatives(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[f64],
    qd: &[f64],
) -> Option<BetaDerivatives> {
    let along: Vec<Dual64> = q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
    let (beta, gradient) = beta_and_gradient(chain, nominal, direction, &along)?;
    Some(BetaDerivatives {
        beta: beta.re,
        gradient: gradient.map(|g| g.re),
        hessian_times_velocity: gradient.map(|g| g.eps),
    })
}
