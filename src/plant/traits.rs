//! The `Plant` trait: the only way the closed loop touches the simulated robot.
//!
//! It knows nothing of MuJoCo; `crate::mujoco::MujocoPlant` implements it, and so can any
//! other simulator of a torque-controlled arm.

use nalgebra::{DVector, Matrix3, Vector3};

use super::scene::{BodyPose, Scene};
use crate::robot::{Chain, TrueArm};

/// Joints whose commanded torque was clamped to its limit on the last `apply_torques`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SaturatedJoints(u64);

impl SaturatedJoints {
    /// The most joints it can hold: an arm with more is refused when its run is set up.
    pub const CAPACITY: usize = 64;

    /// Marks joint `joint` (< [`Self::CAPACITY`]) as saturated.
    ///
    /// # Panics
    /// For a joint beyond the capacity, which set-up refuses first.
    pub fn insert(&mut self, joint: usize) {
        assert!(
            joint < Self::CAPACITY,
            "joint {joint}: at most {} joints",
            Self::CAPACITY
        );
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
    /// The plant cannot make a change asked of it (a campaign's [`ParameterChange`]).
    #[error("{0}")]
    Unsupported(String),
}

impl PlantError {
    /// Whether the run should be reported as a divergence (rather than a harness error).
    pub fn is_divergence(&self) -> bool {
        matches!(self, Self::Diverged { .. } | Self::NonFiniteTorque { .. })
    }
}

/// A rigid payload welded to the end effector: its mass, its centre of mass in the end-effector
/// frame, and its principal moments about that centre along the axes of the body carrying the
/// frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Vector3<f64>,
}

/// A change a campaign sample makes to the plant's own physical parameters ([`Plant::perturb`]),
/// one value per link or joint. Links are the bodies with mass that an arm joint moves, in the
/// plant's order ([`Plant::link_count`]); joints are the arm's.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterChange {
    /// Each link's mass and its rotational inertia times the link's factor: a denser body of the
    /// same shape.
    LinkMass(Vec<f64>),
    /// Each link's principal moments of inertia times its factor.
    LinkInertia(Vec<f64>),
    /// Added to each link's centre of mass, in its body's frame, m.
    LinkComOffset(Vec<Vector3<f64>>),
    /// Each joint's rotor inertia (armature) times its factor.
    Armature(Vec<f64>),
    /// Each joint's viscous damping times its factor.
    Damping(Vec<f64>),
    /// Each joint's dry friction (MuJoCo's `frictionloss`) times its factor.
    Frictionloss(Vec<f64>),
}

impl ParameterChange {
    /// What it changes, for messages ("the links' masses").
    pub fn describe(&self) -> &'static str {
        match self {
            Self::LinkMass(_) => "the links' masses",
            Self::LinkInertia(_) => "the links' rotational inertias",
            Self::LinkComOffset(_) => "the links' centres of mass",
            Self::Armature(_) => "the joints' rotor inertias",
            Self::Damping(_) => "the joints' viscous damping",
            Self::Frictionloss(_) => "the joints' dry friction",
        }
    }
}

/// A torque-controlled serial arm with `dof()` revolute joints.
///
/// The closed loop reads the state, applies torques and steps through it; the disturbances a
/// scenario describes (payloads, end-effector forces, friction on the plant only) and the truth
/// the verdict judges (the end-effector pose, the true parameters and β) are reached through it
/// too. The last group is what only the harness may know: never shown to the controller.
pub trait Plant: std::any::Any {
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
    /// Sets the arm's joint angles and velocities.
    fn set_state(&mut self, positions: &[f64], velocities: &[f64]) -> Result<(), PlantError>;
    /// Joint torques acting besides the actuators' (plant-side friction), one per joint, held
    /// until the next call.
    fn apply_joint_forces(&mut self, forces: &[f64]);
    /// An external force at the end-effector frame's origin (world axes, N), held until the next
    /// call; `None` removes it.
    fn apply_end_effector_force(&mut self, force: Option<Vector3<f64>>) -> Result<(), PlantError>;
    /// Welds `payload` to the end effector from now on; the state is kept.
    fn attach_payload(&mut self, payload: &Payload) -> Result<(), PlantError>;
    /// The shapes of its bodies, for display (empty for a plant that shows none).
    fn scene(&self) -> Scene;
    /// The pose of each moving body of [`Plant::scene`] (bodies 1, 2, …) at the current state.
    fn body_poses(&self, out: &mut Vec<BodyPose>) -> Result<(), PlantError>;

    /// The true end-effector pose at the current state, in the plant's world frame: what the arm
    /// really did, which the verdict judges.
    fn end_effector_pose(&mut self) -> Result<(Vector3<f64>, Matrix3<f64>), PlantError>;
    /// The plant's true parameters in `chain`'s φ layout (the Lyapunov probe's φ̃ = φ − φ̂); the
    /// state is kept.
    fn true_parameters(&mut self, chain: &Chain) -> Result<DVector<f64>, PlantError>;
    /// The plant's true arm at the current state (its Jacobian of the end-effector frame, mass
    /// matrix, potential energy and joint ranges), from which a sub-task's measure computes the
    /// β the controller's β, from its nominal model, stands for.
    fn true_arm(&mut self) -> Result<TrueArm, PlantError>;

    /// Whether the plant's own actuator models apply friction of their own (a motor model's LuGre
    /// friction and cogging), which [`Plant::add_actuator_friction`] reports. The default: none.
    fn has_actuator_friction(&self) -> bool {
        false
    }

    /// Adds to `out` (one per joint, N·m) the torque the plant's actuator models applied over the
    /// last step beyond the one commanded: the friction the plant itself models, reported beside
    /// the scenario's friction laws. The default adds nothing.
    fn add_actuator_friction(&self, _out: &mut [f64]) {}

    /// ½xᵀM(θ)x for arm joint rates x (one per joint) by the plant's own mass matrix at the
    /// current state θ, when the plant has that matrix at hand without another pass of its
    /// dynamics (MuJoCo's, after the first half of a step has run at θ); `None` otherwise. The
    /// Lyapunov probe uses it, and falls back to the controller's kinematics with the plant's
    /// true φ. The default: `None`.
    fn kinetic_energy(&mut self, _x: &[f64]) -> Option<f64> {
        None
    }

    /// How many links a [`ParameterChange`] addresses: the bodies with mass an arm joint moves.
    /// The default, 0, is a plant whose links a campaign cannot change.
    fn link_count(&self) -> usize {
        0
    }

    /// Applies a campaign sample's changes to the plant's own parameters, in order, the state
    /// kept. A plant that cannot make one refuses it ([`PlantError::Unsupported`], the default
    /// for any change), and the sample is not run.
    fn perturb(&mut self, changes: &[ParameterChange]) -> Result<(), PlantError> {
        match changes.first() {
            None => Ok(()),
            Some(change) => Err(PlantError::Unsupported(format!(
                "this plant cannot change {}",
                change.describe()
            ))),
        }
    }
}
