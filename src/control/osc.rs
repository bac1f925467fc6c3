//! Operational-space control (Khatib 1987), robosuite's `OSC_POSE` with its null-space posture,
//! on the URDF's nominal model:
//!
//! Λ_x = (J M̂⁻¹ Jᵀ)⁻¹, J̄ = M̂⁻¹ Jᵀ Λ_x (the dynamically consistent inverse),
//! τ = Jᵀ Λ_x (ẍ_d + K_d ė + K_p e − J̇θ̇) + (I − Jᵀ J̄ᵀ) M̂ w + b̂,
//!
//! with b̂ = V̂_m θ̇ + Ĝ + F̂_d θ̇ the nominal bias. This is Khatib's Jᵀ(Λ_x a + μ + p) +
//! (I − JᵀJ̄ᵀ)τ₀ with τ₀ = M̂w + b̂: the whole bias is compensated, and the null-space torque
//! M̂w (w from [`NullSpaceInput`]) cannot accelerate the end effector, since J M̂⁻¹(I − JᵀJ̄ᵀ) = 0.

use nalgebra::{DMatrix, DVector, Dyn, Matrix6, OMatrix, U6};

use super::pose_error::PoseErrorTracker;
use super::subtask::SubTask;
use super::task_space::{NullSpaceInput, TaskSpaceGains, TaskSpaceTick};
use super::{ControlError, Controller, TickOutput, singular_at};
use crate::robot::{Chain, Jacobian, SingularJacobian};
use crate::trajectory::DesiredState;

/// Λ_x = (J M⁻¹ Jᵀ)⁻¹, the operational-space inertia (Khatib 1987), from M⁻¹.
pub fn operational_space_inertia(
    jacobian: &Jacobian<f64>,
    mass_inverse: &DMatrix<f64>,
) -> Result<Matrix6<f64>, SingularJacobian> {
    let inverse: Matrix6<f64> = jacobian * mass_inverse * jacobian.transpose();
    inverse.try_inverse().ok_or(SingularJacobian)
}

/// J̄ = M⁻¹ Jᵀ Λ_x, the dynamically consistent generalised inverse of J (n × 6).
pub fn dynamically_consistent_inverse(
    jacobian: &Jacobian<f64>,
    mass_inverse: &DMatrix<f64>,
    lambda: &Matrix6<f64>,
) -> OMatrix<f64, Dyn, U6> {
    mass_inverse * jacobian.transpose() * lambda
}

/// (I − Jᵀ J̄ᵀ): maps a joint torque to the part that does not act on the end effector.
pub fn dynamically_consistent_null_space(
    jacobian: &Jacobian<f64>,
    j_bar: &OMatrix<f64, Dyn, U6>,
) -> DMatrix<f64> {
    let n = jacobian.ncols();
    DMatrix::identity(n, n) - jacobian.transpose() * j_bar.transpose()
}

/// The operational-space controller with its nominal model φ₀.
pub struct OperationalSpaceController {
    chain: Chain,
    nominal: DVector<f64>,
    gains: TaskSpaceGains,
    null_space: NullSpaceInput,
    pose: PoseErrorTracker,
}

impl OperationalSpaceController {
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

impl Controller for OperationalSpaceController {
    fn kind(&self) -> &'static str {
        "osc"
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
        let singular = |source| singular_at(&self.chain, t, q, source);
        let mass = self.chain.mass_matrix(q, &self.nominal);
        let mass_inverse = mass
            .clone()
            .cholesky()
            .ok_or_else(|| singular(SingularJacobian))?
            .inverse();
        let jacobian = &task.geometry.kin.jacobian;
        let lambda = operational_space_inertia(jacobian, &mass_inverse).map_err(singular)?;
        let j_bar = dynamically_consistent_inverse(jacobian, &mass_inverse, &lambda);
        let force = lambda * (task.acceleration(&self.gains) - task.j_dot_qd);
        let (w, sub_task) = self.null_space.evaluate(&self.chain, &task.geometry, q, qd);
        let null_torque = dynamically_consistent_null_space(jacobian, &j_bar) * (&mass * w);
        let bias = self
            .chain
            .inverse_dynamics(q, qd, qd, &vec![0.0; q.len()], &self.nominal);
        let torque = jacobian.tr_mul(&force) + null_torque + bias;
        Ok(task.output(torque, qd, sub_task))
    }
}
