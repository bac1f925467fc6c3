//! The Slotine–Li regressor Y(θ, θ̇, v, a) of (4) and (34):
//! Y φ = M(θ)a + V_m(θ, θ̇)v + G(θ) + F_d θ̇, with V_m the skew-compatible factorisation of
//! `dynamics.rs`.
//!
//! Each body's force I a_r + B(I, v) v_r is linear in its 10 parameters: a 6×10 block K_i in
//! body coordinates, in closed form (`body_regressor`). The torque of joint j ≤ i is the
//! projection of K_i onto joint j's axis, a motion vector S_j re-expressed in body i's
//! coordinates: τ_j += S_jᵀ K_i φ_i. The armature column of joint i is a_i and its viscous column
//! θ̇_i.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::chain::Chain;
use super::dynamics::body_force;
use super::parameters::{ARMATURE, PARAMS_PER_JOINT, VISCOUS};
use super::spatial::{Force, Motion};
use super::{PerJoint, per_joint};

impl Chain {
    /// Y(θ, θ̇, v, a), an n × 12n matrix (φ layout in `parameters`).
    pub fn regressor(&self, q: &[f64], qd: &[f64], v: &[f64], a: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        let mut y = DMatrix::zeros(n, self.parameter_count());
        self.regressor_into(q, qd, v, a, &mut y);
        y
    }

    /// [`Chain::regressor`] into a caller-owned n × 12n matrix (every entry is overwritten).
    pub fn regressor_into(
        &self,
        q: &[f64],
        qd: &[f64],
        v: &[f64],
        a: &[f64],
        y: &mut DMatrix<f64>,
    ) {
        let n = self.dof();
        assert_eq!(
            y.shape(),
            (n, self.parameter_count()),
            "regressor has the wrong shape"
        );
        y.fill(0.0);
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        let mut links = PerJoint::new();
        self.forward_pass(&rotations, qd, v, a, true, &mut links);
        // Axes of joints 0..=i in the coordinates of body i, carried down the chain.
        let mut axes: PerJoint<Motion<f64>> = PerJoint::with_capacity(n);
        for (i, link) in links.iter().enumerate() {
            for axis in axes.iter_mut() {
                *axis = axis.in_child_frame(&link.rotation, &link.origin);
            }
            axes.push(Motion {
                angular: self.joints[i].axis,
                linear: Vector3::zeros(),
            });
            let block = body_regressor(
                &link.velocity,
                &link.reference_velocity,
                &link.reference_acceleration,
            );
            for (k, column) in block.iter().enumerate() {
                let mut out = y.column_mut(PARAMS_PER_JOINT * i + k);
                for (j, axis) in axes.iter().enumerate() {
                    out[j] = axis.angular.dot(&column.moment) + axis.linear.dot(&column.force);
                }
            }
            y[(i, PARAMS_PER_JOINT * i + VISCOUS)] = qd[i];
            y[(i, PARAMS_PER_JOINT * i + ARMATURE)] = a[i];
        }
    }
}

impl Chain {
    /// Y φ and Yᵀ r together, without forming Y (Niemeyer & Slotine, "Performance in adaptive
    /// manipulator control", IJRR 1991), in O(n): one forward pass gives each body's motion; then
    /// * Y φ by the backward force recursion f_i = K_i φ_i + X_{i+1}ᵀ f_{i+1}, τ_i = S_iᵀ f_i
    ///   (plus F_d θ̇_i and I_a a_i), with K_i φ_i the body's Slotine–Li force evaluated directly,
    ///   and
    /// * Yᵀ r block by block: z_i = X_i z_{i−1} + r_i S_i, the motion of all joints up to i weighted
    ///   by r in body i's coordinates, gives (Yᵀr)_i = K_iᵀ z_i (plus θ̇_i r_i and a_i r_i), in
    ///   closed form (`body_regressor_transpose_times`).
    ///
    /// Neither forms the 6×10 blocks K_i: only [`Chain::regressor`] does, so the test that the two
    /// agree compares independent evaluations.
    ///
    /// `torque` and `ytr` are overwritten (n and 12n entries). The adaptive law's tick uses this;
    /// [`Chain::regressor`] stays for `inspect` and the tests, which check the two agree.
    #[allow(clippy::too_many_arguments)]
    pub fn regressor_products(
        &self,
        q: &[f64],
        qd: &[f64],
        v: &[f64],
        a: &[f64],
        phi: &DVector<f64>,
        r: &[f64],
        torque: &mut DVector<f64>,
        ytr: &mut DVector<f64>,
    ) {
        let mut rotations = PerJoint::new();
        self.link_rotations_into(q, &mut rotations);
        self.regressor_products_at(&rotations, qd, v, a, phi, r, torque, ytr);
    }

