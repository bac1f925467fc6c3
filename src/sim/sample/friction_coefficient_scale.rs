//! `friction_coefficient_scale`: multiplies each joint's friction-law level (Gaz φ₁, or the
//! Stribeck Coulomb and stiction levels), one draw per joint.

use crate::scenario::{CampaignContext, DrawRule, Draws, RandomizedQuantity, Scenario};

pub struct FrictionCoefficientScale;

impl RandomizedQuantity for FrictionCoefficientScale {
    fn key(&self) -> &'static str {
        "friction_coefficient_scale"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Factor
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.friction).then_some("a [plant.friction] law")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, n: usize, draws: &mut Draws<'_>) {
        let levels = draws.take(n);
        if let Some(law) = scenario.plant.friction.as_mut() {
            *law = law.with_level_factors(&levels);
        }
    }
}
