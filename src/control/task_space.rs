//! What the baseline controllers share: a task-space PD with feed-forward on the pose error, and
//! the null-space input (self-motion damping, a posture, or a sub-task's h of (43)).

use nalgebra::{DMatrix, DVector, Vector3, Vector6};

use super::geometry::Geometry;
use super::pose_error::{PoseErrorTracker, PoseErrors};
use super::sampled_data::{SampledDataCheck, general_second_order_figure};
use super::subtask::{SubTask, SubTaskEvaluation};
use super::{ControlError, Controller, KinematicResolution, TaskInverse, TickOutput, singular_at};
use crate::robot::{Chain, Jacobian};
use crate::trajectory::DesiredState;

/// Diagonal gains of a task-space PD over [position; orientation].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpaceGains {
    /// K_p: N/m and N·m/rad (pd-gravity), or 1/s² (osc, computed-torque).
    pub kp: Vector6<f64>,
    /// K_d: N·s/m and N·m·s/rad (pd-gravity), or 1/s (osc, computed-torque).
    pub kd: Vector6<f64>,
}

/// What a baseline does with the self-motion: a joint-space vector w that its null-space term
/// projects (as an acceleration for osc and computed-torque, as a torque for pd-gravity).
#[derive(Debug, Clone)]
pub enum NullSpaceInput {
    /// w = −k θ̇: damps the self-motion.
    Damping { gain: f64 },
    /// w = k_p(θ* − θ) − k_d θ̇: robosuite's null-space posture.
    Posture {
        target: Vec<f64>,
        stiffness: f64,
        damping: f64,
    },
    /// w = k_d(h − θ̇) with h = k_s1 α y_a² N∇β of (43): the self-motion follows the sub-task's
    /// ascent of β, as the adaptive law's u_d does.
    SubTask { task: SubTask, damping: f64 },
}

impl NullSpaceInput {
    /// w at this state, and the sub-task's evaluation when there is one.
    pub fn evaluate(
        &self,
        chain: &Chain,
        geometry: &Geometry,
        q: &[f64],
        qd: &[f64],
    ) -> (DVector<f64>, Option<SubTaskEvaluation>) {
        let qd_vec = DVector::from_column_slice(qd);
        match self {
            Self::Damping { gain } => (-qd_vec * *gain, None),
            Self::Posture {
                target,
                stiffness,
                damping,
            } => {
                let offset =
                    DVector::from_iterator(q.len(), target.iter().zip(q).map(|(t, x)| t - x));
                (offset * *stiffness - qd_vec * *damping, None)
            }
            Self::SubTask { task, damping } => {
                let evaluation = task.evaluate(chain, geometry, q, qd);
                ((&evaluation.h - qd_vec) * *damping, Some(evaluation))
            }
        }
    }

    /// (θ*, k_p, k_d) of a posture.
    pub fn posture(&self) -> Option<(&[f64], f64, f64)> {
        match self {
            Self::Posture {
                target,
                stiffness,
                damping,
            } => Some((target.as_slice(), *stiffness, *damping)),
            _ => None,
        }
    }

    pub fn sub_task(&self) -> Option<&SubTask> {
        match self {
            Self::SubTask { task, .. } => Some(task),
            _ => None,
        }
    }

    /// (stiffness, damping) of w's feedback on the self-motion, linearised at rest: a sub-task's
    /// h is a slow drift, so only its damping counts.
    pub fn gains(&self) -> (f64, f64) {
        match self {
            Self::Damping { gain } => (0.0, *gain),
            Self::Posture {
                stiffness, damping, ..
            } => (*stiffness, *damping),
            Self::SubTask { damping, .. } => (0.0, *damping),
        }
    }
}

/// The closed loop of a baseline linearised at rest, M q̈ + D q̇ + K q = 0, for the sampled-data
/// check.
pub struct ClosedLoop {
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
}

