//! The checked `[controller]` table: the model every law shares, and the law with its gains.

use nalgebra::{Matrix3, Vector3};

pub use crate::control::GammaByKind;
use crate::control::{LambdaConvention, UdDotMethod};

#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    pub urdf: crate::models::ModelSource,
    pub tip: Option<String>,
    /// URDF joints off the chain (fingers, other branches) locked at these values instead of
    /// their defaults.
    pub lock: crate::robot::JointLocks,
    pub rate: f64,
    /// Rotor inertia per joint added to the URDF's nominal model (every law uses it).
    pub nominal_armature: Option<Vec<f64>>,
    /// `[controller] base`: the URDF root's pose in the plant's world (rotation, translation);
    /// `None`: they coincide.
    pub base: Option<(Matrix3<f64>, Vector3<f64>)>,
    pub law: ControlLaw,
}

/// `[controller] kind`, with the gains of that law.
#[derive(Debug, Clone, PartialEq)]
pub enum ControlLaw {
    /// The adaptive law of Tatlicioglu et al. (the default).
    Adaptive(AdaptiveSpec),
    /// Operational-space control with a null-space posture.
    Osc(BaselineSpec),
    /// Resolved-acceleration computed torque.
    ComputedTorque(BaselineSpec),
    /// Task-space PD through Jᵀ plus gravity.
    PdGravity(BaselineSpec),
}

impl ControlLaw {
    /// The kind as the scenario names it.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Adaptive(_) => "adaptive",
            Self::Osc(_) => "osc",
            Self::ComputedTorque(_) => "computed-torque",
            Self::PdGravity(_) => "pd-gravity",
        }
    }

    /// Whether the law has a Lyapunov function the harness can probe.
    pub fn has_lyapunov_function(&self) -> bool {
        matches!(self, Self::Adaptive(_))
    }
}

/// The adaptive law's options and gains.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveSpec {
    pub lambda: LambdaConvention,
    pub ud_dot: UdDotMethod,
    pub adapt: bool,
    pub initial_parameters: InitialParameters,
    pub gains: AdaptiveGainChoice,
}

/// `[controller.gains]` of the adaptive law, or `gains = "auto"`.
#[derive(Debug, Clone, PartialEq)]
pub enum AdaptiveGainChoice {
    Given(AdaptiveGains),
    /// Derived at the start (`control::derive_auto_gains`).
    Auto,
}

/// K₁, K₂ (32), K_r (29) and Γ (30).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveGains {
    pub k1: Vector3<f64>,
    pub k2: Vector3<f64>,
    pub kr: Vec<f64>,
    pub gamma: GammaByKind,
}

/// φ̂(0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialParameters {
    Zero,
    /// The URDF's nominal φ times a factor.
    Nominal {
        scale: f64,
    },
}

/// A baseline's task-space gains over [position; orientation] and its null-space term.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineSpec {
    pub kp: [f64; 6],
    pub kd: [f64; 6],
    /// Damping of the self-motion (or of its following the sub-task's h).
    pub null_damping: f64,
    /// osc only: a preferred configuration and its stiffness. Without one (and without a
    /// sub-task) osc holds the start configuration with [`OSC_START_POSTURE_STIFFNESS`], as
    /// robosuite does.
    pub posture: Option<PostureSpec>,
}

/// The stiffness of osc's posture toward the start configuration, when the scenario gives neither
/// a posture nor a sub-task (robosuite's kp_null).
pub const OSC_START_POSTURE_STIFFNESS: f64 = 10.0;

#[derive(Debug, Clone, PartialEq)]
pub struct PostureSpec {
    pub target: Vec<f64>,
    pub stiffness: f64,
}
