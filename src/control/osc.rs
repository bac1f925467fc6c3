//! Operational-space control (Khatib 1987), robosuite's `OSC_POSE` with its null-space posture,
//! on the URDF's nominal model:
//!
//! Λ_x = (J M̂⁻¹ Jᵀ)⁻¹, J̄ = M̂⁻¹ Jᵀ Λ_x (the dynamically consistent inverse),
//! τ = Jᵀ Λ_x (ẍ_d + K_d ė + K_p e − J̇θ̇) + (I − Jᵀ J̄ᵀ) M̂ w + b̂,
//!
//! with b̂ = V̂_m θ̇ + Ĝ + F̂_d θ̇ the nominal bias. This is Khatib's Jᵀ(Λ_x a + μ + p) +
//! (I − JᵀJ̄ᵀ)τ₀ with τ₀ = M̂w + b̂: the whole bias is compensated, and the null-space torque
//! M̂w (w from [`super::NullSpaceInput`]) cannot accelerate the end effector, since J M̂⁻¹(I − JᵀJ̄ᵀ) = 0.

use nalgebra::{DMatrix, DVector, Dyn, Matrix6, OMatrix, U6};

use super::geometry::Geometry;
use super::task_space::{Baseline, ClosedLoop, NominalModel, TaskSpaceLaw, TaskSpaceTick};
use super::{ControlError, TaskInverse, singular_at};
use crate::robot::{Jacobian, SingularJacobian};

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

/// The operational-space law.
#[derive(Debug, Default)]
pub struct OperationalSpace;

/// Operational-space control with its nominal model.
pub type OperationalSpaceController = Baseline<OperationalSpace>;

impl TaskSpaceLaw for OperationalSpace {
    const KIND: &'static str = "osc";
    const INVERSE: TaskInverse = TaskInverse::DynamicallyConsistent;

    fn torque(
        &self,
        model: &NominalModel,
        task: &TaskSpaceTick,
        t: f64,
        q: &[f64],
        qd: &[f64],
        w: DVector<f64>,
    ) -> Result<DVector<f64>, ControlError> {
        let singular = |source| singular_at(&model.chain, t, q, source);
        let mass = model.chain.mass_matrix(q, &model.nominal);
        let mass_inverse = mass
            .clone()
            .cholesky()
            .ok_or_else(|| singular(SingularJacobian))?
            .inverse();
        let jacobian = &task.geometry.kin.jacobian;
        let lambda = operational_space_inertia(jacobian, &mass_inverse).map_err(singular)?;
        let j_bar = dynamically_consistent_inverse(jacobian, &mass_inverse, &lambda);
        let force = lambda * (task.acceleration(&model.gains) - task.j_dot_qd);
        let null_torque = dynamically_consistent_null_space(jacobian, &j_bar) * (&mass * w);
        let bias = model
            .chain
            .inverse_dynamics(q, qd, qd, &vec![0.0; q.len()], &model.nominal);
        Ok(jacobian.tr_mul(&force) + null_torque + bias)
    }

    /// q̈ = M̂⁻¹τ = −J̄(K_d J q̇ + K_p J q) − (I − J̄J)(k_d q̇ + k_p q) on the nominal arm.
    fn closed_loop(
        &self,
        model: &NominalModel,
        geometry: &Geometry,
        q: &[f64],
        null: (f64, f64),
    ) -> Option<ClosedLoop> {
        let jacobian = &geometry.kin.jacobian;
        let n = jacobian.ncols();
        let mass_inverse = model
            .chain
            .mass_matrix(q, &model.nominal)
            .cholesky()?
            .inverse();
        let lambda = operational_space_inertia(jacobian, &mass_inverse).ok()?;
        let j_bar = dynamically_consistent_inverse(jacobian, &mass_inverse, &lambda);
        let null_map = DMatrix::identity(n, n) - &j_bar * jacobian;
        Some(ClosedLoop::new(
            DMatrix::identity(n, n),
            &DMatrix::from_column_slice(n, 6, j_bar.as_slice()),
            &null_map,
            jacobian,
            &model.gains,
            null,
        ))
    }
}
