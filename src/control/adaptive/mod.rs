//! The adaptive unit-quaternion tracking law of Tatlicioglu et al. (2005): the torque (29)–(32)
//! with the corrected Λ, the adaptation (30) and the exact u̇_d, plus the null-space sub-task
//! controller (39)–(47) through h of (32).

mod auto_gains;
mod gains;

use nalgebra::{DMatrix, DVector, DVectorView, Matrix3, Vector6};

pub use auto_gains::{AutoGains, AutoGainsError, derive as derive_auto_gains};
pub use gains::{Gains, GammaByKind, LambdaConvention, UdDotMethod};

use super::geometry::Geometry;
use super::pose_error::{PoseErrorTracker, TrackingErrors};
use super::sampled_data::{self, SampledDataCheck};
use super::subtask::{SubTask, SubTaskEvaluation, SubTaskWorkspace};
use super::{ControlError, Controller, LyapunovStateTerms, LyapunovTerms, TickOutput, singular_at};
use crate::robot::quaternion::skew;
use crate::robot::{Chain, Jacobian};
use crate::trajectory::DesiredState;

/// One tick of the adaptive law: what every controller reports, plus the law's own signals.
#[derive(Debug, Clone, Copy)]
pub struct AdaptiveTick<'a> {
    pub output: &'a TickOutput,
    /// u_d (32), u̇_d and r = u_d − θ̇ (31).
    pub u_d: &'a DVector<f64>,
    pub u_d_dot: &'a DVector<f64>,
    pub r: &'a DVector<f64>,
}

/// The adaptive controller: gains, its URDF model and the estimate φ̂.
pub struct TrackingController {
    chain: Chain,
    gains: Gains,
    lambda: LambdaConvention,
    ud_dot: UdDotMethod,
    adapt: bool,
    phi_hat: DVector<f64>,
    /// Γ⁻¹, and φ̂ and the tracking part of V as of the last tick, for the Lyapunov probe.
    gamma_inverse: DVector<f64>,
    last_phi_hat: DVector<f64>,
    last_tracking_energy: f64,
    pose: PoseErrorTracker,
    sub_task: Option<(SubTask, SubTaskWorkspace)>,
    /// The gains' derivation, when they were derived (`gains = "auto"`).
    derived_gains: Option<AutoGains>,
    /// What the last tick computed; every tick overwrites it in place, allocating nothing.
    geometry: Geometry,
    output: TickOutput,
    signals: Signals,
}

/// The law's vectors of the last tick, kept to reuse their storage.
struct Signals {
    u_d: DVector<f64>,
    u_d_dot: DVector<f64>,
    r: DVector<f64>,
    /// The time of the last tick, for the backward difference of u_d.
    previous_time: Option<f64>,
    previous_u_d: DVector<f64>,
    /// Y φ̂ and Yᵀ r (`Chain::regressor_products`).
    y_phi: DVector<f64>,
    y_transpose_r: DVector<f64>,
}

