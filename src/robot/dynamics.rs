//! Rigid-body dynamics of the chain in the form the paper assumes, (1)–(4):
//! M(θ)θ̈ + V_m(θ,θ̇)θ̇ + G(θ) + F_d θ̇ = τ, with ½Ṁ − V_m skew-symmetric (3).
//!
//! V_m is the body-level Coriolis factorisation of Echeandia & Wensing (2021): each body
//! contributes B(I, v) = ½(v×* I − I v× + (I v)×̄*), where (f ×̄*) w = w ×* f. Then
//! İ − 2B is skew for every body, which makes Ṁ − 2V_m skew, and B(I, v) v = v ×* I v, so
//! V_m θ̇ is the true Coriolis/centripetal torque. The recursion below evaluates
//! M a + V_m(θ, θ̇) v + G for any reference velocity v and acceleration a in O(n) (a Slotine–Li
//! Newton–Euler pass); `regressor.rs` factors the same pass as Y(θ, θ̇, v, a) φ.

use nalgebra::{DMatrix, DVector, Matrix3, RealField, Vector3};

use super::chain::Chain;
use super::parameters::{ARMATURE, PARAMS_PER_JOINT, VISCOUS};
use super::spatial::{Force, Motion, axis_angle, lift, lift_matrix, lift_vector};
use super::{PerJoint, per_joint};

/// Body-frame quantities of one link from the forward pass.
#[derive(Debug, Clone, Copy)]
pub(super) struct LinkMotion<T: RealField + Copy> {
    /// Rotation and origin of this link's frame in its parent's.
    pub rotation: Matrix3<T>,
    pub origin: Vector3<T>,
    /// Spatial velocity v_i = J_i θ̇.
    pub velocity: Motion<T>,
    /// Reference velocity J_i v.
    pub reference_velocity: Motion<T>,
    /// Reference acceleration J_i a + J̇_i v − g (gravity enters as a base acceleration).
    pub reference_acceleration: Motion<T>,
}

