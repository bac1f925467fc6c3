//! Singularity avoidance: Yoshikawa's manipulability β = √det(JJᵀ).

use nalgebra::{Matrix6, RealField};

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
