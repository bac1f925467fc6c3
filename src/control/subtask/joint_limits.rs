//! Joint-limit avoidance: β = 1 − (1/n) Σ (2(θᵢ − θ̄ᵢ)/(θᵢ,max − θᵢ,min))², θ̄ the mid-range; 1 at
//! mid-range, 1 − 1/n with one joint on a limit.

use nalgebra::RealField;

use crate::robot::Chain;
use crate::robot::spatial::lift;

pub fn beta<T: RealField + Copy>(chain: &Chain, q: &[T]) -> T {
    let n = q.len() as f64;
    let sum = chain
        .joints()
        .iter()
        .zip(q)
        .fold(T::zero(), |acc, (joint, &theta)| {
            let (lo, hi) = (joint.lower, joint.upper);
            if !(lo.is_finite() && hi.is_finite()) {
                return acc; // a continuous joint has no limit to avoid
            }
            let d = (theta - lift((lo + hi) / 2.0)) * lift(2.0 / (hi - lo));
            acc + d * d
        });
    T::one() - sum / lift(n)
}

/// The smallest distance of any joint from its nearer limit, as a fraction of its range.
pub fn minimum_margin(chain: &Chain, q: &[f64]) -> f64 {
    chain
        .joints()
        .iter()
        .zip(q)
        .filter(|(j, _)| j.lower.is_finite() && j.upper.is_finite())
        .map(|(j, &theta)| (theta - j.lower).min(j.upper - theta) / (j.upper - j.lower))
        .fold(f64::INFINITY, f64::min)
}
