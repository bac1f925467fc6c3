//! Controllers: the [`Controller`] trait the closed loop drives, and its implementations. Each
//! sees only the time, the measured joint state, the desired trajectory and its own URDF model
//! ([`crate::robot::Chain`]); none knows the plant's parameters.
//!
//! - [`adaptive`]: the adaptive unit-quaternion tracking law of Tatlicioglu et al. (2005),
//!   (19)–(36), with the corrected Λ and the null-space sub-task controller (39)–(47);
//! - [`osc`]: Khatib's operational-space control with a null-space posture (robosuite's
//!   `OSC_POSE`);
//! - [`computed_torque`]: resolved-acceleration computed torque with the nominal model;
//! - [`pd_gravity`]: a task-space PD through Jᵀ plus nominal gravity compensation.

pub mod adaptive;
pub mod computed_torque;
mod geometry;
pub mod kinds;
pub mod osc;
pub mod pd_gravity;
mod pose_error;
pub mod sampled_data;
pub mod subtask;
mod task_space;

use nalgebra::{DVector, Vector3};

use crate::robot::quaternion::Quaternion;
use crate::robot::{Chain, Jacobian, SingularJacobian};
use crate::trajectory::DesiredState;

pub use adaptive::{
    AdaptiveTick, AutoGains, AutoGainsError, Gains, GammaByKind, LambdaConvention,
    TrackingController, UdDotMethod, derive_auto_gains,
};
pub use computed_torque::ComputedTorqueController;
pub use geometry::Geometry;
pub use osc::OperationalSpaceController;
pub use pd_gravity::PdGravityController;
pub use pose_error::{PoseErrorTracker, PoseErrors, TrackingErrors};
pub use sampled_data::{SAMPLED_DATA_LIMIT, SampledDataCheck};
pub use subtask::{Objective, SubTask, SubTaskEvaluation};
pub use task_space::{
    Baseline, NominalModel, NullSpaceInput, TaskSpaceGains, TaskSpaceLaw, TaskSpaceTick,
};

/// Why a control tick could not produce a torque.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("at t = {time:.4} s: {source} (σ_min(J) = {sigma_min:.3e}); Remark 1 fails")]
    Singular {
        time: f64,
        sigma_min: f64,
        source: SingularJacobian,
    },
}

/// What every controller reports of one tick, for the harness to log and measure. A controller
/// keeps one and overwrites it each tick.
#[derive(Debug, Clone)]
pub struct TickOutput {
    /// The commanded τ, before any actuator saturation.
    pub torque: DVector<f64>,
    /// e_p, e₀, e_v (19), (23) as the controller measures them.
    pub errors: TrackingErrors,
    /// End-effector position p and unit quaternion q (sign-continuous).
    pub position: Vector3<f64>,
    pub quaternion: Quaternion<f64>,
    /// q_d (sign-continuous).
    pub desired_quaternion: Quaternion<f64>,
    /// J(θ), for the harness's monitoring (σ_min, Remark 1).
    pub jacobian: Jacobian<f64>,
    /// Joint velocity projected on the null space, (I − J⁺J)θ̇: the self-motion.
    pub self_motion: DVector<f64>,
    /// The sub-task's β, y_a, h and condition (46), when there is one.
    pub sub_task: Option<SubTaskEvaluation>,
    /// ‖r‖ of a law with a filtered tracking error (the adaptive law's r = u_d − θ̇ (31)).
    pub filtered_error: Option<f64>,
}

impl TickOutput {
    /// The output of no tick yet, for n joints.
    pub fn zeros(n: usize) -> Self {
        Self {
            torque: DVector::zeros(n),
            errors: TrackingErrors {
                e_p: Vector3::zeros(),
                e0: 1.0,
                e_v: Vector3::zeros(),
            },
            position: Vector3::zeros(),
            quaternion: Quaternion::new(1.0, 0.0, 0.0, 0.0),
            desired_quaternion: Quaternion::new(1.0, 0.0, 0.0, 0.0),
            jacobian: Jacobian::zeros(n),
            self_motion: DVector::zeros(n),
            sub_task: None,
            filtered_error: None,
        }
    }
}

/// The parts of a law's Lyapunov function at its last tick that need no knowledge of the plant.
/// The harness, which alone knows the plant's true M and φ, completes V = `tracking` +
/// ½rᵀM r + ½(φ − φ̂)ᵀ Γ⁻¹ (φ − φ̂) (the proof of Theorem 1).
#[derive(Debug, Clone, Copy)]
pub struct LyapunovTerms<'a> {
    /// ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v.
    pub tracking: f64,
    /// The filtered error r of that tick.
    pub r: &'a DVector<f64>,
    /// φ̂ as used by that tick (before its update).
    pub phi_hat: &'a DVector<f64>,
    /// Γ⁻¹, laid out like φ.
    pub gamma_inverse: &'a DVector<f64>,
}

