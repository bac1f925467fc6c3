//! `friction_scale`: multiplies `[plant.friction]`'s scale.

use crate::scenario::{CampaignContext, DrawRule, Draws, RandomizedQuantity, Scenario};

pub struct FrictionScale;

impl RandomizedQuantity for FrictionScale {
    fn key(&self) -> &'static str {
        "friction_scale"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Factor
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.friction).then_some("a [plant.friction] law")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, _: usize, draws: &mut Draws<'_>) {
        if let (Some(law), Some(&s)) = (scenario.plant.friction.as_mut(), draws.take(1).first()) {
            *law = law.scaled(s);
        }
    }
}
