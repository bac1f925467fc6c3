//! A controller that is not in the paper, written against mjharness's library API only: a
//! damped-least-squares resolved-rate law with nominal gravity compensation.
//!
//! The task-space reference velocity v = [ṗ_d + K_p e_p; ω_d + K_o e_o] (e_o the rotation still
//! to go) is resolved into joint rates by Wampler's damped least squares,
//! θ̇_r = Jᵀ(JJᵀ + λ²I)⁻¹ v, plus the sub-task's h in the null space when the scenario has one,
//! and a joint-velocity servo with gravity compensation from the URDF's nominal model tracks it:
//!
//! τ = K_v (θ̇_r − θ̇) + Ĝ(θ).
//!
//! No inertia, Coriolis or friction model: friction the servo does not see shows as lag.

use nalgebra::{DVector, Matrix6, Vector3, Vector6};
use serde::Deserialize;

use mjharness::config::ScenarioError;
use mjharness::control::kinds::{ControllerContext, TypedKind, controller_kind};
use mjharness::control::{
    ControlError, Controller, Geometry, PoseErrorTracker, SubTask, SubTaskEvaluation, TickOutput,
};
use mjharness::robot::{Chain, smallest_singular_value};
use mjharness::trajectory::DesiredState;

/// The kind's name in scenarios: `[controller] kind = "damped-least-squares"`.
pub const KIND: &str = "damped-least-squares";

/// `[controller.gains]` of the kind (every key optional).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// K_p, 1/s.
    pub kp: f64,
    /// K_o, 1/s.
    pub ko: f64,
    /// K_v per joint, N·m·s/rad: one value for every joint or one per joint.
    pub kv: Vec<f64>,
    /// λ, the damping of the least squares, in J's units (m/rad).
    pub damping: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self {
            kp: 10.0,
            ko: 10.0,
            kv: vec![150.0, 150.0, 150.0, 150.0, 30.0, 30.0, 30.0],
            damping: 0.02,
        }
    }
}

/// The kind's keys of `[controller]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    #[serde(default)]
    pub gains: Gains,
}

/// The law, with its own model of the arm.
pub struct DampedLeastSquares {
    chain: Chain,
    gains: Gains,
    kv: DVector<f64>,
    nominal: DVector<f64>,
    sub_task: Option<SubTask>,
    geometry: Geometry,
    pose: PoseErrorTracker,
    output: TickOutput,
}

/// The kind, for registering: `Registry::builtin().with_controller(kind())`.
pub fn kind() -> TypedKind<
    Config,
    impl Fn(&Config, ControllerContext<'_>) -> Result<DampedLeastSquares, ScenarioError>,
> {
    controller_kind(KIND, |config: &Config, context: ControllerContext<'_>| {
        DampedLeastSquares::new(config, context)
    })
}

impl DampedLeastSquares {
    fn new(config: &Config, context: ControllerContext<'_>) -> Result<Self, ScenarioError> {
        let gains = config.gains.clone();
        let kv = context.per_joint("controller.gains.kv", &gains.kv)?;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(gains.kp) && positive(gains.ko) && kv.iter().all(|&k| positive(k))) {
            return Err(context.error("controller.gains", "kp, ko and kv must be positive"));
        }
        if !(gains.damping.is_finite() && gains.damping >= 0.0) {
            return Err(context.error("controller.gains.damping", "must be zero or positive"));
        }
        let chain = context.chain;
        let n = chain.dof();
        let mut output = TickOutput::zeros(n);
        output.sub_task = context
            .sub_task
            .as_ref()
            .map(|_| SubTaskEvaluation::zeros(n));
        Ok(Self {
            nominal: chain.nominal_parameters(),
            geometry: Geometry::for_chain(&chain),
            kv: DVector::from_vec(kv),
            gains,
            sub_task: context.sub_task,
            pose: PoseErrorTracker::default(),
            output,
            chain,
        })
    }
}

impl Controller for DampedLeastSquares {
    fn kind(&self) -> &'static str {
        KIND
    }

    fn chain(&self) -> &Chain {
        &self.chain
    }

    fn sub_task(&self) -> Option<&SubTask> {
        self.sub_task.as_ref()
    }

    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        _dt: f64,
    ) -> Result<&TickOutput, ControlError> {
        if let Err(source) = self.geometry.update(&self.chain, q, qd) {
            return Err(ControlError::Singular {
                time: t,
                sigma_min: smallest_singular_value(&self.geometry.kin.jacobian),
                source,
            });
        }
        let kin = &self.geometry.kin;
        let pose = self
            .pose
            .track(&kin.tip_position, &kin.tip_rotation, desired);
        let e_o: Vector3<f64> = pose.errors.orientation_to_go(&desired.rotation);
        let mut v = Vector6::zeros();
        v.fixed_rows_mut::<3>(0)
            .copy_from(&(desired.velocity + pose.errors.e_p * self.gains.kp));
        v.fixed_rows_mut::<3>(3)
            .copy_from(&(desired.angular_velocity + e_o * self.gains.ko));
        let j = &kin.jacobian;
        let damped: Matrix6<f64> =
            j * j.transpose() + Matrix6::identity() * self.gains.damping.powi(2);
        let Some(solved) = damped.cholesky().map(|c| c.solve(&v)) else {
            return Err(ControlError::Singular {
                time: t,
                sigma_min: smallest_singular_value(j),
                source: mjharness::robot::SingularJacobian,
            });
        };
        let mut rate_reference: DVector<f64> = j.tr_mul(&solved);
        let velocity = DVector::from_column_slice(qd);
        if let Some(task) = &self.sub_task {
            let evaluation = task.evaluate(&self.chain, &self.geometry, q, qd);
            rate_reference += &evaluation.h;
            self.output.sub_task = Some(evaluation);
        }
        let torque = (rate_reference - &velocity).component_mul(&self.kv)
            + self.chain.gravity_torque(q, &self.nominal);
        let kin = &self.geometry.kin;
        self.output.torque = torque;
        self.output.errors = pose.errors;
        self.output.position = kin.tip_position;
        self.output.quaternion = pose.quaternion;
        self.output.desired_quaternion = pose.desired_quaternion;
        self.output.jacobian.copy_from(&kin.jacobian);
        self.output.self_motion = &self.geometry.projector * velocity;
        Ok(&self.output)
    }

    fn last_output(&self) -> &TickOutput {
        &self.output
    }
}
