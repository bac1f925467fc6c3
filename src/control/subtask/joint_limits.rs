//! Joint-limit avoidance: β = 1 − (1/n) Σ (2(θᵢ − θ̄ᵢ)/(θᵢ,max − θᵢ,min))², θ̄ the mid-range; 1 at
//! mid-range, 1 − 1/n with one joint on a limit.

use std::sync::Arc;

use nalgebra::RealField;
use serde::Deserialize;

use super::{Measure, Objective, SubTaskConfig, SubTaskKind, TrueArm};
use crate::config::{KeyErrors, KindTable, ScenarioError};
use crate::robot::Chain;
use crate::robot::spatial::lift;

/// `[sub_task] kind = "joint-limits"` (no keys of its own).
pub struct JointLimitsKind;

/// The measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoKeys {}

impl SubTaskKind for JointLimitsKind {
    fn name(&self) -> &str {
        "joint-limits"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn SubTaskConfig>, ScenarioError> {
        let NoKeys {} = table.parse()?;
        Ok(Arc::new(JointLimits))
    }
}

impl SubTaskConfig for JointLimits {
    fn objective(&self, _: &Chain, _: &dyn KeyErrors) -> Result<Objective, ScenarioError> {
        Ok(Objective::new(*self))
    }
}

impl Measure for JointLimits {
    fn name(&self) -> &str {
        "joint-limits"
    }

    crate::measure_beta!(|self, chain, q| beta(chain, q));

    /// The same measure with the plant's joint ranges.
    fn true_beta(&self, arm: &TrueArm, chain: &Chain) -> f64 {
        let mut with_plant_ranges = chain.clone();
        with_plant_ranges.set_position_limits(&arm.ranges);
        beta(&with_plant_ranges, &arm.q)
    }
}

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
