//! The controller's own model of the arm, built from a URDF: kinematics, Jacobians, the
//! pseudo-inverse and null-space projector, and the linear-in-parameters dynamics with its
//! Slotine–Li regressor. Nothing here knows of MuJoCo.

mod chain;
mod crba;
mod dynamics;
pub mod eigen;
mod error;
mod kinematics;
pub mod parameters;
mod pseudo_inverse;
pub mod quaternion;
mod regressor;
pub(crate) mod spatial;
mod true_arm;
mod urdf;

pub use chain::{Chain, ChainJoint, LockReason, LockedJoint, MergedLink};
pub use error::RobotModelError;
pub use kinematics::{Frames, Jacobian, Kinematics};

/// Chains of up to this many joints keep their per-joint temporaries on the stack: a control
/// tick of the adaptive law allocates nothing.
pub const STACK_JOINTS: usize = 16;

/// One value per joint, on the stack up to [`STACK_JOINTS`] joints.
pub type PerJoint<T> = smallvec::SmallVec<[T; STACK_JOINTS]>;

/// `n` copies of `value`, as a [`PerJoint`].
pub fn per_joint<T: Clone>(value: T, n: usize) -> PerJoint<T> {
    smallvec::smallvec![value; n]
}
pub use parameters::RigidInertia;
pub use pseudo_inverse::{
    PseudoInverse, SingularJacobian, null_space_projector, null_space_projector_into,
    pseudo_inverse, pseudo_inverse_into, smallest_singular_value,
};
pub use true_arm::TrueArm;
pub use urdf::{
    JointLocks, MIN_JOINTS, chain_from_urdf_file, chain_from_urdf_file_locked, chain_from_urdf_str,
    chain_from_urdf_str_locked, check_urdf_str,
};
