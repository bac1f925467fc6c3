//! Unit quaternions q = [q₀, q_vᵀ]ᵀ of the end-effector orientation, (5)–(12).

use nalgebra::{Matrix3, Matrix4x3, RealField, Vector3, Vector4};

/// A unit quaternion as [q₀, q_x, q_y, q_z] (scalar first).
pub type Quaternion<T> = Vector4<T>;

/// The skew matrix a^× of (8): a^× b = a × b.
pub fn skew<T: RealField + Copy>(a: &Vector3<T>) -> Matrix3<T> {
    Matrix3::new(
        T::zero(),
        -a.z,
        a.y,
        a.z,
        T::zero(),
        -a.x,
        -a.y,
        a.x,
        T::zero(),
    )
}

/// R(q) = (q₀² − q_vᵀq_v)I₃ + 2q_v q_vᵀ + 2q₀ q_v^× (7).
pub fn rotation_from_quaternion<T: RealField + Copy>(q: &Quaternion<T>) -> Matrix3<T> {
    let q0 = q[0];
    let qv = Vector3::new(q[1], q[2], q[3]);
    let two = T::one() + T::one();
    Matrix3::identity() * (q0 * q0 - qv.dot(&qv))
        + qv * qv.transpose() * two
        + skew(&qv) * (two * q0)
}

/// The unit quaternion of a rotation matrix (Shepperd's method: the branch with the largest
/// pivot, so it is accurate everywhere), with q₀ ≥ 0.
pub fn quaternion_from_rotation<T: RealField + Copy>(r: &Matrix3<T>) -> Quaternion<T> {
    let one = T::one();
    let quarter: T = T::from_subset(&0.25);
    let trace = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let q = if trace > r[(0, 0)] && trace > r[(1, 1)] && trace > r[(2, 2)] {
        let s = (one + trace).sqrt() * (one + one); // s = 4 q0
        Quaternion::new(
            quarter * s,
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        )
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = (one + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt() * (one + one); // s = 4 qx
        Quaternion::new(
            (r[(2, 1)] - r[(1, 2)]) / s,
            quarter * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
        )
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = (one + r[(1, 1)] - r[(0, 0)] - r[(2, 2)]).sqrt() * (one + one); // s = 4 qy
        Quaternion::new(
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            quarter * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
        )
    } else {
        let s = (one + r[(2, 2)] - r[(0, 0)] - r[(1, 1)]).sqrt() * (one + one); // s = 4 qz
        Quaternion::new(
            (r[(1, 0)] - r[(0, 1)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            quarter * s,
        )
    };
    let q = q / q.norm();
    if q[0] < T::zero() { -q } else { q }
}

/// B(q) = ½[−q_vᵀ; q₀I₃ − q_v^×] of (10)–(11): q̇ = B(q)ω with ω in the base frame. For a unit
/// q, (2B)ᵀ(2B) = I₃, the identity (12) up to the factor ½ of this definition.
pub fn b_matrix<T: RealField + Copy>(q: &Quaternion<T>) -> Matrix4x3<T> {
    let half: T = T::from_subset(&0.5);
    let qv = Vector3::new(q[1], q[2], q[3]);
    let lower = Matrix3::identity() * q[0] - skew(&qv);
    let mut b = Matrix4x3::zeros();
    b.fixed_view_mut::<1, 3>(0, 0).copy_from(&(-qv.transpose()));
    b.fixed_view_mut::<3, 3>(1, 0).copy_from(&lower);
    b * half
}

/// Keeps a quaternion signal continuous across the double cover: each new sample is flipped when
/// its dot product with the previous one is negative.
#[derive(Debug, Clone, Default)]
pub struct QuaternionTracker {
    previous: Option<Quaternion<f64>>,
}

impl QuaternionTracker {
    /// Starts on the branch of `reference` (e.g. q_d(0)).
    pub fn starting_near(reference: Quaternion<f64>) -> Self {
        Self {
            previous: Some(reference),
        }
    }

    /// Whether no sample (and no reference) has been seen yet.
    pub fn is_unset(&self) -> bool {
        self.previous.is_none()
    }

    /// The sample on the branch continuous with the previous one, which it then becomes.
    pub fn track(&mut self, q: Quaternion<f64>) -> Quaternion<f64> {
        let q = self.peek(q);
        self.previous = Some(q);
        q
    }

    /// The sample on the branch continuous with the previous one, without remembering it.
    pub fn peek(&self, q: Quaternion<f64>) -> Quaternion<f64> {
        match self.previous {
            Some(p) if p.dot(&q) < 0.0 => -q,
            _ => q,
        }
    }
}
