//! `initial_offset_direction`: turns `[initial] offset_position` to a direction uniform on the
//! sphere, keeping its length.

use nalgebra::Vector3;

use crate::scenario::{CampaignContext, DrawRule, Draws, RandomizedQuantity, Scenario};

pub struct InitialOffsetDirection;

impl RandomizedQuantity for InitialOffsetDirection {
    fn key(&self) -> &'static str {
        "initial_offset_direction"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Direction
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.has_initial_offset()).then_some("an [initial] offset_position")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, _: usize, draws: &mut Draws<'_>) {
        let direction = draws.take(1);
        if let (Some(offset), &[x, y, z]) = (scenario.initial.offset.as_mut(), &direction[..]) {
            offset.position = Vector3::new(x, y, z) * offset.position.norm();
        }
    }
}
