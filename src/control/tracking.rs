//! The tracking law (29)–(32), the adaptation (30) and the exact u̇_d.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use super::gains::{Gains, LambdaConvention, UdDotMethod};
use super::geometry::Geometry;
use super::subtask::{SubTask, SubTaskEvaluation};
use crate::robot::quaternion::{Quaternion, QuaternionTracker, quaternion_from_rotation, skew};
use crate::robot::{Chain, Jacobian, Kinematics, SingularJacobian, smallest_singular_value};
use crate::trajectory::DesiredState;

/// Why a control tick could not produce a torque.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("at t = {time:.4} s: {source} (σ_min(J) = {sigma_min:.3e}); Remark 1 fails")]
    Singular {
        time: f64,
        sigma_min: f64,
        source: SingularJacobian,
    },
}

/// The tracking errors (19) and (23).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingErrors {
    /// e_p = p_d − p (19).
    pub e_p: Vector3<f64>,
    /// e₀ = q₀q₀d + q_vᵀq_vd (23); below zero the error lies on the far side of the double cover.
    pub e0: f64,
    /// e_v = q₀d q_v − q₀ q_vd + q_v^× q_vd (23).
    pub e_v: Vector3<f64>,
}

/// Everything one tick computed, for the harness to log.
#[derive(Debug, Clone)]
pub struct TickOutput {
    /// τ of (29), before any actuator saturation.
    pub torque: DVector<f64>,
    pub errors: TrackingErrors,
    /// End-effector position p and unit quaternion q (sign-continuous).
    pub position: Vector3<f64>,
    pub quaternion: Quaternion<f64>,
    /// q_d (sign-continuous).
    pub desired_quaternion: Quaternion<f64>,
    /// u_d (32), u̇_d and r = u_d − θ̇ (31).
    pub u_d: DVector<f64>,
    pub u_d_dot: DVector<f64>,
    pub r: DVector<f64>,
    /// J(θ), for the harness's monitoring (σ_min, Remark 1); the law itself needs only J⁺.
    pub jacobian: Jacobian<f64>,
    /// Joint velocity projected on the null space, (I − J⁺J)θ̇: the self-motion.
    pub self_motion: DVector<f64>,
    /// The sub-task's β, y_a, h and condition (46), when there is one.
    pub sub_task: Option<SubTaskEvaluation>,
}

/// The adaptive controller: gains, its URDF model and the estimate φ̂.
pub struct TrackingController {
    chain: Chain,
    gains: Gains,
    lambda: LambdaConvention,
    ud_dot: UdDotMethod,
    adapt: bool,
    phi_hat: DVector<f64>,
    q_branch: QuaternionTracker,
    qd_branch: QuaternionTracker,
    previous_ud: Option<(f64, DVector<f64>)>,
    regressor: DMatrix<f64>,
    sub_task: Option<SubTask>,
}

impl TrackingController {
    /// A controller starting from φ̂(0) = `phi0`; `adapt = false` freezes φ̂.
    pub fn new(
        chain: Chain,
        gains: Gains,
        lambda: LambdaConvention,
        ud_dot: UdDotMethod,
        adapt: bool,
        phi0: DVector<f64>,
    ) -> Self {
        let n = chain.dof();
        assert_eq!(gains.kr.len(), n, "K_r has one entry per joint");
        assert_eq!(
            gains.gamma.len(),
            chain.parameter_count(),
            "Γ has one entry per parameter"
        );
        assert_eq!(
            phi0.len(),
            chain.parameter_count(),
            "φ̂(0) has one entry per parameter"
        );
        let regressor = DMatrix::zeros(n, chain.parameter_count());
        Self {
            chain,
            gains,
            lambda,
            ud_dot,
            adapt,
            phi_hat: phi0,
            q_branch: QuaternionTracker::default(),
            qd_branch: QuaternionTracker::default(),
            previous_ud: None,
            regressor,
            sub_task: None,
        }
    }

    /// Adds the null-space sub-task controller (39)–(47): h of (32) then comes from it.
    pub fn with_sub_task(mut self, sub_task: SubTask) -> Self {
        self.sub_task = Some(sub_task);
        self
    }

