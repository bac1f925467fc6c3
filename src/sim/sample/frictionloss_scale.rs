//! `frictionloss_scale`: multiplies each arm joint's Coulomb friction loss (dof_frictionloss), one draw per joint.

use super::scale_arm_dofs;
use crate::mujoco::{Arm, Model};
use crate::scenario::{DrawRule, Draws, RandomizedQuantity};

pub struct FrictionlossScale;

impl RandomizedQuantity for FrictionlossScale {
    fn key(&self) -> &'static str {
        "frictionloss_scale"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Factor
    }

    fn perturb_model(
        &self,
        model: &mut Model,
        arm: &Arm,
        _: &[usize],
        draws: &mut Draws<'_>,
    ) -> bool {
        let factors = draws.take(arm.dof());
        scale_arm_dofs(model.dof_frictionloss_mut(), arm, &factors);
        false
    }
}