impl Chain {
    /// Forward pass in body coordinates into `out`: v_i, v_r,i = J_i v and a_r,i = J_i a + J̇_i v
    /// (− g). Filled in place, since a returned array of links would be copied.
    /// `link_rotations` are the joint frames' rotations in their parents' at θ
    /// ([`Chain::link_rotations_into`]).
    pub(super) fn forward_pass<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        qd: &[T],
        v: &[T],
        a: &[T],
        with_gravity: bool,
        out: &mut PerJoint<LinkMotion<T>>,
    ) {
        let n = self.dof();
        assert!(link_rotations.len() == n && qd.len() == n && v.len() == n && a.len() == n);
        out.clear();
        let mut velocity = Motion::zero();
        let mut reference_velocity = Motion::zero();
        let mut reference_acceleration = Motion {
            angular: Vector3::zeros(),
            linear: if with_gravity {
                -lift_vector::<T>(&self.gravity)
            } else {
                Vector3::zeros()
            },
        };
        for (i, (joint, &rotation)) in self.joints.iter().zip(link_rotations).enumerate() {
            let origin = lift_vector::<T>(&joint.origin_translation);
            let axis = Motion {
                angular: lift_vector::<T>(&joint.axis),
                linear: Vector3::zeros(),
            };
            velocity = velocity
                .in_child_frame(&rotation, &origin)
                .add_scaled(&axis, qd[i]);
            reference_velocity = reference_velocity
                .in_child_frame(&rotation, &origin)
                .add_scaled(&axis, v[i]);
            let joint_reference = Motion {
                angular: axis.angular * v[i],
                linear: Vector3::zeros(),
            };
            reference_acceleration = reference_acceleration
                .in_child_frame(&rotation, &origin)
                .add_scaled(&axis, a[i]);
            let bias = velocity.cross_motion(&joint_reference);
            reference_acceleration.angular += bias.angular;
            reference_acceleration.linear += bias.linear;
            out.push(LinkMotion {
                rotation,
                origin,
                velocity,
                reference_velocity,
                reference_acceleration,
            });
        }
    }

    /// M(θ)a + V_m(θ, θ̇)v + G(θ) + F_d θ̇ with parameters φ (layout in `parameters`).
    pub fn inverse_dynamics<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        a: &[T],
        phi: &DVector<f64>,
    ) -> DVector<T> {
        self.slotine_li_torque(q, qd, v, a, phi, Terms::ALL)
    }

    /// [`Chain::inverse_dynamics`] into `out`, without allocating.
    pub fn inverse_dynamics_into<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        a: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        self.slotine_li_torque_into(q, qd, v, a, phi, Terms::ALL, out);
    }

    /// The Slotine–Li Newton–Euler pass: M a + V_m v, plus G and F_d θ̇ as `terms` asks.
    fn slotine_li_torque<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        a: &[T],
        phi: &DVector<f64>,
        terms: Terms,
    ) -> DVector<T> {
        let mut tau = DVector::zeros(self.dof());
        self.slotine_li_torque_into(q, qd, v, a, phi, terms, tau.as_mut_slice());
        tau
    }

    /// [`Chain::slotine_li_torque`] into `tau` (n entries), without allocating.
    #[allow(clippy::too_many_arguments)]
    fn slotine_li_torque_into<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        a: &[T],
        phi: &DVector<f64>,
        terms: Terms,
        tau: &mut [T],
    ) {
        let n = self.dof();
        assert_eq!(phi.len(), self.parameter_count(), "φ has the wrong length");
        assert_eq!(tau.len(), n, "τ has one entry per joint");
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        let mut links = PerJoint::new();
        self.forward_pass(&rotations, qd, v, a, terms.gravity, &mut links);
        let mut carried = Force::<T>::zero();
        for i in (0..n).rev() {
            let block = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let link = &links[i];
            let own = body_force(
                block,
                &link.velocity,
                &link.reference_velocity,
                &link.reference_acceleration,
            );
            let total = own.add(&carried);
            let axis = lift_vector::<T>(&self.joints[i].axis);
            tau[i] = axis.dot(&total.moment) + lift::<T>(block[ARMATURE]) * a[i];
            if terms.viscous {
                tau[i] += lift::<T>(block[VISCOUS]) * qd[i];
            }
            carried = total.in_parent_frame(&link.rotation, &link.origin);
        }
    }

    /// M(θ)a in one Newton–Euler pass (armature included), without forming M.
    pub fn mass_times<T: RealField + Copy>(
        &self,
        q: &[T],
        a: &[T],
        phi: &DVector<f64>,
    ) -> DVector<T> {
        let mut out = DVector::zeros(self.dof());
        self.mass_times_into(q, a, phi, out.as_mut_slice());
        out
    }

    /// [`Chain::mass_times`] into `out`, without allocating.
    pub fn mass_times_into<T: RealField + Copy>(
        &self,
        q: &[T],
        a: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        self.mass_times_at(&rotations, a, phi, out);
    }

    /// [`Chain::mass_times_into`] at θ given by the joint frames' rotations in their parents'
    /// ([`Chain::link_rotations_into`], or the [`Frames::link_rotations`] a caller has already):
    /// sin and cos of θ are not evaluated again.
    ///
    /// [`Frames::link_rotations`]: super::Frames::link_rotations
    pub fn mass_times_at<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        a: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        self.resting_pass(link_rotations, a, &Vector3::zeros(), phi, out);
    }

    /// The Newton–Euler pass of an arm at rest (every velocity zero): M(θ)a + (the torque of a
    /// base acceleration `base`), carrying only the accelerations αᵢ = Xᵢαᵢ₋₁ + Sᵢaᵢ (α₀ = base)
    /// and the forces fᵢ = Iᵢαᵢ + Xᵢ₊₁ᵀfᵢ₊₁. The general pass's velocity terms are exactly zero
    /// at rest, so it gives the same numbers for a third of the work; M a and G(θ) (base = −g,
    /// a = 0) use it.
    fn resting_pass<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        a: &[T],
        base: &Vector3<T>,
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let n = self.dof();
        assert_eq!(phi.len(), self.parameter_count(), "φ has the wrong length");
        assert!(link_rotations.len() == n && a.len() == n && out.len() == n);
        let mut links: PerJoint<(Matrix3<T>, Vector3<T>, Motion<T>)> = PerJoint::new();
        let mut acceleration = Motion {
            angular: Vector3::zeros(),
            linear: *base,
        };
        for ((joint, &rotation), &rate) in self.joints.iter().zip(link_rotations).zip(a) {
            let origin = lift_vector::<T>(&joint.origin_translation);
            acceleration = acceleration.in_child_frame(&rotation, &origin);
            acceleration.angular += lift_vector::<T>(&joint.axis) * rate;
            links.push((rotation, origin, acceleration));
        }
        let mut carried = Force::<T>::zero();
        for i in (0..n).rev() {
            let block = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let (rotation, origin, acceleration) = &links[i];
            let total = inertia_times(block, acceleration).add(&carried);
            let axis = lift_vector::<T>(&self.joints[i].axis);
            out[i] = axis.dot(&total.moment) + lift::<T>(block[ARMATURE]) * a[i];
            carried = total.in_parent_frame(rotation, origin);
        }
    }

    /// The gravity torque G(θ) (1): the torque that holds the arm at rest.
    pub fn gravity_torque<T: RealField + Copy>(&self, q: &[T], phi: &DVector<f64>) -> DVector<T> {
        let mut out = DVector::zeros(self.dof());
        self.gravity_torque_into(q, phi, out.as_mut_slice());
        out
    }

    /// [`Chain::gravity_torque`] into `out`, without allocating.
    pub fn gravity_torque_into<T: RealField + Copy>(
        &self,
        q: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        self.gravity_torque_at(&rotations, phi, out);
    }

    /// [`Chain::gravity_torque_into`] at θ given by the link rotations, as for
    /// [`Chain::mass_times_at`].
    pub fn gravity_torque_at<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let zero = per_joint(T::zero(), self.dof());
        let base = -lift_vector::<T>(&self.gravity);
        self.resting_pass(link_rotations, &zero, &base, phi, out);
    }

    /// V_m(θ, θ̇) v, the Coriolis/centripetal term of (1) applied to v.
    pub fn coriolis_times<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        phi: &DVector<f64>,
    ) -> DVector<T> {
        let mut out = DVector::zeros(self.dof());
        self.coriolis_times_into(q, qd, v, phi, out.as_mut_slice());
        out
    }

    /// [`Chain::coriolis_times`] into `out`, without allocating.
    pub fn coriolis_times_into<T: RealField + Copy>(
        &self,
        q: &[T],
        qd: &[T],
        v: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let zero = per_joint(T::zero(), self.dof());
        self.slotine_li_torque_into(q, qd, v, &zero, phi, Terms::INERTIAL, out);
    }

    /// The kinetic energy T = ½xᵀM(θ)x at joint velocity x, in O(n) and without M: ½Σ v_k·I_k v_k
    /// over the bodies' spatial velocities at x, plus the rotors' ½I_a xᵢ².
    pub fn kinetic_energy<T: RealField + Copy>(&self, q: &[T], x: &[T], phi: &DVector<f64>) -> T {
        assert_eq!(phi.len(), self.parameter_count(), "φ has the wrong length");
        assert!(q.len() == self.dof() && x.len() == self.dof());
        let mut velocity = Motion::zero();
        let mut twice = T::zero();
        for (i, ((joint, &angle), &rate)) in self.joints.iter().zip(q).zip(x).enumerate() {
            let block = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let rotation =
                lift_matrix::<T>(&joint.origin_rotation) * axis_angle(&joint.axis, angle);
            let origin = lift_vector::<T>(&joint.origin_translation);
            velocity = velocity.in_child_frame(&rotation, &origin);
            velocity.angular += lift_vector::<T>(&joint.axis) * rate;
            let momentum = inertia_times(block, &velocity);
            twice += velocity.angular.dot(&momentum.moment)
                + velocity.linear.dot(&momentum.force)
                + lift::<T>(block[ARMATURE]) * rate * rate;
        }
        twice * lift(0.5)
    }

    /// ∂T/∂θ for the kinetic energy T = ½xᵀM(θ)x at joint velocity x, in O(n) and without M:
    /// (∂T/∂θ)ᵢ = (vᵢ × Sᵢ)·Hᵢ, with vᵢ the spatial velocity of body i at x, Sᵢ joint i's axis and
    /// Hᵢ = Σ_{k≥i} I_k v_k the momentum of the bodies it carries (all in body i's coordinates).
    /// It follows from ∂S_j/∂θᵢ = Sᵢ × S_j (j ≥ i) and ∂I_k/∂θᵢ = Sᵢ×*I_k − I_k Sᵢ× in a fixed
    /// frame: the terms of every k ≥ i collapse to −(Sᵢ × vᵢ)·I_k v_k. The armature's ½I_a xᵢ²
    /// does not depend on θ. `out` gets n entries; allocates nothing.
    pub fn kinetic_energy_gradient_into<T: RealField + Copy>(
        &self,
        q: &[T],
        x: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        self.kinetic_energy_gradient_at(&rotations, x, phi, out);
    }

    /// [`Chain::kinetic_energy_gradient_into`] at θ given by the joint frames' rotations in
    /// their parents', as for [`Chain::mass_times_at`].
    pub fn kinetic_energy_gradient_at<T: RealField + Copy>(
        &self,
        link_rotations: &[Matrix3<T>],
        x: &[T],
        phi: &DVector<f64>,
        out: &mut [T],
    ) {
        let n = self.dof();
        assert_eq!(phi.len(), self.parameter_count(), "φ has the wrong length");
        assert_eq!(out.len(), n, "∂T/∂θ has one entry per joint");
        assert_eq!(link_rotations.len(), n, "one rotation per joint");
        // Velocities only: the general forward pass would also carry two zero motions.
        let mut links: PerJoint<(Matrix3<T>, Vector3<T>, Motion<T>)> = PerJoint::new();
        let mut velocity = Motion::zero();
        for ((joint, &rotation), &rate) in self.joints.iter().zip(link_rotations).zip(x) {
            let origin = lift_vector::<T>(&joint.origin_translation);
            velocity = velocity.in_child_frame(&rotation, &origin);
            velocity.angular += lift_vector::<T>(&joint.axis) * rate;
            links.push((rotation, origin, velocity));
        }
        let mut carried = Force::<T>::zero();
        for i in (0..n).rev() {
            let block = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let (rotation, origin, velocity) = &links[i];
            let momentum = inertia_times(block, velocity).add(&carried);
            // v × S for S = (a, 0): (ω × a, u × a).
            let axis = lift_vector::<T>(&self.joints[i].axis);
            let (angular, linear) = (velocity.angular.cross(&axis), velocity.linear.cross(&axis));
            out[i] = angular.dot(&momentum.moment) + linear.dot(&momentum.force);
            carried = momentum.in_parent_frame(rotation, origin);
        }
    }

    /// The Coriolis matrix V_m(θ, θ̇) of (1), column by column.
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64], phi: &DVector<f64>) -> DMatrix<f64> {
        let n = self.dof();
        let mut out = DMatrix::zeros(n, n);
        let mut unit = vec![0.0; n];
        for k in 0..n {
            unit[k] = 1.0;
            out.set_column(k, &self.coriolis_times(q, qd, &unit, phi));
            unit[k] = 0.0;
        }
        out
    }
}

