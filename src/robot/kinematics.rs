//! Forward kinematics and the geometric Jacobian (13)–(14), generic over the scalar.

use std::ops::Deref;

use nalgebra::{Dyn, Matrix3, OMatrix, RealField, U6, Vector3};
use num_dual::Dual64;

use super::chain::Chain;
use super::spatial::{axis_angle, lift_matrix, lift_vector};
use super::{PerJoint, per_joint};

/// The 6×n geometric Jacobian J = [J_p; J_ω] in the root frame.
pub type Jacobian<T> = OMatrix<T, U6, Dyn>;

/// Every joint frame and the tip pose at one configuration, on the stack for chains of up to
/// [`super::STACK_JOINTS`] joints.
#[derive(Debug, Clone)]
pub struct Frames<T: RealField + Copy> {
    /// Each joint frame's rotation in its parent's at θ: the joint's origin rotation times its
    /// rotation by θᵢ about its axis ([`Chain::link_rotations_into`]).
    pub link_rotations: PerJoint<Matrix3<T>>,
    /// Rotation of each joint frame in the root frame.
    pub rotations: PerJoint<Matrix3<T>>,
    /// Origin of each joint frame in the root frame.
    pub origins: PerJoint<Vector3<T>>,
    /// Each joint axis in the root frame.
    pub axes: PerJoint<Vector3<T>>,
    /// Tip position p.
    pub tip_position: Vector3<T>,
    /// Tip rotation R.
    pub tip_rotation: Matrix3<T>,
}

/// [`Frames`] with the Jacobian.
#[derive(Debug, Clone)]
pub struct Kinematics<T: RealField + Copy> {
    pub frames: Frames<T>,
    /// [ṗ; ω] = J θ̇, J = [z_i × (p − o_i); z_i] column by column.
    pub jacobian: Jacobian<T>,
}

impl<T: RealField + Copy> Deref for Kinematics<T> {
    type Target = Frames<T>;

    fn deref(&self) -> &Frames<T> {
        &self.frames
    }
}

impl Chain {
    /// The joint frames and the tip pose at `q` (length n), without the Jacobian.
    pub fn frames<T: RealField + Copy>(&self, q: &[T]) -> Frames<T> {
        let mut frames = Frames::empty();
        self.frames_into(q, &mut frames);
        frames
    }

    /// [`Chain::frames`] into `out`, in place (a returned `Frames` would be copied).
    pub fn frames_into<T: RealField + Copy>(&self, q: &[T], out: &mut Frames<T>) {
        assert_eq!(
            q.len(),
            self.dof(),
            "configuration length must equal the joint count"
        );
        out.link_rotations.clear();
        out.rotations.clear();
        out.origins.clear();
        out.axes.clear();
        let mut rotation = Matrix3::<T>::identity();
        let mut origin = Vector3::<T>::zeros();
        for (joint, &angle) in self.joints.iter().zip(q) {
            let about_axis = axis_angle(&joint.axis, angle);
            let origin_rotation = lift_matrix::<T>(&joint.origin_rotation);
            out.link_rotations.push(origin_rotation * about_axis);
            origin += rotation * lift_vector::<T>(&joint.origin_translation);
            // (R Oᵢ) R(aᵢ, θᵢ), not R (Oᵢ R(aᵢ, θᵢ)): the same rotation, rounded as it always
            // was (the shipped scenarios' numbers hold to the bit).
            rotation *= origin_rotation;
            out.axes.push(rotation * lift_vector::<T>(&joint.axis));
            rotation *= about_axis;
            out.rotations.push(rotation);
            out.origins.push(origin);
        }
        out.tip_position = origin + rotation * lift_vector::<T>(&self.tip_translation);
        out.tip_rotation = rotation * lift_matrix::<T>(&self.tip_rotation);
    }

    /// Each joint frame's rotation in its parent's, Oᵢ R(aᵢ, θᵢ) (Rodrigues): the only part of
    /// the kinematics that needs sin and cos, shared by the frames and the Newton–Euler passes
    /// of a tick, which then need no product with Oᵢ of their own.
    pub fn link_rotations_into<T: RealField + Copy>(
        &self,
        q: &[T],
        out: &mut PerJoint<Matrix3<T>>,
    ) {
        assert_eq!(
            q.len(),
            self.dof(),
            "configuration length must equal the joint count"
        );
        out.clear();
        out.extend(self.joints.iter().zip(q).map(|(joint, &angle)| {
            lift_matrix::<T>(&joint.origin_rotation) * axis_angle(&joint.axis, angle)
        }));
    }