    /// [`Chain::regressor_products`] at θ given by the joint frames' rotations in their parents'
    /// ([`Chain::link_rotations_into`], or [`Frames::link_rotations`] of a tick that has them
    /// already: sin and cos of θ, and the products with the origin rotations, are then not
    /// evaluated twice).
    ///
    /// [`Frames::link_rotations`]: super::Frames::link_rotations
    #[allow(clippy::too_many_arguments)]
    pub fn regressor_products_at(
        &self,
        link_rotations: &[Matrix3<f64>],
        qd: &[f64],
        v: &[f64],
        a: &[f64],
        phi: &DVector<f64>,
        r: &[f64],
        torque: &mut DVector<f64>,
        ytr: &mut DVector<f64>,
    ) {
        let n = self.dof();
        assert_eq!(phi.len(), self.parameter_count(), "φ has the wrong length");
        assert!(r.len() == n && torque.len() == n && ytr.len() == self.parameter_count());
        let mut links = PerJoint::new();
        self.forward_pass(link_rotations, qd, v, a, true, &mut links);
        let mut own = per_joint(Force::zero(), n);
        let mut z = Motion::zero();
        for (i, link) in links.iter().enumerate() {
            z = z.in_child_frame(&link.rotation, &link.origin).add_scaled(
                &Motion {
                    angular: self.joints[i].axis,
                    linear: Vector3::zeros(),
                },
                r[i],
            );
            let params = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let out = &mut ytr.as_mut_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            body_regressor_transpose_times(
                &link.velocity,
                &link.reference_velocity,
                &link.reference_acceleration,
                &z,
                &mut out[..VISCOUS],
            );
            out[VISCOUS] = qd[i] * r[i];
            out[ARMATURE] = a[i] * r[i];
            // K_i φ_i is the body's Slotine–Li force itself.
            own[i] = body_force(
                params,
                &link.velocity,
                &link.reference_velocity,
                &link.reference_acceleration,
            );
        }
        let mut carried = Force::zero();
        for i in (0..n).rev() {
            let params = &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
            let total = own[i].add(&carried);
            torque[i] = self.joints[i].axis.dot(&total.moment)
                + params[VISCOUS] * qd[i]
                + params[ARMATURE] * a[i];
            carried = total.in_parent_frame(&links[i].rotation, &links[i].origin);
        }
    }
}

