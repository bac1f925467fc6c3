//! The joint-space inertia matrix M(θ) by the composite-rigid-body algorithm, generic over the
//! scalar (tests differentiate it with dual numbers).

use nalgebra::{DMatrix, DVector, Matrix3, RealField, Vector3};

use super::PerJoint;
use super::chain::Chain;
use super::parameters::{ARMATURE, PARAMS_PER_JOINT};
use super::quaternion::skew;
use super::spatial::{Force, lift, lift_vector};

/// A rigid body's inertia about a frame's origin, in that frame's coordinates: mass m, first
/// moment h = m c and rotational inertia I_o.
#[derive(Debug, Clone, Copy)]
struct BodyInertia<T: RealField + Copy> {
    mass: T,
    first_moment: Vector3<T>,
    rotational: Matrix3<T>,
}

impl<T: RealField + Copy> BodyInertia<T> {
    /// The 10 standard parameters (m, h, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz) of one link.
    fn from_parameters(p: &[f64]) -> Self {
        let [xx, yy, zz, xy, xz, yz]: [T; 6] = std::array::from_fn(|k| lift(p[4 + k]));
        Self {
            mass: lift(p[0]),
            first_moment: Vector3::new(lift(p[1]), lift(p[2]), lift(p[3])),
            rotational: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// The same body seen from a parent frame in which this frame has rotation R and origin p:
    /// h' = Rh + m p and I'_o = R I_o Rᵀ − m p^×p^× − p^×(Rh)^× − (Rh)^×p^× (from
    /// I_O = −Σ m r^×r^× with r = p + r'). This is Xᵀ I X for the motion transform X from the
    /// parent to this frame, at a fraction of the cost of the 6×6 products.
    fn in_parent_frame(&self, rotation: &Matrix3<T>, origin: &Vector3<T>) -> Self {
        let h = rotation * self.first_moment;
        let (p, hx) = (skew(origin), skew(&h));
        Self {
            mass: self.mass,
            first_moment: h + origin * self.mass,
            rotational: rotation * self.rotational * rotation.transpose()
                - p * p * self.mass
                - p * hx
                - hx * p,
        }
    }

    fn add(&self, other: &Self) -> Self {
        Self {
            mass: self.mass + other.mass,
            first_moment: self.first_moment + other.first_moment,
            rotational: self.rotational + other.rotational,
        }
    }

    /// The spatial force I S of a rotation about `axis` through the origin: [I_o a; a × h].
    fn times_axis(&self, axis: &Vector3<T>) -> Force<T> {
        Force {
            moment: self.rotational * axis,
            force: axis.cross(&self.first_moment),
        }
    }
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
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        self.mass_matrix_at(&rotations, phi, m);
    }

    /// [`Chain::mass_matrix_into`] at θ given by the link rotations ([`Chain::link_rotations_into`],
    /// or the [`Frames::link_rotations`] a caller has already): sin and cos of θ are not
    /// evaluated again.
    ///
    /// [`Frames::link_rotations`]: super::Frames::link_rotations
    pub fn mass_matrix_at<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        phi: &DVector<f64>,
        m: &mut DMatrix<T>,
    ) {
        let n = self.dof();
        assert!(link_rotations.len() == n && phi.len() == self.parameter_count());
        if m.shape() != (n, n) {
            *m = DMatrix::zeros(n, n);
        }
        let block = |i: usize| &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
        // Each link's rotation and origin in its parent's frame.
        let frames: PerJoint<(Matrix3<T>, Vector3<T>)> = self
            .joints
            .iter()
            .zip(link_rotations)
            .map(|(joint, &rotation)| (rotation, lift_vector::<T>(&joint.origin_translation)))
            .collect();
        let axes: PerJoint<Vector3<T>> = self.joints.iter().map(|j| lift_vector(&j.axis)).collect();
        let mut composite: PerJoint<BodyInertia<T>> = (0..n)
            .map(|i| BodyInertia::from_parameters(block(i)))
            .collect();
        for i in (1..n).rev() {
            let (rotation, origin) = &frames[i];
            let carried = composite[i].in_parent_frame(rotation, origin);
            composite[i - 1] = composite[i - 1].add(&carried);
        }
        for i in 0..n {
            let mut force = composite[i].times_axis(&axes[i]);
            m[(i, i)] = axes[i].dot(&force.moment) + lift::<T>(block(i)[ARMATURE]);
            for j in (0..i).rev() {
                let (rotation, origin) = &frames[j + 1];
                force = force.in_parent_frame(rotation, origin);
                let mij = axes[j].dot(&force.moment);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
        }
    }
}
