//! Impact-force bounding along a unit direction u: β = uᵀ J_p M₀⁻¹ J_pᵀ u, the inverse of the
//! effective mass the arm presents along u (Walker 1994; Khatib 1995). M₀ is the mass matrix of
//! the URDF's nominal inertias: larger β, a lighter arm along u, a smaller impact force.

use nalgebra::{Cholesky, DMatrix, DVector, RealField, Vector3};
use num_dual::{Dual64, HyperDual64};

use super::BetaDerivatives;
use crate::robot::spatial::lift_vector;
use crate::robot::{Chain, PerJoint};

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

/// The storage β's derivatives need: M₀ and x = M₀⁻¹J_pᵀu in dual numbers.
#[derive(Debug, Clone)]
pub struct ImpactForceWorkspace {
    mass: DMatrix<Dual64>,
    x: DVector<Dual64>,
}

impl ImpactForceWorkspace {
    pub fn new(n: usize) -> Self {
        Self {
            mass: DMatrix::from_element(n, n, Dual64::from_re(0.0)),
            x: DVector::from_element(n, Dual64::from_re(0.0)),
        }
    }
}

/// β and ∇β analytically. With w = J_pᵀu and x = M₀⁻¹w, β = wᵀx and
/// ∂β/∂θᵢ = 2(∂J_p/∂θᵢ x)·u − xᵀ(∂M₀/∂θᵢ)x, where column c of ∂J_p/∂θᵢ is zᵢ × (z_c × (p − o_c))
/// for i ≤ c and z_c × (zᵢ × (p − oᵢ)) for i > c, and xᵀ(∂M₀/∂θᵢ)x = 2[(Ṁ₀x)ᵢ − c(θ, x)ᵢ]: Ṁ₀
/// along x (a dual-number pass of M₀x) minus the Coriolis/centripetal torque at velocity x, from
/// ½∂(xᵀM₀x)/∂θ = Ṁ₀x − c(θ, x). `gradient` gets ∇β; `None` if M₀ is not positive definite.
/// Allocates nothing once `ws` has its shapes (a failed factorisation drops M₀'s storage).
fn beta_and_gradient(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[Dual64],
    ws: &mut ImpactForceWorkspace,
    gradient: &mut [Dual64],
) -> Option<Dual64> {
    type T = Dual64;
    let n = q.len();
    let kin = chain.frames(q);
    let u = lift_vector::<T>(direction);
    let w: PerJoint<T> = (0..n).map(|i| kin.jacobian_column(i).0.dot(&u)).collect();
    chain.mass_matrix_into(q, nominal, &mut ws.mass);
    let mass = std::mem::replace(&mut ws.mass, DMatrix::zeros(0, 0));
    let cholesky = Cholesky::new(mass)?;
    ws.x.as_mut_slice().copy_from_slice(&w);
    cholesky.solve_mut(&mut ws.x);
    ws.mass = cholesky.unpack_dirty();
    let x = &ws.x;
    let beta = w
        .iter()
        .zip(x.iter())
        .fold(T::from_re(0.0), |acc, (a, b)| acc + *a * *b);
    // Ṁ₀x along x: M₀(θ + εx)x, differentiated in ε.
    // Hyper-dual numbers carry both directions: ε₁ along x (for Ṁ₀x), ε₂ along time (θ̇, ẋ).
    let along: PerJoint<HyperDual64> = q
        .iter()
        .zip(x.iter())
        .map(|(a, v)| HyperDual64::new(a.re, v.re, a.eps, v.eps))
        .collect();
    let x_h: PerJoint<HyperDual64> = x
        .iter()
        .map(|v| HyperDual64::new(v.re, 0.0, v.eps, 0.0))
        .collect();
    let mut m_x: PerJoint<HyperDual64> = x_h.clone();
    chain.mass_times_into(&along, &x_h, nominal, &mut m_x);
    let mut coriolis: PerJoint<T> = w.clone();
    chain.coriolis_times_into(q, x.as_slice(), x.as_slice(), nominal, &mut coriolis);
    let two = Dual64::from_re(2.0);
    for (i, out) in gradient.iter_mut().enumerate() {
        let zi = kin.axes[i];
        let mut dj_x = Vector3::<T>::zeros();
        for c in 0..n {
            let column = if i <= c {
                zi.cross(&kin.axes[c].cross(&kin.lever(c)))
            } else {
                kin.axes[c].cross(&zi.cross(&kin.lever(i)))
            };
            dj_x += column * x[c];
        }
        let m_dot_x = Dual64::new(m_x[i].eps1, m_x[i].eps1eps2);
        *out = two * dj_x.dot(&u) - two * (m_dot_x - coriolis[i]);
    }
    Some(beta)
}

/// β, ∇β and ∇²βθ̇ into `out`, in one dual-number evaluation of the analytic gradient along θ̇;
/// false if M₀ is not positive definite.
pub fn derivatives_into(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[f64],
    qd: &[f64],
    ws: &mut ImpactForceWorkspace,
    out: &mut BetaDerivatives,
) -> bool {
    let along: PerJoint<Dual64> = q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
    let mut gradient = along.clone();
    let Some(beta) = beta_and_gradient(chain, nominal, direction, &along, ws, &mut gradient) else {
        return false;
    };
    out.set(beta.re, &gradient);
    true
}