    pub fn sub_task(&self) -> Option<&SubTask> {
        self.sub_task.as_ref()
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The current parameter estimate φ̂.
    pub fn phi_hat(&self) -> &DVector<f64> {
        &self.phi_hat
    }

    /// One control tick at time `t`: τ from (29), then φ̂ advanced by `dt` along (30).
    pub fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<TickOutput, ControlError> {
        let geometry = self.geometry(t, q, qd)?;
        let sub_task = self
            .sub_task
            .as_ref()
            .map(|s| s.evaluate(&self.chain, &geometry, q, qd));
        let n = q.len();
        let (h, h_dot) = match &sub_task {
            Some(s) => (s.h.clone(), s.h_dot.clone()),
            None => (DVector::zeros(n), DVector::zeros(n)),
        };
        let desired_quaternion = self
            .qd_branch
            .track(quaternion_from_rotation(&desired.rotation));
        if self.q_branch.is_unset() {
            self.q_branch = QuaternionTracker::starting_near(desired_quaternion);
        }
        let quaternion = self
            .q_branch
            .track(quaternion_from_rotation(&geometry.kin.tip_rotation));
        let errors = tracking_errors(&geometry.kin, &quaternion, desired, &desired_quaternion);

        let x = self.task_velocity(desired, &errors);
        let u_d = &geometry.pinv * x + &geometry.projector * &h;
        let u_d_dot = match self.ud_dot {
            UdDotMethod::Exact => {
                self.exact_ud_dot(&geometry, qd, desired, &errors, &x, &h, &h_dot)
            }
            UdDotMethod::BackwardDifference => match &self.previous_ud {
                Some((t_prev, prev)) if t > *t_prev => (&u_d - prev) / (t - t_prev),
                _ => DVector::zeros(u_d.len()),
            },
        };
        self.previous_ud = Some((t, u_d.clone()));
        let qd_vec = DVector::from_column_slice(qd);
        let r = &u_d - &qd_vec;

        self.chain.regressor_into(
            q,
            qd,
            u_d.as_slice(),
            u_d_dot.as_slice(),
            &mut self.regressor,
        );
        let feedback = self.error_feedback(&geometry.kin, desired, &errors);
        let torque = &self.regressor * &self.phi_hat + self.gains.kr.component_mul(&r) + feedback;
        if self.adapt {
            let update = (self.regressor.tr_mul(&r)).component_mul(&self.gains.gamma) * dt;
            self.phi_hat += update;
        }
        let self_motion = &geometry.projector * &qd_vec;
        Ok(TickOutput {
            torque,
            errors,
            position: geometry.kin.tip_position,
            quaternion,
            desired_quaternion,
            u_d,
            u_d_dot,
            r,
            jacobian: geometry.kin.jacobian.clone(),
            self_motion,
            sub_task,
        })
    }

    /// u_d (32) at (t, θ) on the current quaternion branches, with the sub-task's h(θ), without
    /// changing any state: for checking u̇_d against differences of u_d.
    pub fn desired_joint_velocity(
        &self,
        t: f64,
        q: &[f64],
        desired: &DesiredState,
    ) -> Result<DVector<f64>, ControlError> {
        let zero = vec![0.0; q.len()];
        let geometry = self.geometry(t, q, &zero)?;
        let h = match &self.sub_task {
            Some(s) => s.evaluate(&self.chain, &geometry, q, &zero).h,
            None => DVector::zeros(q.len()),
        };
        let qd_q = self
            .qd_branch
            .peek(quaternion_from_rotation(&desired.rotation));
        let q_q = self
            .q_branch
            .peek(quaternion_from_rotation(&geometry.kin.tip_rotation));
        let errors = tracking_errors(&geometry.kin, &q_q, desired, &qd_q);
        let x = self.task_velocity(desired, &errors);
        Ok(&geometry.pinv * x + &geometry.projector * h)
    }

    fn geometry(&self, t: f64, q: &[f64], qd: &[f64]) -> Result<Geometry, ControlError> {
        Geometry::at(&self.chain, q, qd).map_err(|source| ControlError::Singular {
            time: t,
            sigma_min: smallest_singular_value(&self.chain.kinematics(q).jacobian),
            source,
        })
    }

    /// Λ⁻¹[ṗ_d + K₁e_p; −R_dᵀω_d + K₂e_v] of (32) = s[ṗ_d + K₁e_p; ω_d − R_d K₂ e_v], with s = 1
    /// for the corrected Λ and −1 as printed.
    fn task_velocity(&self, desired: &DesiredState, errors: &TrackingErrors) -> Vector6<f64> {
        let linear = desired.velocity + self.gains.k1.component_mul(&errors.e_p);
        let angular =
            desired.angular_velocity - desired.rotation * self.gains.k2.component_mul(&errors.e_v);
        let mut x = Vector6::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&linear);
        x.fixed_rows_mut::<3>(3).copy_from(&angular);
        x * self.lambda.sign()
    }

