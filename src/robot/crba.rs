//! The joint-space inertia matrix M(θ) by the composite-rigid-body algorithm, generic over the
//! scalar (the impact-force sub-task differentiates it twice with hyper-dual numbers).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, RealField, Vector6};

use super::PerJoint;
use super::chain::Chain;
use super::parameters::{ARMATURE, PARAMS_PER_JOINT};
use super::quaternion::skew;
use super::spatial::{axis_angle, lift, lift_matrix, lift_vector};

/// The 6×6 spatial inertia of 10 standard parameters about the frame origin, ordered
/// (angular; linear): [[I_o, h^×], [h^×ᵀ, m·1]].
fn spatial_inertia<T: RealField + Copy>(p: &[f64]) -> Matrix6<T> {
    let [xx, yy, zz, xy, xz, yz]: [T; 6] = std::array::from_fn(|k| lift(p[4 + k]));
    let io = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let h = skew(&nalgebra::Vector3::new(lift(p[1]), lift(p[2]), lift(p[3])));
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&io);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&h);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&h.transpose());
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * lift::<T>(p[0])));
    out
}

/// The motion transform from a parent frame to a child frame with rotation R and origin p in the
/// parent: ω_c = Rᵀω, v_c = Rᵀ(v + ω × p), i.e. [[Rᵀ, 0], [−Rᵀp^×, Rᵀ]].
fn motion_transform<T: RealField + Copy>(r: &Matrix3<T>, p: &nalgebra::Vector3<T>) -> Matrix6<T> {
    let rt = r.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-(rt * skew(p))));
    x
}

impl Chain {
    /// The joint-space inertia matrix M(θ) (2), armature included, by composite rigid bodies:
    /// I^c_{i−1} += Xᵢᵀ I^c_i Xᵢ, then M_ij = S_jᵀ X…ᵀ I^c_i S_i for j ≤ i.
    pub fn mass_matrix<T: RealField + Copy>(&self, q: &[T], phi: &DVector<f64>) -> DMatrix<T> {
        let n = self.dof();
        let mut m = DMatrix::zeros(n, n);
        self.mass_matrix_into(q, phi, &mut m);
        m
    }

    /// [`Chain::mass_matrix`] into an n×n matrix (resized if its shape differs).
    pub fn mass_matrix_into<T: RealField + Copy>(
        &self,
        q: &[T],
        phi: &DVector<f64>,
        m: &mut DMatrix<T>,
    ) {
        let n = self.dof();
        assert!(q.len() == n && phi.len() == self.parameter_count());
        if m.shape() != (n, n) {
            *m = DMatrix::zeros(n, n);
        }
        let block = |i: usize| &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
        let transforms: PerJoint<Matrix6<T>> = self
            .joints
            .iter()
            .zip(q)
            .map(|(joint, &angle)| {
                let r = lift_matrix::<T>(&joint.origin_rotation) * axis_angle(&joint.axis, angle);
                motion_transform(&r, &lift_vector::<T>(&joint.origin_translation))
            })
            .collect();
        let axes: PerJoint<Vector6<T>> = self
            .joints
            .iter()
            .map(|j| {
                let a = lift_vector::<T>(&j.axis);
                Vector6::new(a.x, a.y, a.z, T::zero(), T::zero(), T::zero())
            })
            .collect();
        let mut composite: PerJoint<Matrix6<T>> =
            (0..n).map(|i| spatial_inertia(block(i))).collect();
        for i in (1..n).rev() {
            let carried = transforms[i].transpose() * composite[i] * transforms[i];
            composite[i - 1] += carried;
        }
        for i in 0..n {
            let mut force = composite[i] * axes[i];
            m[(i, i)] = axes[i].dot(&force) + lift::<T>(block(i)[ARMATURE]);
            for j in (0..i).rev() {
                force = transforms[j + 1].transpose() * force;
                let mij = axes[j].dot(&force);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
        }
    }
}
