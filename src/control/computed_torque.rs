//! Resolved-acceleration computed torque on the URDF's nominal model:
//!
//! a = J⁺(ẍ_d + K_d ė + K_p e − J̇θ̇) + N w,  τ = M̂ a + V̂_m θ̇ + Ĝ + F̂_d θ̇,
//!
//! with N = I − J⁺J and w from [`super::NullSpaceInput`] (damping of the self-motion, or a
//! sub-task). With a perfect model the end effector obeys ë + K_d ė + K_p e = 0 exactly (J N = 0).

use nalgebra::{DMatrix, DVector};

use super::ControlError;
use super::geometry::Geometry;
use super::task_space::{Baseline, ClosedLoop, NominalModel, TaskSpaceLaw, TaskSpaceTick};

/// The computed-torque law.
#[derive(Debug, Default)]
pub struct ComputedTorque;

/// Computed torque with its nominal model.
pub type ComputedTorqueController = Baseline<ComputedTorque>;

impl TaskSpaceLaw for ComputedTorque {
    const KIND: &'static str = "computed-torque";

    fn torque(
        &self,
        model: &NominalModel,
        task: &TaskSpaceTick,
        _t: f64,
        q: &[f64],
        qd: &[f64],
        w: DVector<f64>,
    ) -> Result<DVector<f64>, ControlError> {
        let acceleration = &task.geometry.pinv * (task.acceleration(&model.gains) - task.j_dot_qd)
            + &task.geometry.projector * w;
        Ok(model
            .chain
            .inverse_dynamics(q, qd, qd, acceleration.as_slice(), &model.nominal))
    }

    /// q̈ = −J⁺(K_d J q̇ + K_p J q) − N k q̇: M̂ cancels on the nominal arm.
    fn closed_loop(
        &self,
        model: &NominalModel,
        geometry: &Geometry,
        _q: &[f64],
        null: (f64, f64),
    ) -> Option<ClosedLoop> {
        let n = geometry.projector.nrows();
        Some(ClosedLoop::new(
            DMatrix::identity(n, n),
            &DMatrix::from_column_slice(n, 6, geometry.pinv.as_slice()),
            &geometry.projector,
            &geometry.kin.jacobian,
            &model.gains,
            null,
        ))
    }
}
