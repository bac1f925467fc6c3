//! Posture preference (common in practice, not in the paper): β = 1 − (1/n) Σ ((θᵢ − θ*ᵢ)/rᵢ)²,
//! θ* the preferred configuration and rᵢ the joint's range (2π for a continuous joint).

use nalgebra::RealField;

use crate::robot::Chain;
use crate::robot::spatial::lift;

pub fn beta<T: RealField + Copy>(chain: &Chain, target: &[f64], q: &[T]) -> T {
    let n = q.len() as f64;
    let sum = chain.joints().iter().zip(target).zip(q).fold(
        T::zero(),
        |acc, ((joint, &star), &theta)| {
            let range = if joint.lower.is_finite() && joint.upper.is_finite() {
                joint.upper - joint.lower
            } else {
                std::f64::consts::TAU
            };
            let d = (theta - lift(star)) * lift(1.0 / range);
            acc + d * d
        },
    );
    T::one() - sum / lift(n)
}
