//! `armature_scale`: multiplies each arm joint's rotor inertia (dof_armature), one draw per joint.

use super::scale_arm_dofs;
use crate::mujoco::{Arm, Model};
use crate::scenario::{DrawRule, Draws, RandomizedQuantity};

pub struct ArmatureScale;

impl RandomizedQuantity for ArmatureScale {
    fn key(&self) -> &'static str {
        "armature_scale"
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
        scale_arm_dofs(model.dof_armature_mut(), arm, &factors);
        false
    }
}
