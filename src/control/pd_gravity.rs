//! A task-space PD through the Jacobian transpose plus the nominal gravity torque:
//!
//! τ = Jᵀ(K_p e + K_d ė) + Ĝ + N w,
//!
//! with N = I − J⁺J and w from [`NullSpaceInput`] read as a torque (damping of the self-motion,
//! or a sub-task). No model of inertia, Coriolis or friction: what the others have to beat.

use nalgebra::DVector;

use super::pose_error::PoseErrorTracker;
use super::subtask::SubTask;
use super::task_space::{NullSpaceInput, TaskSpaceGains, TaskSpaceTick};
use super::{ControlError, Controller, TickOutput};
use crate::robot::Chain;
use crate::trajectory::DesiredState;

/// The PD-plus-gravity controller with its nominal model φ₀ (for Ĝ only).
pub struct PdGravityController {
    chain: Chain,
    nominal: DVector<f64>,
    gains: TaskSpaceGains,
    null_space: NullSpaceInput,
    pose: PoseErrorTracker,
}

impl PdGravityController {
    pub fn new(chain: Chain, gains: TaskSpaceGains, null_space: NullSpaceInput) -> Self {
        Self {
            nominal: chain.nominal_parameters(),
            chain,
            gains,
            null_space,
            pose: PoseErrorTracker::default(),
        }
    }
}

impl Controller for PdGravityController {
    fn kind(&self) -> &'static str {
        "pd-gravity"
    }

    fn chain(&self) -> &Chain {
        &self.chain
    }

    fn sub_task(&self) -> Option<&SubTask> {
        self.null_space.sub_task()
    }

    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        _dt: f64,
    ) -> Result<TickOutput, ControlError> {
        let task = TaskSpaceTick::at(&self.chain, &mut self.pose, t, q, qd, desired)?;
        let (w, sub_task) = self.null_space.evaluate(&self.chain, &task.geometry, q, qd);
        let wrench = self.gains.kp.component_mul(&task.error)
            + self.gains.kd.component_mul(&task.error_rate);
        let torque = task.geometry.kin.jacobian.tr_mul(&wrench)
            + self.chain.gravity_torque(q, &self.nominal)
            + &task.geometry.projector * w;
        Ok(task.output(torque, qd, sub_task))
    }
}