/// K_iᵀz into `out` (10 entries) without forming K_i ([`body_regressor`]'s columns dotted with
/// z = [z_ω; z_u], in closed form). With α, β as there, a·(b × c) = b·(c × a) and aᵀS b summed
/// over the symmetric basis:
/// * mass: z_u·β;
/// * first moment, the three entries of β × z_ω + z_u × α_ω + ½(z_u·ω_r)ω + ½(z_u·ω)ω_r
///   − (ω·ω_r)z_u;
/// * rotational inertia: the basis tensors' aᵀS b for the pairs (z_ω, α_ω), (½ z_ω × ω, ω_r)
///   and (½ z_ω × ω_r, ω), summed.
fn body_regressor_transpose_times(
    velocity: &Motion<f64>,
    reference_velocity: &Motion<f64>,
    reference_acceleration: &Motion<f64>,
    z: &Motion<f64>,
    out: &mut [f64],
) {
    let (w, u) = (velocity.angular, velocity.linear);
    let (wr, ur) = (reference_velocity.angular, reference_velocity.linear);
    let alpha = reference_acceleration.add_scaled(&velocity.cross_motion(reference_velocity), -0.5);
    let beta = alpha.linear + (w.cross(&ur) + wr.cross(&u)) * 0.5;
    let (zw, zu) = (z.angular, z.linear);
    out[0] = zu.dot(&beta);
    let first_moment = beta.cross(&zw)
        + zu.cross(&alpha.angular)
        + w * (0.5 * zu.dot(&wr))
        + wr * (0.5 * zu.dot(&w))
        - zu * w.dot(&wr);
    out[1..4].copy_from_slice(first_moment.as_slice());
    let pairs = [
        (zw, alpha.angular),
        (zw.cross(&w) * 0.5, wr),
        (zw.cross(&wr) * 0.5, w),
    ];
    let mut rotational = [0.0; 6];
    for (a, b) in &pairs {
        rotational[0] += a.x * b.x;
        rotational[1] += a.y * b.y;
        rotational[2] += a.z * b.z;
        rotational[3] += a.x * b.y + a.y * b.x;
        rotational[4] += a.x * b.z + a.z * b.x;
        rotational[5] += a.y * b.z + a.z * b.y;
    }
    out[4..10].copy_from_slice(&rotational);
}

/// K with K φ_i = I(a_r − ½ v × v_r) + ½[v ×* (I v_r) + v_r ×* (I v)], column by column in closed
/// form. With v = [ω; u], v_r = [ω_r; u_r], α = a_r − ½ v × v_r and
/// β = α_u + ½(ω × u_r + ω_r × u) (the identity [a×][b×] = b aᵀ − (a·b)I does the rest):
/// * mass: [0; β];
/// * first moment h = e: [e × β; α_ω × e + ½(ω_r (ω·e) + ω (ω_r·e)) − (ω·ω_r) e];
/// * rotational inertia S (symmetric basis): [S α_ω + ½(ω × S ω_r + ω_r × S ω); 0].
fn body_regressor(
    velocity: &Motion<f64>,
    reference_velocity: &Motion<f64>,
    reference_acceleration: &Motion<f64>,
) -> [Force<f64>; 10] {
    let (w, u) = (velocity.angular, velocity.linear);
    let (wr, ur) = (reference_velocity.angular, reference_velocity.linear);
    let alpha = reference_acceleration.add_scaled(&velocity.cross_motion(reference_velocity), -0.5);
    let beta = alpha.linear + (w.cross(&ur) + wr.cross(&u)) * 0.5;
    let w_dot_wr = w.dot(&wr);
    let first_moment = |e: Vector3<f64>| Force {
        moment: e.cross(&beta),
        force: alpha.angular.cross(&e) + (wr * w.dot(&e) + w * wr.dot(&e)) * 0.5 - e * w_dot_wr,
    };
    // S x for the six symmetric basis tensors (xx, yy, zz, xy, xz, yz).
    let basis = |k: usize, x: &Vector3<f64>| match k {
        0 => Vector3::new(x.x, 0.0, 0.0),
        1 => Vector3::new(0.0, x.y, 0.0),
        2 => Vector3::new(0.0, 0.0, x.z),
        3 => Vector3::new(x.y, x.x, 0.0),
        4 => Vector3::new(x.z, 0.0, x.x),
        _ => Vector3::new(0.0, x.z, x.y),
    };
    let rotational = |k: usize| Force {
        moment: basis(k, &alpha.angular)
            + (w.cross(&basis(k, &wr)) + wr.cross(&basis(k, &w))) * 0.5,
        force: Vector3::zeros(),
    };
    [
        Force {
            moment: Vector3::zeros(),
            force: beta,
        },
        first_moment(Vector3::x()),
        first_moment(Vector3::y()),
        first_moment(Vector3::z()),
        rotational(0),
        rotational(1),
        rotational(2),
        rotational(3),
        rotational(4),
        rotational(5),
    ]
}
