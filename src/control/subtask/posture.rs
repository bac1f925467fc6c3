//! Posture preference (common in practice, not in the paper): β = 1 − (1/n) Σ ((θᵢ − θ*ᵢ)/rᵢ)²,
//! θ* the preferred configuration and rᵢ the joint's range (2π for a continuous joint).

use std::sync::Arc;

use nalgebra::RealField;
use serde::Deserialize;
use toml::Spanned;

use super::{Measure, Objective, SubTaskConfig, SubTaskKind, TrueArm};
use crate::config::{KeyErrors, KindTable, ScenarioError};
use crate::robot::Chain;
use crate::robot::spatial::lift;

/// `[sub_task] kind = "posture"`, with `target`: the preferred configuration, rad.
pub struct PostureKind;

/// The measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    pub target: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPosture {
    target: Option<Spanned<Vec<f64>>>,
}

impl SubTaskKind for PostureKind {
    fn name(&self) -> &str {
        "posture"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn SubTaskConfig>, ScenarioError> {
        let raw: RawPosture = table.parse()?;
        let Some(target) = raw.target else {
            return Err(table.error(
                table.selector_span(),
                "sub_task.target",
                "is required for kind = \"posture\"",
            ));
        };
        if target.get_ref().iter().any(|x| !x.is_finite()) {
            return Err(table.error(
                target.span(),
                "sub_task.target",
                "needs finite joint angles",
            ));
        }
        Ok(Arc::new(Posture {
            target: target.into_inner(),
        }))
    }
}

impl SubTaskConfig for Posture {
    fn objective(&self, chain: &Chain, errors: &dyn KeyErrors) -> Result<Objective, ScenarioError> {
        let n = chain.dof();
        if self.target.len() != n {
            return Err(errors.error_at(
                "sub_task.target",
                format!("has {} angles; the arm has {n} joints", self.target.len()),
            ));
        }
        Ok(Objective::new(self.clone()))
    }
}

impl Measure for Posture {
    fn name(&self) -> &str {
        "posture"
    }

    crate::measure_beta!(|self, chain, q| beta(chain, &self.target, q));

    /// The same measure with the plant's joint ranges.
    fn true_beta(&self, arm: &TrueArm, chain: &Chain) -> f64 {
        let mut with_plant_ranges = chain.clone();
        with_plant_ranges.set_position_limits(&arm.ranges);
        beta(&with_plant_ranges, &self.target, &arm.q)
    }
}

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
