//! The adaptive unit-quaternion tracking law of Tatlicioglu et al. (2005): the torque (29)–(32)
//! with the corrected Λ, the adaptation (30) and the exact u̇_d, plus the null-space sub-task
//! controller (39)–(47) through h of (32).

mod gains;

use nalgebra::{DVector, Matrix3, Vector6};

pub use gains::{Gains, LambdaConvention, UdDotMethod};

use super::geometry::Geometry;
use super::pose_error::{PoseErrorTracker, TrackingErrors};
use super::subtask::SubTask;
use super::{ControlError, Controller, LyapunovStateTerms, LyapunovTerms, TickOutput, singular_at};
use crate::robot::quaternion::skew;
use crate::robot::{Chain, Kinematics};
use crate::trajectory::DesiredState;

/// One tick of the adaptive law: what every controller reports, plus the law's own signals.
#[derive(Debug, Clone)]
pub struct AdaptiveTick {
    pub output: TickOutput,
    /// u_d (32), u̇_d and r = u_d − θ̇ (31).
    pub u_d: DVector<f64>,
    pub u_d_dot: DVector<f64>,
    pub r: DVector<f64>,
}

/// The adaptive controller: gains, its URDF model and the estimate φ̂.
pub struct TrackingController {
    chain: Chain,
    gains: Gains,
    lambda: LambdaConvention,
    ud_dot: UdDotMethod,
    adapt: bool,
    phi_hat: DVector<f64>,
    /// Γ⁻¹, and φ̂, r and the tracking part of V as of the last tick, for the Lyapunov probe.
    gamma_inverse: DVector<f64>,
    last_phi_hat: DVector<f64>,
    last_r: DVector<f64>,
    last_tracking_energy: f64,
    pose: PoseErrorTracker,
    previous_ud: Option<(f64, DVector<f64>)>,
    /// Y φ̂ and Yᵀ r of the last tick (`Chain::regressor_products`), kept to reuse their storage.
    y_phi: DVector<f64>,
    y_transpose_r: DVector<f64>,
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
        let parameters = chain.parameter_count();
        let gamma_inverse = gains.gamma.map(|g| 1.0 / g);
        Self {
            chain,
            gains,
            lambda,
            ud_dot,
            adapt,
            last_phi_hat: phi0.clone(),
            phi_hat: phi0,
            gamma_inverse,
            last_r: DVector::zeros(n),
            last_tracking_energy: 0.0,
            pose: PoseErrorTracker::default(),
            previous_ud: None,
            y_phi: DVector::zeros(n),
            y_transpose_r: DVector::zeros(parameters),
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
    pub fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<AdaptiveTick, ControlError> {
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
        let pose = self.pose.track(
            &geometry.kin.tip_position,
            &geometry.kin.tip_rotation,
            desired,
        );
        let errors = pose.errors;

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

        // Y(θ, θ̇, u_d, u̇_d) φ̂ of (29) and Yᵀr of (30), recursively without forming Y.
        self.chain.regressor_products(
            q,
            qd,
            u_d.as_slice(),
            u_d_dot.as_slice(),
            &self.phi_hat,
            r.as_slice(),
            &mut self.y_phi,
            &mut self.y_transpose_r,
        );
        let feedback = self.error_feedback(&geometry.kin, desired, &errors);
        let torque = &self.y_phi + self.gains.kr.component_mul(&r) + feedback;
        self.last_phi_hat.copy_from(&self.phi_hat);
        self.last_tracking_energy = tracking_energy(&errors);
        if self.adapt {
            let update = self.y_transpose_r.component_mul(&self.gains.gamma) * dt;
            self.phi_hat += update;
        }
        let self_motion = &geometry.projector * &qd_vec;
        Ok(AdaptiveTick {
            output: TickOutput {
                torque,
                errors,
                position: geometry.kin.tip_position,
                quaternion: pose.quaternion,
                desired_quaternion: pose.desired_quaternion,
                jacobian: geometry.kin.jacobian.clone(),
                self_motion,
                sub_task,
                filtered_error: Some(r.norm()),
            },
            u_d,
            u_d_dot,
            r,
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
        let errors = self.pose.peek(
            &geometry.kin.tip_position,
            &geometry.kin.tip_rotation,
            desired,
        );
        let x = self.task_velocity(desired, &errors);
        Ok(&geometry.pinv * x + &geometry.projector * h)
    }

    fn geometry(&self, t: f64, q: &[f64], qd: &[f64]) -> Result<Geometry, ControlError> {
        Geometry::at(&self.chain, q, qd).map_err(|source| singular_at(&self.chain, t, q, source))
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

/// ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v: the tracking part V_k of the law's Lyapunov function.
fn tracking_energy(e: &TrackingErrors) -> f64 {
    0.5 * e.e_p.norm_squared() + (1.0 - e.e0).powi(2) + e.e_v.norm_squared()
}

impl Controller for TrackingController {
    fn kind(&self) -> &'static str {
        "adaptive"
    }

    fn chain(&self) -> &Chain {
        &self.chain
    }

    fn sub_task(&self) -> Option<&SubTask> {
        self.sub_task.as_ref()
    }

    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<TickOutput, ControlError> {
        let tick = self.step(t, q, qd, desired, dt)?;
        self.last_r = tick.r;
        Ok(tick.output)
    }

    fn has_filtered_error(&self) -> bool {
        true
    }

    fn parameter_estimate(&self) -> Option<&DVector<f64>> {
        Some(&self.phi_hat)
    }

    fn lyapunov_terms(&self) -> Option<LyapunovTerms<'_>> {
        Some(LyapunovTerms {
            tracking: self.last_tracking_energy,
            r: &self.last_r,
            phi_hat: &self.last_phi_hat,
            gamma_inverse: &self.gamma_inverse,
        })
    }

    fn lyapunov_terms_at(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
    ) -> Option<LyapunovStateTerms> {
        let u_d = self.desired_joint_velocity(t, q, desired).ok()?;
        let kin = self.chain.kinematics(q);
        let e = self
            .pose
            .peek(&kin.tip_position, &kin.tip_rotation, desired);
        Some(LyapunovStateTerms {
            tracking: tracking_energy(&e),
            r: u_d - DVector::from_column_slice(qd),
        })
    }
}