impl ClosedLoop {
    /// M q̈ = −P(K_d J q̇ + K_p J q) − Q(k_d q̇ + k_p q), with the task map P (n × 6: Jᵀ for a
    /// torque-level law, J⁺ or J̄ where the nominal model cancels M = I) and the null-space map
    /// Q (N or I − J̄J) carrying the null-space input's (stiffness, damping) `null`.
    pub fn new(
        mass: DMatrix<f64>,
        task_map: &DMatrix<f64>,
        null_map: &DMatrix<f64>,
        jacobian: &Jacobian<f64>,
        gains: &TaskSpaceGains,
        null: (f64, f64),
    ) -> Self {
        let n = jacobian.ncols();
        // K J: each gain scales its row of J.
        let scaled =
            |k: &Vector6<f64>| DMatrix::from_fn(6, n, |row, col| k[row] * jacobian[(row, col)]);
        Self {
            mass,
            damping: task_map * scaled(&gains.kd) + null_map * null.1,
            stiffness: task_map * scaled(&gains.kp) + null_map * null.0,
        }
    }
}

/// The task-space quantities of one baseline tick.
pub struct TaskSpaceTick {
    pub geometry: Geometry,
    pub pose: PoseErrors,
    /// e = [p_d − p; world-frame rotation to go] (see `TrackingErrors::orientation_to_go`).
    pub error: Vector6<f64>,
    /// ė = [ṗ_d − J_pθ̇; ω_d − ω].
    pub error_rate: Vector6<f64>,
    /// [p̈_d; ω̇_d].
    pub feedforward: Vector6<f64>,
    /// J̇θ̇.
    pub j_dot_qd: Vector6<f64>,
}