impl TrackingController {
    /// A controller starting from φ̂(0) = `phi0`; `adapt = false` freezes φ̂. One tick of it, from
    /// the URDF alone, at rest on the pose it is asked to hold:
    ///
    /// ```
    /// use mjharness::control::{Controller, Gains, LambdaConvention, TrackingController, UdDotMethod};
    /// use mjharness::nalgebra::{DVector, Vector3};
    /// use mjharness::robot::chain_from_urdf_str;
    /// use mjharness::trajectory::{OrientationMotion, PositionMotion, Segment, Trajectory};
    ///
    /// let urdf = include_str!("../../../models/panda.urdf");
    /// let chain = chain_from_urdf_str("panda.urdf", urdf, Some("flange")).unwrap();
    /// let q = [0.0, -0.2, 0.0, -2.2, 0.0, 2.0, 0.8];
    /// let at = chain.kinematics(&q);
    /// let hold = Trajectory::new(vec![Segment {
    ///     duration: 1.0,
    ///     position: PositionMotion::Hold { point: at.tip_position },
    ///     orientation: OrientationMotion::Hold { rotation: at.tip_rotation },
    /// }]);
    /// let gains = Gains {
    ///     k1: Vector3::repeat(10.0),
    ///     k2: Vector3::repeat(10.0),
    ///     kr: DVector::from_element(7, 40.0),
    ///     gamma: DVector::from_element(chain.parameter_count(), 1.0),
    /// };
    /// let phi0 = chain.nominal_parameters();
    /// let mut law = TrackingController::new(
    ///     chain, gains, LambdaConvention::Corrected, UdDotMethod::Exact, false, phi0.clone(),
    /// );
    /// // At rest on the pose, with the nominal model, τ is the nominal gravity torque.
    /// let gravity = law.chain().gravity_torque(&q, &phi0);
    /// let output = law.tick(0.0, &q, &[0.0; 7], &hold.sample(0.0), 1e-3).unwrap();
    /// assert!((&output.torque - gravity).amax() < 1e-9);
    /// ```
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
        let geometry = Geometry::for_chain(&chain);
        let output = TickOutput::zeros(n);
        Self {
            gains,
            lambda,
            ud_dot,
            adapt,
            last_phi_hat: phi0.clone(),
            phi_hat: phi0,
            gamma_inverse,
            last_tracking_energy: 0.0,
            pose: PoseErrorTracker::default(),
            sub_task: None,
            derived_gains: None,
            geometry,
            output,
            signals: Signals {
                u_d: DVector::zeros(n),
                u_d_dot: DVector::zeros(n),
                r: DVector::zeros(n),
                previous_time: None,
                previous_u_d: DVector::zeros(n),
                y_phi: DVector::zeros(n),
                y_transpose_r: DVector::zeros(parameters),
            },
            chain,
        }
    }

    /// Adds the null-space sub-task controller (39)–(47): h of (32) then comes from it.
    pub fn with_sub_task(mut self, sub_task: SubTask) -> Self {
        let n = self.chain.dof();
        self.sub_task = Some((sub_task, SubTaskWorkspace::new(n)));
        self.output.sub_task = Some(SubTaskEvaluation::zeros(n));
        self
    }

    /// Notes that the gains were derived so ([`derive_auto_gains`]), for the run's report.
    pub fn with_derived_gains(mut self, derived: AutoGains) -> Self {
        self.derived_gains = Some(derived);
        self
    }

    pub fn sub_task(&self) -> Option<&SubTask> {
        self.sub_task.as_ref().map(|(s, _)| s)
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

    /// One control tick at time `t`: τ from (29), then φ̂ advanced by `dt` along (30). Allocates
    /// nothing: every vector of the tick lives in the controller.
    pub fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<AdaptiveTick<'_>, ControlError> {
        if let Err(source) = self.geometry.update(&self.chain, q, qd) {
            return Err(singular_at(&self.chain, t, q, source));
        }
        let geometry = &self.geometry;
        let n = q.len();
        let out = &mut self.output;
        let sig = &mut self.signals;
        if let (Some((task, ws)), Some(evaluation)) = (&mut self.sub_task, &mut out.sub_task) {
            task.evaluate_into(&self.chain, geometry, q, qd, ws, evaluation);
        }
        // Without a sub-task h = ḣ = 0, and the products with N and Ṅ are skipped.
        let (h, h_dot) = match &out.sub_task {
            Some(s) => (Some(&s.h), Some(&s.h_dot)),
            None => (None, None),
        };
        let pose = self.pose.track(
            &geometry.kin.tip_position,
            &geometry.kin.tip_rotation,
            desired,
        );
        let errors = pose.errors;
        let qd_view = DVectorView::from_slice(qd, n);

        let x = task_velocity(&self.gains, self.lambda, desired, &errors);
        // u_d = J⁺x + Nh (32).
        sig.u_d.gemv(1.0, &geometry.pinv, &x, 0.0);
        if let Some(h) = h {
            sig.u_d.gemv(1.0, &geometry.projector, h, 1.0);
        }
        match self.ud_dot {
            UdDotMethod::Exact => exact_ud_dot(
                &self.gains,
                self.lambda,
                geometry,
                qd,
                desired,
                &errors,
                &x,
                h,
                h_dot,
                &mut sig.u_d_dot,
            ),
            UdDotMethod::BackwardDifference => match sig.previous_time {
                Some(t_prev) if t > t_prev => {
                    sig.u_d_dot.copy_from(&sig.u_d);
                    sig.u_d_dot -= &sig.previous_u_d;
                    sig.u_d_dot /= t - t_prev;
                }
                _ => sig.u_d_dot.fill(0.0),
            },
        }
        sig.previous_time = Some(t);
        sig.previous_u_d.copy_from(&sig.u_d);
        sig.r.copy_from(&sig.u_d);
        sig.r -= &qd_view;

        // Y(θ, θ̇, u_d, u̇_d) φ̂ of (29) and Yᵀr of (30), recursively without forming Y.
        self.chain.regressor_products_at(
            &geometry.kin.link_rotations,
            qd,
            sig.u_d.as_slice(),
            sig.u_d_dot.as_slice(),
            &self.phi_hat,
            sig.r.as_slice(),
            &mut sig.y_phi,
            &mut sig.y_transpose_r,
        );
        // τ = Yφ̂ + K_r r + (ΛJ)ᵀ[e_p; e_v] (29).
        out.torque.copy_from(&sig.y_phi);
        for ((tau, r), k) in out.torque.iter_mut().zip(&sig.r).zip(&self.gains.kr) {
            *tau += k * r;
        }
        add_error_feedback(
            &geometry.kin.jacobian,
            self.lambda,
            desired,
            &errors,
            &mut out.torque,
        );
        self.last_phi_hat.copy_from(&self.phi_hat);
        self.last_tracking_energy = tracking_energy(&errors);
        if self.adapt {
            // φ̂ += Γ Yᵀr dt (30).
            sig.y_transpose_r.component_mul_assign(&self.gains.gamma);
            self.phi_hat.axpy(dt, &sig.y_transpose_r, 1.0);
        }
        out.errors = errors;
        out.position = geometry.kin.tip_position;
        out.quaternion = pose.quaternion;
        out.desired_quaternion = pose.desired_quaternion;
        out.jacobian.copy_from(&geometry.kin.jacobian);
        geometry.projector.mul_to(&qd_view, &mut out.self_motion);
        out.filtered_error = Some(sig.r.norm());
        Ok(AdaptiveTick {
            output: &self.output,
            u_d: &self.signals.u_d,
            u_d_dot: &self.signals.u_d_dot,
            r: &self.signals.r,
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
        let geometry = Geometry::at(&self.chain, q, &zero)
            .map_err(|source| singular_at(&self.chain, t, q, source))?;
        let h = match &self.sub_task {
            Some((s, _)) => s.evaluate(&self.chain, &geometry, q, &zero).h,
            None => DVector::zeros(q.len()),
        };
        let errors = self.pose.peek(
            &geometry.kin.tip_position,
            &geometry.kin.tip_rotation,
            desired,
        );
        let x = task_velocity(&self.gains, self.lambda, desired, &errors);
        Ok(&geometry.pinv * x + &geometry.projector * h)
    }
}

/// Λ⁻¹[ṗ_d + K₁e_p; −R_dᵀω_d + K₂e_v] of (32) = s[ṗ_d + K₁e_p; ω_d − R_d K₂ e_v], with s = 1
/// for the corrected Λ and −1 as printed.
fn task_velocity(
    gains: &Gains,
    lambda: LambdaConvention,
    desired: &DesiredState,
    errors: &TrackingErrors,
) -> Vector6<f64> {
    let linear = desired.velocity + gains.k1.component_mul(&errors.e_p);
    let angular = desired.angular_velocity - desired.rotation * gains.k2.component_mul(&errors.e_v);
    let mut x = Vector6::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&linear);
    x.fixed_rows_mut::<3>(3).copy_from(&angular);
    x * lambda.sign()
}