/// The state-dependent plant-free terms of a law's V at a state other than the measured one (the
/// plant's true state, when the measurements are disturbed); φ̂ and Γ⁻¹ are those of
/// [`LyapunovTerms`].
#[derive(Debug, Clone)]
pub struct LyapunovStateTerms {
    /// ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v at that state.
    pub tracking: f64,
    /// r = u_d − θ̇ at that state.
    pub r: DVector<f64>,
}

/// How a law turns the task's rate ẋ into joint motion under perfect tracking, for the task
/// pre-flight's kinematic roll-out: θ̇ = A ẋ + v + h, with A the law's inverse of J, v the
/// self-motion a posture θ* drives, v̇ = (I − A J)(k_p(θ* − θ) − k_d v) (the null-space
/// acceleration of a law that cancels its nominal M̂), and h the sub-task's motion of (43)
/// ([`Controller::sub_task`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicResolution<'a> {
    pub inverse: TaskInverse,
    /// (θ*, k_p in 1/s², k_d in 1/s) of a posture.
    pub posture: Option<(&'a [f64], f64, f64)>,
}

/// The inverse of J a law resolves the task with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskInverse {
    /// J⁺, the pseudo-inverse: u_d of (32), and computed torque's resolved acceleration.
    PseudoInverse,
    /// J̄ = M̂⁻¹JᵀΛ_x on the law's nominal M̂: the operational-space law's.
    DynamicallyConsistent,
}

impl Default for KinematicResolution<'_> {
    /// The paper's u_d of (32): J⁺ and the sub-task's h alone.
    fn default() -> Self {
        Self {
            inverse: TaskInverse::PseudoInverse,
            posture: None,
        }
    }
}

/// A task-space tracking controller: one tick from (t, measured θ, θ̇, desired state) to τ, plus
/// what it wants logged. Everything specific to a law (φ̂, its Lyapunov function, its sub-task)
/// is reached through the optional methods, so the loop holds no law-specific branch.
pub trait Controller {
    /// The kind as scenarios name it: "adaptive", "osc", "computed-torque", "pd-gravity".
    fn kind(&self) -> &'static str;

    /// The controller's own model of the arm.
    fn chain(&self) -> &Chain;

    /// The null-space sub-task, when the controller runs one.
    fn sub_task(&self) -> Option<&SubTask>;

    /// One control tick at time `t`, `dt` before the next one.
    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        dt: f64,
    ) -> Result<&TickOutput, ControlError>;

    /// What the last successful tick reported ([`TickOutput::zeros`] before the first).
    fn last_output(&self) -> &TickOutput;

    /// Whether ticks report a filtered error ([`TickOutput::filtered_error`]).
    fn has_filtered_error(&self) -> bool {
        false
    }

    /// The current parameter estimate φ̂ of a law that adapts one.
    fn parameter_estimate(&self) -> Option<&DVector<f64>> {
        None
    }

    /// The plant-free terms of the law's Lyapunov function at the last tick, for a law whose
    /// stability proof has one.
    fn lyapunov_terms(&self) -> Option<LyapunovTerms<'_>> {
        None
    }

    /// Whether the law's gains suit a control period `dt`: its closed loop linearised at rest at
    /// θ on an arm of joint-space mass matrix `mass` (see [`sampled_data`]). The harness asks
    /// twice: with the plant's true M (armature included), on which it refuses, and with the
    /// law's own nominal M̂, which it reports beside it. `None` for a law that offers no check.
    fn sampled_data(
        &self,
        _q: &[f64],
        _dt: f64,
        _mass: &nalgebra::DMatrix<f64>,
    ) -> Option<SampledDataCheck> {
        None
    }

    /// [`LyapunovStateTerms`] at (t, θ, θ̇), without changing the controller; `None` for a law
    /// without a V (or where u_d is undefined there).
    fn lyapunov_terms_at(
        &self,
        _t: f64,
        _q: &[f64],
        _qd: &[f64],
        _desired: &DesiredState,
    ) -> Option<LyapunovStateTerms> {
        None
    }

    /// How the law resolves the task into joint motion, for the kinematic pre-flight; the
    /// default is the paper's u_d of (32).
    fn kinematic_resolution(&self) -> KinematicResolution<'_> {
        KinematicResolution::default()
    }

    /// The gains the controller derived for itself at the start (`gains = "auto"`), with the
    /// figures they were placed by, for the run's report; `None` for gains as given.
    fn derived_gains(&self) -> Option<&AutoGains> {
        None
    }
}

/// The singular-Jacobian error of a tick at `t`, with σ_min(J) for the message.
pub(crate) fn singular_at(
    chain: &Chain,
    t: f64,
    q: &[f64],
    source: SingularJacobian,
) -> ControlError {
    ControlError::Singular {
        time: t,
        sigma_min: crate::robot::smallest_singular_value(&chain.kinematics(q).jacobian),
        source,
    }
}
