//! Small rigid-body helpers, generic over the scalar so dual numbers flow through them.
//!
//! Spatial vectors are pairs (angular, linear) of 3-vectors, in the coordinates of one frame;
//! a motion vector's linear part is the velocity of the point at that frame's origin.

use nalgebra::{Matrix3, RealField, Vector3};

/// A constant lifted into the scalar type.
#[inline]
pub fn lift<T: RealField + Copy>(x: f64) -> T {
    T::from_subset(&x)
}

/// Lifts a constant vector.
#[inline]
pub fn lift_vector<T: RealField + Copy>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(lift)
}

/// Lifts a constant matrix.
#[inline]
pub fn lift_matrix<T: RealField + Copy>(m: &Matrix3<f64>) -> Matrix3<T> {
    m.map(lift)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
pub fn axis_angle<T: RealField + Copy>(axis: &Vector3<f64>, angle: T) -> Matrix3<T> {
    let (s, c) = angle.sin_cos();
    let a = lift_vector::<T>(axis);
    let one_minus_c = T::one() - c;
    let mut r = a * a.transpose() * one_minus_c;
    r[(0, 0)] += c;
    r[(1, 1)] += c;
    r[(2, 2)] += c;
    r[(1, 0)] += s * a.z;
    r[(0, 1)] -= s * a.z;
    r[(0, 2)] += s * a.y;
    r[(2, 0)] -= s * a.y;
    r[(2, 1)] += s * a.x;
    r[(1, 2)] -= s * a.x;
    r
}

/// A spatial motion (velocity or acceleration): angular part, linear part at the frame origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T: RealField + Copy> {
    pub angular: Vector3<T>,
    pub linear: Vector3<T>,
}

/// A spatial force: moment about the frame origin, force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force<T: RealField + Copy> {
    pub moment: Vector3<T>,
    pub force: Vector3<T>,
}

impl<T: RealField + Copy> Motion<T> {
    pub fn zero() -> Self {
        Self {
            angular: Vector3::zeros(),
            linear: Vector3::zeros(),
        }
    }

    /// Motion cross product `self × other`.
    pub fn cross_motion(&self, other: &Self) -> Self {
        Self {
            angular: self.angular.cross(&other.angular),
            linear: self.angular.cross(&other.linear) + self.linear.cross(&other.angular),
        }
    }

    /// Force cross product `self ×* f`.
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            moment: self.angular.cross(&f.moment) + self.linear.cross(&f.force),
            force: self.angular.cross(&f.force),
        }
    }

    /// Re-expresses a motion given in a parent frame in the coordinates of a child frame whose
    /// rotation and origin in the parent are `rotation`, `origin`.
    pub fn in_child_frame(&self, rotation: &Matrix3<T>, origin: &Vector3<T>) -> Self {
        Self {
            angular: rotation.tr_mul(&self.angular),
            linear: rotation.tr_mul(&(self.linear + self.angular.cross(origin))),
        }
    }

    pub fn add_scaled(&self, other: &Self, s: T) -> Self {
        Self {
            angular: self.angular + other.angular * s,
            linear: self.linear + other.linear * s,
        }
    }
}

impl<T: RealField + Copy> Force<T> {
    pub fn zero() -> Self {
        Self {
            moment: Vector3::zeros(),
            force: Vector3::zeros(),
        }
    }

    /// Re-expresses a force given in a child frame (rotation, origin in the parent) in the parent.
    pub fn in_parent_frame(&self, rotation: &Matrix3<T>, origin: &Vector3<T>) -> Self {
        let force = rotation * self.force;
        Self {
            moment: rotation * self.moment + origin.cross(&force),
            force,
        }
    }

    pub fn add(&self, other: &Self) -> Self {
        Self {
            moment: self.moment + other.moment,
            force: self.force + other.force,
        }
    }
}