/// τ += (ΛJ)ᵀ[e_p; e_v] of (29) = s(J_pᵀe_p − J_ωᵀR_d e_v).
fn add_error_feedback(
    jacobian: &Jacobian<f64>,
    lambda: LambdaConvention,
    desired: &DesiredState,
    errors: &TrackingErrors,
    torque: &mut DVector<f64>,
) {
    let rotated = desired.rotation * errors.e_v;
    for (i, column) in jacobian.column_iter().enumerate() {
        let linear = column.fixed_rows::<3>(0).dot(&errors.e_p);
        let angular = column.fixed_rows::<3>(3).dot(&rotated);
        torque[i] += (linear - angular) * lambda.sign();
    }
}

/// u̇_d exactly, into `out`: d/dt(J⁺x + Nh) = J̇⁺x + J⁺ẋ + Ṅh + Nḣ (`Geometry` gives J̇⁺ and Ṅ
/// applied to vectors), with ẋ from ė_p = ṗ_d − J_pθ̇, ė_v = ½(e₀I − e_v^×)R_dᵀ(ω − ω_d),
/// Ṙ_d = ω_d^×R_d.
#[allow(clippy::too_many_arguments)]
fn exact_ud_dot(
    gains: &Gains,
    lambda: LambdaConvention,
    geometry: &Geometry,
    qd: &[f64],
    desired: &DesiredState,
    errors: &TrackingErrors,
    x: &Vector6<f64>,
    h: Option<&DVector<f64>>,
    h_dot: Option<&DVector<f64>>,
    out: &mut DVector<f64>,
) {
    let kin = &geometry.kin;
    let twist: Vector6<f64> = &kin.jacobian * DVectorView::from_slice(qd, qd.len());
    let p_dot = twist.fixed_rows::<3>(0).into_owned();
    let omega = twist.fixed_rows::<3>(3).into_owned();

    let e_p_dot = desired.velocity - p_dot;
    let rel = desired.rotation.transpose() * (omega - desired.angular_velocity);
    let e_v_dot = (Matrix3::identity() * errors.e0 - skew(&errors.e_v)) * rel * 0.5;
    let k2_ev = desired.rotation * gains.k2.component_mul(&errors.e_v);
    let linear = desired.acceleration + gains.k1.component_mul(&e_p_dot);
    let angular = desired.angular_acceleration
        - desired.angular_velocity.cross(&k2_ev)
        - desired.rotation * gains.k2.component_mul(&e_v_dot);
    let mut x_dot = Vector6::zeros();
    x_dot.fixed_rows_mut::<3>(0).copy_from(&linear);
    x_dot.fixed_rows_mut::<3>(3).copy_from(&angular);
    x_dot *= lambda.sign();

    out.fill(0.0);
    geometry.add_pinv_dot_times(x, 1.0, out);
    out.gemv(1.0, &geometry.pinv, &x_dot, 1.0);
    if let Some(h_dot) = h_dot {
        out.gemv(1.0, &geometry.projector, h_dot, 1.0);
    }
    if let Some(h) = h.filter(|h| h.iter().any(|&v| v != 0.0)) {
        geometry.add_projector_dot_times(h, 1.0, out);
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

    /// dt·λ_max(M⁻¹K_r): with the torque K_r r of (29) held over a period, the filtered error
    /// of an arm of mass matrix M obeys M ṙ = −K_r r (the regressor term cancels the rest),
    /// whose fastest mode the hold makes a forward-Euler step; whatever φ̂(0) is.
    fn sampled_data(&self, _q: &[f64], dt: f64, mass: &DMatrix<f64>) -> Option<SampledDataCheck> {
        let gain = DMatrix::from_diagonal(&self.gains.kr);
        Some(SampledDataCheck::new(
            sampled_data::first_order_figure(mass, &gain, dt),
            "dt·λ_max(M⁻¹K_r)",
            "raise [controller] rate, lower [controller.gains] kr, or give the rotor inertia the \
             URDF lacks ([controller] nominal_armature)",
        ))
    }

    fn chain(&self) -> &Chain {
        &self.chain
    }

    fn sub_task(&self) -> Option<&SubTask> {
        TrackingController::sub_task(self)
    }

    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<&TickOutput, ControlError> {
        Ok(self.step(t, q, qd, desired, dt)?.output)
    }

    fn last_output(&self) -> &TickOutput {
        &self.output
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
            r: &self.signals.r,
            phi_hat: &self.last_phi_hat,
            gamma_inverse: &self.gamma_inverse,
        })
    }

    fn derived_gains(&self) -> Option<&AutoGains> {
        self.derived_gains.as_ref()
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
