//! The end-effector pose errors every task-space controller reports: e_p (19) and the unit
//! quaternion error (e₀, e_v) (23), on sign-continuous quaternion branches.

use nalgebra::{Matrix3, Vector3};

use crate::robot::quaternion::{Quaternion, QuaternionTracker, quaternion_from_rotation};
use crate::trajectory::DesiredState;

/// The tracking errors (19) and (23).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingErrors {
    /// e_p = p_d − p (19).
    pub e_p: Vector3<f64>,
    /// e₀ = q₀q₀d + q_vᵀq_vd (23); below zero the error lies on the far side of the double cover.
    pub e0: f64,
    /// e_v = q₀d q_v − q₀ q_vd + q_v^× q_vd (23): the vector part of q_d* ⊗ q, the rotation from
    /// the desired frame to the actual one, in the desired frame.
    pub e_v: Vector3<f64>,
}

impl TrackingErrors {
    /// The world-frame rotation that takes the actual orientation to the desired one, as
    /// 2·sin(θ/2)·axis (θ the error angle) on the short way round: −2 sgn(e₀) R_d e_v. Its
    /// derivative is ω_d − ω to first order, so it is the orientation error of a task-space PD.
    pub fn orientation_to_go(&self, desired_rotation: &nalgebra::Matrix3<f64>) -> Vector3<f64> {
        let sign = if self.e0 < 0.0 { -1.0 } else { 1.0 };
        desired_rotation * self.e_v * (-2.0 * sign)
    }
}

/// The measured and desired quaternions of one tick, and the errors between them.
#[derive(Debug, Clone, Copy)]
pub struct PoseErrors {
    /// The end effector's unit quaternion q (sign-continuous).
    pub quaternion: Quaternion<f64>,
    /// q_d (sign-continuous).
    pub desired_quaternion: Quaternion<f64>,
    pub errors: TrackingErrors,
}

/// Keeps q and q_d on continuous branches across ticks (q starts on q_d(0)'s branch).
#[derive(Debug, Clone, Default)]
pub struct PoseErrorTracker {
    actual: QuaternionTracker,
    desired: QuaternionTracker,
}

impl PoseErrorTracker {
    /// The errors of the end-effector pose (p, R) at this tick; the branches advance.
    pub fn track(
        &mut self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        desired: &DesiredState,
    ) -> PoseErrors {
        let desired_quaternion = self
            .desired
            .track(quaternion_from_rotation(&desired.rotation));
        if self.actual.is_unset() {
            self.actual = QuaternionTracker::starting_near(desired_quaternion);
        }
        let quaternion = self.actual.track(quaternion_from_rotation(rotation));
        PoseErrors {
            quaternion,
            desired_quaternion,
            errors: tracking_errors(position, &quaternion, desired, &desired_quaternion),
        }
    }

    /// The errors of another pose on the current branches, without advancing them.
    pub fn peek(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        desired: &DesiredState,
    ) -> TrackingErrors {
        let qd = self
            .desired
            .peek(quaternion_from_rotation(&desired.rotation));
        let q = self.actual.peek(quaternion_from_rotation(rotation));
        tracking_errors(position, &q, desired, &qd)
    }
}

/// e_p (19) and e_q (23) from the measured pose and the desired one.
fn tracking_errors(
    position: &Vector3<f64>,
    q: &Quaternion<f64>,
    desired: &DesiredState,
    qd: &Quaternion<f64>,
) -> TrackingErrors {
    let qv = Vector3::new(q[1], q[2], q[3]);
    let qvd = Vector3::new(qd[1], qd[2], qd[3]);
    TrackingErrors {
        e_p: desired.position - position,
        e0: q[0] * qd[0] + qv.dot(&qvd),
        e_v: qv * qd[0] - qvd * q[0] + qv.cross(&qvd),
    }
}
