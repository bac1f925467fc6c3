//! The controller's own model of the arm, built from a URDF: kinematics, Jacobians, the
//! pseudo-inverse and null-space projector, and the linear-in-parameters dynamics with its
//! Slotine–Li regressor. Nothing here knows of MuJoCo.

mod chain;
mod crba;
mod dynamics;
mod error;
mod kinematics;
pub mod parameters;
mod pseudo_inverse;
pub mod quaternion;
mod regressor;
pub(crate) mod spatial;
mod urdf;

pub use chain::{Chain, ChainJoint, LockReason, LockedJoint, MergedLink};
pub use error::RobotModelError;
pub use kinematics::{Jacobian, Kinematics};
pub use parameters::RigidInertia;
pub use pseudo_inverse::{
    PseudoInverse, SingularJacobian, null_space_projector, pseudo_inverse, smallest_singular_value,
};
pub use urdf::{
    JointLocks, MIN_JOINTS, chain_from_urdf_file, chain_from_urdf_file_locked, chain_from_urdf_str,
    chain_from_urdf_str_locked,
};