/// Which terms beyond M a + V_m v a Newton–Euler pass includes.
#[derive(Debug, Clone, Copy)]
struct Terms {
    gravity: bool,
    viscous: bool,
}

impl Terms {
    const ALL: Self = Self {
        gravity: true,
        viscous: true,
    };
    const INERTIAL: Self = Self {
        gravity: false,
        viscous: false,
    };
}

/// I x for the spatial inertia of one link's 10 standard parameters (about its frame origin):
/// [I_o ω + h × u; m u − h × ω] for x = [ω; u].
fn inertia_times<T: RealField + Copy>(p: &[f64], x: &Motion<T>) -> Force<T> {
    BodyParameters::new(p).times(x)
}

/// One link's 10 inertial parameters (m, h, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz), read once for
/// several products.
struct BodyParameters<T: RealField + Copy> {
    mass: T,
    first_moment: Vector3<T>,
    rotational: [T; 6],
}

impl<T: RealField + Copy> BodyParameters<T> {
    #[inline]
    fn new(p: &[f64]) -> Self {
        Self {
            mass: lift(p[0]),
            first_moment: Vector3::new(lift(p[1]), lift(p[2]), lift(p[3])),
            rotational: std::array::from_fn(|k| lift(p[4 + k])),
        }
    }

    /// I x = [I_o ω + h × u; m u − h × ω] for x = [ω; u].
    #[inline]
    fn times(&self, x: &Motion<T>) -> Force<T> {
        let [xx, yy, zz, xy, xz, yz] = self.rotational;
        let (m, h) = (self.mass, self.first_moment);
        let w = x.angular;
        let io_w = Vector3::new(
            xx * w.x + xy * w.y + xz * w.z,
            xy * w.x + yy * w.y + yz * w.z,
            xz * w.x + yz * w.y + zz * w.z,
        );
        Force {
            moment: io_w + h.cross(&x.linear),
            force: x.linear * m - h.cross(&w),
        }
    }
}

/// One body's Slotine–Li force I a_r + B(I, v) v_r with B the Echeandia–Wensing factorisation:
/// I(a_r − ½ v × v_r) + ½[v ×* (I v_r) + v_r ×* (I v)].
pub(super) fn body_force<T: RealField + Copy>(
    p: &[f64],
    velocity: &Motion<T>,
    reference_velocity: &Motion<T>,
    reference_acceleration: &Motion<T>,
) -> Force<T> {
    let half: T = lift(0.5);
    let vxw = velocity.cross_motion(reference_velocity);
    let shifted = reference_acceleration.add_scaled(&vxw, -half);
    let body = BodyParameters::new(p);
    let f_a = body.times(&shifted);
    let f_1 = velocity.cross_force(&body.times(reference_velocity));
    let f_2 = reference_velocity.cross_force(&body.times(velocity));
    Force {
        moment: f_a.moment + (f_1.moment + f_2.moment) * half,
        force: f_a.force + (f_1.force + f_2.force) * half,
    }
}
