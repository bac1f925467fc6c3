//! Potential-energy bounding: β = P_max − P(θ), P = Σ mᵢ g₀ z_cᵢ(θ) with the URDF's nominal
//! masses and centres of mass; ∇P = G(θ), the gravity torque.

use nalgebra::RealField;

use crate::robot::spatial::{lift, lift_vector};
use crate::robot::{Chain, Frames};

/// P(θ) = −Σ mᵢ g·p_cᵢ(θ) (= Σ mᵢ g₀ z_cᵢ for gravity (0, 0, −g₀)).
pub fn potential<T: RealField + Copy>(chain: &Chain, q: &[T]) -> T {
    let mut kin = Frames::empty();
    chain.frames_into(q, &mut kin);
    potential_at(chain, &kin)
}

/// P at the configuration whose joint frames are `kin` (a tick's own frames, not recomputed).
pub fn potential_at<T: RealField + Copy>(chain: &Chain, kin: &Frames<T>) -> T {
    let g = lift_vector::<T>(&chain.gravity());
    (0..chain.dof()).fold(T::zero(), |acc, i| {
        let link = chain.link_inertia(i);
        let com = kin.origins[i] + kin.rotations[i] * lift_vector::<T>(&link.com);
        acc - g.dot(&com) * lift(link.mass)
    })
}

pub fn beta<T: RealField + Copy>(chain: &Chain, p_max: f64, q: &[T]) -> T {
    lift::<T>(p_max) - potential(chain, q)
}