fn stack(a: Vector3<f64>, b: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

impl TaskSpaceTick {
    pub fn at(
        chain: &Chain,
        tracker: &mut PoseErrorTracker,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
    ) -> Result<Self, ControlError> {
        let geometry =
            Geometry::at(chain, q, qd).map_err(|source| singular_at(chain, t, q, source))?;
        let pose = tracker.track(
            &geometry.kin.tip_position,
            &geometry.kin.tip_rotation,
            desired,
        );
        let qd_vec = DVector::from_column_slice(qd);
        let twist: Vector6<f64> = &geometry.kin.jacobian * &qd_vec;
        let j_dot_qd: Vector6<f64> = &geometry.j_dot * &qd_vec;
        let velocity = twist.fixed_rows::<3>(0).into_owned();
        let omega = twist.fixed_rows::<3>(3).into_owned();
        Ok(Self {
            error: stack(
                pose.errors.e_p,
                pose.errors.orientation_to_go(&desired.rotation),
            ),
            error_rate: stack(
                desired.velocity - velocity,
                desired.angular_velocity - omega,
            ),
            feedforward: stack(desired.acceleration, desired.angular_acceleration),
            j_dot_qd,
            geometry,
            pose,
        })
    }

    /// The commanded task-space acceleration ẍ_d + K_d ė + K_p e.
    pub fn acceleration(&self, gains: &TaskSpaceGains) -> Vector6<f64> {
        self.feedforward
            + gains.kd.component_mul(&self.error_rate)
            + gains.kp.component_mul(&self.error)
    }

    /// What every controller reports, with this tick's torque and sub-task evaluation.
    pub fn output(
        self,
        torque: DVector<f64>,
        qd: &[f64],
        sub_task: Option<SubTaskEvaluation>,
    ) -> TickOutput {
        let self_motion = &self.geometry.projector * DVector::from_column_slice(qd);
        TickOutput {
            torque,
            errors: self.pose.errors,
            position: self.geometry.kin.tip_position,
            quaternion: self.pose.quaternion,
            desired_quaternion: self.pose.desired_quaternion,
            jacobian: self.geometry.kin.jacobian,
            self_motion,
            sub_task,
            filtered_error: None,
        }
    }
}

/// What a baseline needs of the arm: the URDF chain, its nominal φ₀ and the PD gains.
pub struct NominalModel {
    pub chain: Chain,
    pub nominal: DVector<f64>,
    pub gains: TaskSpaceGains,
}

/// A baseline's law: τ from the task-space quantities of the tick and the null-space input w.
pub trait TaskSpaceLaw {
    /// The kind as scenarios name it.
    const KIND: &'static str;
    /// The inverse of J the law resolves the task with (the pre-flight rolls it out).
    const INVERSE: TaskInverse = TaskInverse::PseudoInverse;

    fn torque(
        &self,
        model: &NominalModel,
        task: &TaskSpaceTick,
        t: f64,
        q: &[f64],
        qd: &[f64],
        w: DVector<f64>,
    ) -> Result<DVector<f64>, ControlError>;

    /// The law's closed loop on its nominal model, linearised at rest at θ, with the null-space
    /// input's (stiffness, damping) `null`; `None` where it cannot be formed (a singular M̂).
    fn closed_loop(
        &self,
        model: &NominalModel,
        geometry: &Geometry,
        q: &[f64],
        null: (f64, f64),
    ) -> Option<ClosedLoop>;
}

/// A baseline controller: a [`TaskSpaceLaw`] on the nominal model, with a null-space input.
pub struct Baseline<L> {
    model: NominalModel,
    null_space: NullSpaceInput,
    pose: PoseErrorTracker,
    law: L,
    output: TickOutput,
}

impl<L: TaskSpaceLaw + Default> Baseline<L> {
    /// The law on `chain`'s nominal model (its URDF inertias, damping and nominal armature).
    pub fn new(chain: Chain, gains: TaskSpaceGains, null_space: NullSpaceInput) -> Self {
        Self {
            output: TickOutput::zeros(chain.dof()),
            model: NominalModel {
                nominal: chain.nominal_parameters(),
                chain,
                gains,
            },
            null_space,
            pose: PoseErrorTracker::default(),
            law: L::default(),
        }
    }
}

impl<L: TaskSpaceLaw> Controller for Baseline<L> {
    fn kind(&self) -> &'static str {
        L::KIND
    }

    fn chain(&self) -> &Chain {
        &self.model.chain
    }

    fn sub_task(&self) -> Option<&SubTask> {
        self.null_space.sub_task()
    }

    fn kinematic_resolution(&self) -> KinematicResolution<'_> {
        KinematicResolution {
            inverse: L::INVERSE,
            posture: self.null_space.posture(),
        }
    }

    fn tick(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
        _dt: f64,
    ) -> Result<&TickOutput, ControlError> {
        let chain = &self.model.chain;
        let task = TaskSpaceTick::at(chain, &mut self.pose, t, q, qd, desired)?;
        let (w, sub_task) = self.null_space.evaluate(chain, &task.geometry, q, qd);
        let torque = self.law.torque(&self.model, &task, t, q, qd, w)?;
        self.output = task.output(torque, qd, sub_task);
        Ok(&self.output)
    }

    fn last_output(&self) -> &TickOutput {
        &self.output
    }

    /// The worst dt·|λ|²/(−Re λ) over the modes of the law's closed loop at rest at θ, on an arm
    /// of mass matrix `mass`. The law's loop A q̈ + D q̇ + K q = 0 is written for its nominal arm:
    /// its torque is −T(D q̇ + K q) with A = T⁻¹M̂, so on an arm of mass M it is
    /// T⁻¹M q̈ + D q̇ + K q = 0, A replaced by A M̂⁻¹ M.
    fn sampled_data(&self, q: &[f64], dt: f64, mass: &DMatrix<f64>) -> Option<SampledDataCheck> {
        let chain = &self.model.chain;
        let zero = vec![0.0; q.len()];
        let nominal = chain.mass_matrix(q, &self.model.nominal);
        let figure = Geometry::at(chain, q, &zero)
            .ok()
            .and_then(|g| {
                self.law
                    .closed_loop(&self.model, &g, q, self.null_space.gains())
            })
            .zip(nominal.cholesky())
            .map_or(f64::INFINITY, |(l, nominal)| {
                let on_arm = &l.mass * nominal.solve(mass);
                general_second_order_figure(&on_arm, &l.damping, &l.stiffness, dt)
            });
        Some(SampledDataCheck::new(
            figure,
            "dt·|λ|²/(−Re λ) of the fastest closed-loop mode",
            "raise [controller] rate or lower [controller.gains] kp, kd and null_damping",
        ))
    }
}