    /// (ΛJ)ᵀ[e_p; e_v] of (29) = s(J_pᵀe_p − J_ωᵀR_d e_v).
    fn error_feedback(
        &self,
        kin: &Kinematics<f64>,
        desired: &DesiredState,
        errors: &TrackingErrors,
    ) -> DVector<f64> {
        let j = &kin.jacobian;
        let jp = j.fixed_rows::<3>(0);
        let jw = j.fixed_rows::<3>(3);
        (jp.tr_mul(&errors.e_p) - jw.tr_mul(&(desired.rotation * errors.e_v))) * self.lambda.sign()
    }

    /// u̇_d exactly: d/dt(J⁺x + Nh) = J̇⁺x + J⁺ẋ + Ṅh + Nḣ (`Geometry` gives J̇⁺ and Ṅ applied to
    /// vectors), with ẋ from ė_p = ṗ_d − J_pθ̇, ė_v = ½(e₀I − e_v^×)R_dᵀ(ω − ω_d), Ṙ_d = ω_d^×R_d.
    #[allow(clippy::too_many_arguments)]
    fn exact_ud_dot(
        &self,
        geometry: &Geometry,
        qd: &[f64],
        desired: &DesiredState,
        errors: &TrackingErrors,
        x: &Vector6<f64>,
        h: &DVector<f64>,
        h_dot: &DVector<f64>,
    ) -> DVector<f64> {
        let kin = &geometry.kin;
        let qd_vec = DVector::from_column_slice(qd);
        let twist = &kin.jacobian * &qd_vec;
        let p_dot = twist.fixed_rows::<3>(0).into_owned();
        let omega = twist.fixed_rows::<3>(3).into_owned();

        let e_p_dot = desired.velocity - p_dot;
        let rel = desired.rotation.transpose() * (omega - desired.angular_velocity);
        let e_v_dot = (Matrix3::identity() * errors.e0 - skew(&errors.e_v)) * rel * 0.5;
        let k2_ev = desired.rotation * self.gains.k2.component_mul(&errors.e_v);
        let linear = desired.acceleration + self.gains.k1.component_mul(&e_p_dot);
        let angular = desired.angular_acceleration
            - desired.angular_velocity.cross(&k2_ev)
            - desired.rotation * self.gains.k2.component_mul(&e_v_dot);
        let mut x_dot = Vector6::zeros();
        x_dot.fixed_rows_mut::<3>(0).copy_from(&linear);
        x_dot.fixed_rows_mut::<3>(3).copy_from(&angular);
        x_dot *= self.lambda.sign();

        let mut out =
            geometry.pinv_dot_times(x) + &geometry.pinv * x_dot + &geometry.projector * h_dot;
        if h.iter().any(|&v| v != 0.0) {
            out += geometry.projector_dot_times(h);
        }
        out
    }
}

/// e_p (19) and e_q (23) from the measured pose and the desired one.
fn tracking_errors(
    kin: &Kinematics<f64>,
    q: &Quaternion<f64>,
    desired: &DesiredState,
    qd: &Quaternion<f64>,
) -> TrackingErrors {
    let qv = Vector3::new(q[1], q[2], q[3]);
    let qvd = Vector3::new(qd[1], qd[2], qd[3]);
    TrackingErrors {
        e_p: desired.position - kin.tip_position,
        e0: q[0] * qd[0] + qv.dot(&qvd),
        e_v: qv * qd[0] - qvd * q[0] + qv.cross(&qvd),
    }
}