    /// Forward kinematics and the geometric Jacobian at `q` (length n).
    pub fn kinematics<T: RealField + Copy>(&self, q: &[T]) -> Kinematics<T> {
        let frames = self.frames(q);
        let mut jacobian = Jacobian::<T>::zeros(q.len());
        frames.jacobian_into(&mut jacobian);
        Kinematics { frames, jacobian }
    }

    /// [`Chain::kinematics`] into `out`, reusing its Jacobian's storage.
    pub fn kinematics_into<T: RealField + Copy>(&self, q: &[T], out: &mut Kinematics<T>) {
        self.frames_into(q, &mut out.frames);
        out.frames.jacobian_into(&mut out.jacobian);
    }
}

impl Chain {
    /// The frames at θ + εθ̇ in dual numbers, from `frames`, the frames at θ: the real parts are
    /// `frames`' own numbers, the ε parts their derivatives along θ̇, in closed form. With
    /// ωᵢ = Σ_{k≤i} z_k θ̇_k the angular velocity of joint frame i and ω₋₁ = 0:
    /// * ȯᵢ = ȯᵢ₋₁ + ωᵢ₋₁ × (oᵢ − oᵢ₋₁) and żᵢ = ωᵢ₋₁ × zᵢ (zᵢ is fixed in frame i − 1);
    /// * Ṙᵢ = [ωᵢ×]Rᵢ, and the link rotations as [`Chain::link_rotations_along_into`];
    /// * ṗ = ȯₙ₋₁ + ωₙ₋₁ × (p − oₙ₋₁) and Ṙ_tip = [ωₙ₋₁×]R_tip.
    ///
    /// The same frames as [`Chain::frames_into`] at the dual configuration θ + εθ̇ (to rounding,
    /// `tests/it/robot_properties.rs`), without its dual sines, cosines and matrix products.
    pub fn frames_along_into(&self, frames: &Frames<f64>, qd: &[f64], out: &mut Frames<Dual64>) {
        let n = self.dof();
        assert!(
            qd.len() == n && frames.axes.len() == n,
            "frames and joint velocities must have one entry per joint"
        );
        self.link_rotations_along_into(&frames.link_rotations, qd, &mut out.link_rotations);
        out.rotations.clear();
        out.origins.clear();
        out.axes.clear();
        // ωᵢ₋₁ and ȯᵢ₋₁ on entry to joint i.
        let mut omega = Vector3::zeros();
        let mut origin_velocity = Vector3::zeros();
        for (i, &rate) in qd.iter().enumerate() {
            if i > 0 {
                origin_velocity += omega.cross(&(frames.origins[i] - frames.origins[i - 1]));
            }
            let axis = frames.axes[i];
            out.axes.push(dual_vector(&axis, &omega.cross(&axis)));
            out.origins
                .push(dual_vector(&frames.origins[i], &origin_velocity));
            omega += axis * rate;
            let rotation = &frames.rotations[i];
            out.rotations
                .push(dual_matrix(rotation, &cross_columns(&omega, rotation)));
        }
        let last = frames.origins[n - 1];
        let tip_velocity = origin_velocity + omega.cross(&(frames.tip_position - last));
        out.tip_position = dual_vector(&frames.tip_position, &tip_velocity);
        out.tip_rotation = dual_matrix(
            &frames.tip_rotation,
            &cross_columns(&omega, &frames.tip_rotation),
        );
    }
}

