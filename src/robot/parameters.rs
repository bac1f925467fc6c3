//! The parameter vector φ of the linear-in-parameters dynamics (4), and its layout.
//!
//! φ has [`PARAMS_PER_JOINT`] = 12 entries per joint i (link i is the link that joint i moves),
//! in this order, all in link i's frame (the joint frame):
//!
//! | offset | parameter |
//! |---|---|
//! | 0 | m — link mass |
//! | 1..4 | m·c — first moment (c: centre of mass) |
//! | 4..10 | I_xx, I_yy, I_zz, I_xy, I_xz, I_yz — rotational inertia about the frame **origin** (tensor entries) |
//! | 10 | F_d — viscous friction coefficient of joint i |
//! | 11 | I_a — rotor inertia (armature) of joint i, reflected to the joint |

use nalgebra::{DVector, Matrix3, Vector3};

/// Entries of φ per joint.
pub const PARAMS_PER_JOINT: usize = 12;
/// Offset of the viscous coefficient in a joint's block.
pub const VISCOUS: usize = 10;
/// Offset of the armature in a joint's block.
pub const ARMATURE: usize = 11;

/// Names of a joint block's entries, for reports.
pub const PARAMETER_NAMES: [&str; PARAMS_PER_JOINT] = [
    "m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "Fd", "Ia",
];

/// A rigid body's inertia in some frame: mass, centre of mass, inertia tensor about the centre of
/// mass (axes of that frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidInertia {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// The same body seen from a parent frame in which this frame has `rotation` and `origin`.
    pub fn in_parent_frame(&self, rotation: &Matrix3<f64>, origin: &Vector3<f64>) -> Self {
        Self {
            mass: self.mass,
            com: origin + rotation * self.com,
            inertia_com: rotation * self.inertia_com * rotation.transpose(),
        }
    }

    /// Inertia tensor about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.inertia_com + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.mass
    }

    /// The 10 standard inertial parameters (m, m·c, I about the origin).
    pub fn standard_parameters(&self) -> [f64; 10] {
        let io = self.inertia_origin();
        let h = self.com * self.mass;
        [
            self.mass,
            h.x,
            h.y,
            h.z,
            io[(0, 0)],
            io[(1, 1)],
            io[(2, 2)],
            io[(0, 1)],
            io[(0, 2)],
            io[(1, 2)],
        ]
    }

    /// Two bodies rigidly joined, both given in the same frame.
    pub fn combine(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let about = |b: &Self| {
            let d = b.com - com;
            b.inertia_com + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Self {
            mass,
            com,
            inertia_com: about(self) + about(other),
        }
    }
}

/// Builds φ from per-link inertias and per-joint viscous and armature terms.
pub fn assemble(links: &[RigidInertia], viscous: &[f64], armature: &[f64]) -> DVector<f64> {
    let n = links.len();
    let mut phi = DVector::zeros(PARAMS_PER_JOINT * n);
    for i in 0..n {
        let block = &mut phi.as_mut_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)];
        block[..10].copy_from_slice(&links[i].standard_parameters());
        block[VISCOUS] = viscous[i];
        block[ARMATURE] = armature[i];
    }
    phi
}
