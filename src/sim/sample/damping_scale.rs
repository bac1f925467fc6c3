//! `damping_scale`: multiplies each arm joint's viscous damping (dof_damping), one draw per joint.

use super::scale_arm_dofs;
use crate::mujoco::{Arm, Model};
use crate::scenario::{DrawRule, Draws, RandomizedQuantity};

pub struct DampingScale;

impl RandomizedQuantity for DampingScale {
    fn key(&self) -> &'static str {
        "damping_scale"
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
        scale_arm_dofs(model.dof_damping_mut(), arm, &factors);
        false
    }
}
