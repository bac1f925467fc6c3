//! Resolved-acceleration computed torque on the URDF's nominal model:
//!
//! a = J⁺(ẍ_d + K_d ė + K_p e − J̇θ̇) + N w,  τ = M̂ a + V̂_m θ̇ + Ĝ + F̂_d θ̇,
//!
//! with N = I − J⁺J and w from [`NullSpaceInput`] (damping of the self-motion, or a sub-task).
//! With a perfect model the end effector obeys ë + K_d ė + K_p e = 0 exactly (J N = 0).

use nalgebra::DVector;

use super::pose_error::PoseErrorTracker;
use super::subtask::SubTask;
use super::task_space::{NullSpaceInput, TaskSpaceGains, TaskSpaceTick};
use super::{ControlError, Controller, TickOutput};
use crate::robot::Chain;
use crate::trajectory::DesiredState;

/// The computed-torque controller with its nominal model φ₀.
pub struct ComputedTorqueController {
    chain: Chain,
    nominal: DVector<f64>,
    gains: TaskSpaceGains,
    null_space: NullSpaceInput,
    pose: PoseErrorTracker,
}

impl ComputedTorqueController {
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

impl Controller for ComputedTorqueController {
    fn kind(&self) -> &'static str {
        "computed-torque"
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
        let acceleration = &task.geometry.pinv * (task.acceleration(&self.gains) - task.j_dot_qd)
            + &task.geometry.projector * w;
        let torque = self
            .chain
            .inverse_dynamics(q, qd, qd, acceleration.as_slice(), &self.nominal);
        Ok(task.output(torque, qd, sub_task))
    }
}
