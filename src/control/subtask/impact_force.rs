//! Impact-force bounding along a unit direction u: β = uᵀ J_p M₀⁻¹ J_pᵀ u, the inverse of the
//! effective mass the arm presents along u (Walker 1994; Khatib 1995). M₀ is the mass matrix of
//! the URDF's nominal inertias: larger β, a lighter arm along u, a smaller impact force.

use nalgebra::{DVector, RealField, Vector3};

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
