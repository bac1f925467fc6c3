//! `initial_offset_scale`: multiplies the length of `[initial] offset_position`.

use crate::scenario::{CampaignContext, DrawRule, Draws, RandomizedQuantity, Scenario};

pub struct InitialOffsetScale;

impl RandomizedQuantity for InitialOffsetScale {
    fn key(&self) -> &'static str {
        "initial_offset_scale"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Factor
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.has_initial_offset()).then_some("an [initial] offset_position")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, _: usize, draws: &mut Draws<'_>) {
        if let (Some(offset), Some(&s)) = (scenario.initial.offset.as_mut(), draws.take(1).first())
        {
            offset.position *= s;
        }
    }
}
