//! A task-space PD through the Jacobian transpose plus the nominal gravity torque:
//!
//! τ = Jᵀ(K_p e + K_d ė) + Ĝ + N w,
//!
//! with N = I − J⁺J and w from [`super::NullSpaceInput`] read as a torque (damping of the
//! self-motion, or a sub-task). No model of inertia, Coriolis or friction: what the others have
//! to beat.

use nalgebra::{DMatrix, DVector};

use super::ControlError;
use super::geometry::Geometry;
use super::task_space::{Baseline, ClosedLoop, NominalModel, TaskSpaceLaw, TaskSpaceTick};

/// The PD-plus-gravity law.
#[derive(Debug, Default)]
pub struct PdGravity;

/// PD plus gravity with its nominal model (for Ĝ only).
pub type PdGravityController = Baseline<PdGravity>;

impl TaskSpaceLaw for PdGravity {
    const KIND: &'static str = "pd-gravity";

    fn torque(
        &self,
        model: &NominalModel,
        task: &TaskSpaceTick,
        _t: f64,
        q: &[f64],
        _qd: &[f64],
        w: DVector<f64>,
    ) -> Result<DVector<f64>, ControlError> {
        let wrench = model.gains.kp.component_mul(&task.error)
            + model.gains.kd.component_mul(&task.error_rate);
        Ok(task.geometry.kin.jacobian.tr_mul(&wrench)
            + model.chain.gravity_torque(q, &model.nominal)
            + &task.geometry.projector * w)
    }

    /// M̂ q̈ = −Jᵀ(K_d J q̇ + K_p J q) − N k q̇: no inertia is cancelled, so the nominal M̂ sets
    /// how fast the modes are.
    fn closed_loop(
        &self,
        model: &NominalModel,
        geometry: &Geometry,
        q: &[f64],
        null: (f64, f64),
    ) -> Option<ClosedLoop> {
        let jacobian = &geometry.kin.jacobian;
        let n = jacobian.ncols();
        Some(ClosedLoop::new(
            model.chain.mass_matrix(q, &model.nominal),
            &DMatrix::from_column_slice(6, n, jacobian.as_slice()).transpose(),
            &geometry.projector,
            jacobian,
            &model.gains,
            null,
        ))
    }
}