impl Chain {
    /// The link rotations Lᵢ = Oᵢ R(aᵢ, θᵢ) at θ + εθ̇ from those at θ (`link_rotations`, as
    /// [`Chain::link_rotations_into`] gives them): L̇ᵢ = θ̇ᵢ Lᵢ[aᵢ×] = θ̇ᵢ [(Lᵢaᵢ)×]Lᵢ, without
    /// dual sines and cosines.
    pub fn link_rotations_along_into(
        &self,
        link_rotations: &[Matrix3<f64>],
        qd: &[f64],
        out: &mut PerJoint<Matrix3<Dual64>>,
    ) {
        assert!(
            link_rotations.len() == self.dof() && qd.len() == self.dof(),
            "link rotations and joint velocities must have one entry per joint"
        );
        out.clear();
        for ((joint, link), &rate) in self.joints.iter().zip(link_rotations).zip(qd) {
            let link_axis = link * joint.axis;
            out.push(dual_matrix(link, &(cross_columns(&link_axis, link) * rate)));
        }
    }
}

/// [w×]M, column by column.
fn cross_columns(w: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        w.cross(&m.column(0).into_owned()),
        w.cross(&m.column(1).into_owned()),
        w.cross(&m.column(2).into_owned()),
    ])
}

fn dual_vector(re: &Vector3<f64>, eps: &Vector3<f64>) -> Vector3<Dual64> {
    Vector3::from_fn(|r, _| Dual64::new(re[r], eps[r]))
}

fn dual_matrix(re: &Matrix3<f64>, eps: &Matrix3<f64>) -> Matrix3<Dual64> {
    Matrix3::from_fn(|r, c| Dual64::new(re[(r, c)], eps[(r, c)]))
}

impl<T: RealField + Copy> Frames<T> {
    /// No frames yet, for [`Chain::frames_into`].
    pub fn empty() -> Self {
        Self {
            link_rotations: PerJoint::new(),
            rotations: PerJoint::new(),
            origins: PerJoint::new(),
            axes: PerJoint::new(),
            tip_position: Vector3::zeros(),
            tip_rotation: Matrix3::identity(),
        }
    }

    /// p − o_i, the lever from joint i's origin to the tip.
    pub fn lever(&self, i: usize) -> Vector3<T> {
        self.tip_position - self.origins[i]
    }

    /// Column i of J: (z_i × (p − o_i), z_i).
    pub fn jacobian_column(&self, i: usize) -> (Vector3<T>, Vector3<T>) {
        let z = self.axes[i];
        (z.cross(&self.lever(i)), z)
    }

    /// J into a 6×n matrix (resized if its shape differs).
    pub fn jacobian_into(&self, out: &mut Jacobian<T>) {
        let n = self.axes.len();
        if out.shape() != (6, n) {
            *out = Jacobian::zeros(n);
        }
        for i in 0..n {
            let (linear, angular) = self.jacobian_column(i);
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&angular);
        }
    }
}

impl Frames<f64> {
    /// J̇ at joint velocities `qd`, analytically: ż_i = ω_i × z_i and the derivative of
    /// z_i × (p − o_i), with ω_i and ȯ_i accumulated along the chain.
    pub fn jacobian_derivative(&self, qd: &[f64]) -> Jacobian<f64> {
        let mut out = Jacobian::zeros(self.axes.len());
        self.jacobian_derivative_into(qd, &mut out);
        out
    }

    /// [`Frames::jacobian_derivative`] into a 6×n matrix (resized if its shape differs).
    pub fn jacobian_derivative_into(&self, qd: &[f64], out: &mut Jacobian<f64>) {
        let n = self.axes.len();
        let mut omega = per_joint(Vector3::zeros(), n);
        let mut origin_velocity = per_joint(Vector3::zeros(), n);
        let mut w = Vector3::zeros();
        let mut v = Vector3::zeros();
        for (i, (axis, &rate)) in self.axes.iter().zip(qd).enumerate() {
            if i > 0 {
                v += w.cross(&(self.origins[i] - self.origins[i - 1]));
            }
            w += axis * rate;
            omega[i] = w;
            origin_velocity[i] = v;
        }
        let tip_velocity = v + w.cross(&(self.tip_position - self.origins[n - 1]));
        if out.shape() != (6, n) {
            *out = Jacobian::zeros(n);
        }
        for i in 0..n {
            let z_dot = omega[i].cross(&self.axes[i]);
            let lever = self.tip_position - self.origins[i];
            let lever_dot = tip_velocity - origin_velocity[i];
            let linear = z_dot.cross(&lever) + self.axes[i].cross(&lever_dot);
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&z_dot);
        }
    }
}
