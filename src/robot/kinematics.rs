//! Forward kinematics and the geometric Jacobian (13)–(14), generic over the scalar.

use nalgebra::{Dyn, Matrix3, OMatrix, RealField, U6, Vector3};

use super::chain::Chain;
use super::spatial::{axis_angle, lift_matrix, lift_vector};

/// The 6×n geometric Jacobian J = [J_p; J_ω] in the root frame.
pub type Jacobian<T> = OMatrix<T, U6, Dyn>;

/// Every joint frame, the tip pose and the Jacobian at one configuration.
#[derive(Debug, Clone)]
pub struct Kinematics<T: RealField + Copy> {
    /// Rotation of each joint frame in the root frame.
    pub rotations: Vec<Matrix3<T>>,
    /// Origin of each joint frame in the root frame.
    pub origins: Vec<Vector3<T>>,
    /// Each joint axis in the root frame.
    pub axes: Vec<Vector3<T>>,
    /// Tip position p.
    pub tip_position: Vector3<T>,
    /// Tip rotation R.
    pub tip_rotation: Matrix3<T>,
    /// [ṗ; ω] = J θ̇, J = [z_i × (p − o_i); z_i] column by column.
    pub jacobian: Jacobian<T>,
}

impl Chain {
    /// Forward kinematics and the geometric Jacobian at `q` (length n).
    pub fn kinematics<T: RealField + Copy>(&self, q: &[T]) -> Kinematics<T> {
        let n = self.dof();
        assert_eq!(
            q.len(),
            n,
            "configuration length must equal the joint count"
        );
        let mut rotations = Vec::with_capacity(n);
        let mut origins = Vec::with_capacity(n);
        let mut axes = Vec::with_capacity(n);
        let mut rotation = Matrix3::<T>::identity();
        let mut origin = Vector3::<T>::zeros();
        for (joint, &angle) in self.joints.iter().zip(q) {
            origin += rotation * lift_vector::<T>(&joint.origin_translation);
            rotation *= lift_matrix::<T>(&joint.origin_rotation);
            axes.push(rotation * lift_vector::<T>(&joint.axis));
            rotation *= axis_angle(&joint.axis, angle);
            rotations.push(rotation);
            origins.push(origin);
        }
        let tip_position = origin + rotation * lift_vector::<T>(&self.tip_translation);
        let tip_rotation = rotation * lift_matrix::<T>(&self.tip_rotation);
        let mut jacobian = Jacobian::<T>::zeros(n);
        for i in 0..n {
            let z = axes[i];
            let linear = z.cross(&(tip_position - origins[i]));
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        Kinematics {
            rotations,
            origins,
            axes,
            tip_position,
            tip_rotation,
            jacobian,
        }
    }
}

impl Kinematics<f64> {
    /// J̇ at joint velocities `qd`, analytically: ż_i = ω_i × z_i and the derivative of
    /// z_i × (p − o_i), with ω_i and ȯ_i accumulated along the chain.
    pub fn jacobian_derivative(&self, qd: &[f64]) -> Jacobian<f64> {
        let n = self.axes.len();
        let mut omega = Vec::with_capacity(n);
        let mut origin_velocity = Vec::with_capacity(n);
        let mut w = Vector3::zeros();
        let mut v = Vector3::zeros();
        for (i, (axis, &rate)) in self.axes.iter().zip(qd).enumerate() {
            if i > 0 {
                v += w.cross(&(self.origins[i] - self.origins[i - 1]));
            }
            w += axis * rate;
            omega.push(w);
            origin_velocity.push(v);
        }
        let tip_velocity = v + w.cross(&(self.tip_position - self.origins[n - 1]));
        let mut out = Jacobian::<f64>::zeros(n);
        for i in 0..n {
            let z_dot = omega[i].cross(&self.axes[i]);
            let lever = self.tip_position - self.origins[i];
            let lever_dot = tip_velocity - origin_velocity[i];
            let linear = z_dot.cross(&lever) + self.axes[i].cross(&lever_dot);
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&z_dot);
        }
        out
    }
}
