//! The `Plant` trait: the only way the closed loop touches the simulated robot.
//!
//! It knows nothing of MuJoCo; `crate::mujoco::MujocoPlant` implements it.

use nalgebra::{Matrix3, Vector3};

/// Joints whose commanded torque was clamped to its limit on the last `apply_torques`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SaturatedJoints(u64);

impl SaturatedJoints {
    /// Marks joint `joint` (< 64) as saturated.
    pub fn insert(&mut self, joint: usize) {
        self.0 |= 1 << joint;
    }
    pub fn contains(&self, joint: usize) -> bool {
        joint < 64 && self.0 & (1 << joint) != 0
    }
    pub fn count(&self) -> usize {
        self.0.count_ones() as usize
    }
    pub fn is_empty(&self) -> bool {
        self.0 == 0
    }
}

/// Errors a plant reports to the closed loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("torque vector has {got} entries, the plant has {expected} joints")]
    WrongLength { expected: usize, got: usize },
    #[error("non-finite torque {value} commanded on joint {joint} at t = {time:.6} s")]
    NonFiniteTorque { joint: usize, value: f64, time: f64 },
    #[error("simulation diverged at t = {time:.6} s: {reason}")]
    Diverged { time: f64, reason: String },
    #[error("physics engine error at t = {time:.6} s: {message}")]
    Engine { time: f64, message: String },
}

impl PlantError {
    /// Whether the run should be reported as a divergence (rather than a harness error).
    pub fn is_divergence(&self) -> bool {
        matches!(self, Self::Diverged { .. } | Self::NonFiniteTorque { .. })
    }
}

/// A torque-controlled serial arm with `dof()` revolute joints.
pub trait Plant {
    /// Number of joints (= actuators).
    fn dof(&self) -> usize;
    /// Joint angles, rad.
    fn positions(&self) -> &[f64];
    /// Joint velocities, rad/s.
    fn velocities(&self) -> &[f64];
    /// Torque limit of each joint, N·m (symmetric: |τᵢ| ≤ limitᵢ).
    fn torque_limits(&self) -> &[f64];
    /// Sets the joint torques held until the next call, clamped to the limits; reports which
    /// joints were clamped. A non-finite torque is refused (nothing is applied).
    fn apply_torques(&mut self, torques: &[f64]) -> Result<SaturatedJoints, PlantError>;
    /// Advances the physics by one `timestep()`.
    fn step(&mut self) -> Result<(), PlantError>;
    /// Simulation time, s.
    fn time(&self) -> f64;
    /// Physics timestep, s.
    fn timestep(&self) -> f64;
    /// Each joint's range [lower, upper] as the plant enforces it, rad (±∞ where unlimited).
    fn joint_limits(&self) -> &[[f64; 2]];
    /// The true end-effector pose at the current state, in the plant's world frame: what the arm
    /// really did, which the verdict judges. Never shown to the controller.
    fn end_effector_pose(&mut self) -> Result<(Vector3<f64>, Matrix3<f64>), PlantError>;
}
