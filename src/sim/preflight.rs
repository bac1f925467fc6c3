//! The task pre-flight (issue 32): before the first tick, the task is rolled out kinematically
//! from the start configuration and checked on the plant, so that a task that cannot fit is
//! refused in a second, not found by failing a whole run.
//!
//! The roll-out resolves the task as the run's law does with perfect tracking
//! ([`KinematicResolution`]): θ̇ = A(ẋ_d + k e) + (I − A J)(k_θ(θ* − θ) + h), with A the law's
//! inverse of J (J⁺ for u_d of (32) and computed torque, the dynamically consistent J̄ on the
//! nominal M̂ for osc), the posture a baseline pulls its self-motion to, and h the sub-task's
//! null-space motion of (43) when the run has one (so a task that a joint-limit sub-task keeps
//! off its limit is not refused), over the run's duration in steps of 10 ms. Along it the plant's own limits judge it: each joint's margin to
//! the range the plant enforces, σ_min(J), how far the roll-out falls behind the path (reach),
//! and the torque the nominal inverse dynamics needs against the plant's torque limits.
//! Reaching a joint limit refuses the run (`--force` runs it): the law drives the arm along this
//! very motion. Passing below `[criteria] min_sigma` (or a singular Jacobian, where the roll-out
//! stops), coming close to a limit, falling behind the path or needing more torque than the plant
//! has are warnings: the roll-out's self-motion is not the closed loop's, which a sub-task or the
//! dynamics can keep off a singularity that J⁺ alone drifts into.

use nalgebra::{DVector, Vector6};
use serde::Serialize;

use crate::control::subtask::{SubTask, SubTaskEvaluation, SubTaskWorkspace};
use crate::control::{Geometry, KinematicResolution, TaskInverse};
use crate::robot::Chain;
use crate::robot::smallest_singular_value;
use crate::trajectory::Trajectory;

/// The roll-out's step, s (forward Euler, stable at k = 10 1/s), and its most steps: a longer
/// run is checked over its first 20 s, a few periods of any shipped task.
const STEP: f64 = 0.01;
const MAX_STEPS: usize = 2_000;
/// The roll-out's task-error rate k, 1/s: the shipped gains' K₁ = K₂.
const TASK_RATE: f64 = 10.0;
/// A margin below this fraction of a joint's range, σ_min below this multiple of min_sigma, a
/// lag beyond this (m, after the first 5/k s), are warnings.
const NEAR_MARGIN: f64 = 0.02;
const NEAR_SIGMA: f64 = 1.5;
const MAX_LAG: f64 = 5e-3;

/// One joint along the roll-out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointPreflight {
    pub joint: String,
    /// The smallest distance to the plant's range, rad (negative: beyond it), and when.
    pub min_margin: f64,
    pub min_margin_at: f64,
    /// The largest |τ| of the nominal inverse dynamics over the plant's torque limit, and when.
    pub torque_ratio: f64,
    pub torque_ratio_at: f64,
}

/// What the roll-out found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preflight {
    /// The time rolled out, s.
    pub horizon: f64,
    /// When the roll-out met a singular Jacobian and stopped, if it did.
    pub singular_at: Option<f64>,
    pub joints: Vec<JointPreflight>,
    pub min_sigma: f64,
    pub min_sigma_at: f64,
    /// The largest position lag ‖x_d − x‖ after the first 5/k s, m.
    pub max_lag: f64,
}

/// What a roll-out is run on: the controller's model and resolution, the start, the run's
/// length, and the plant's joint and torque limits it is judged against.
pub(super) struct RollOut<'a> {
    pub chain: &'a Chain,
    pub resolution: KinematicResolution<'a>,
    pub sub_task: Option<&'a SubTask>,
    pub q0: &'a [f64],
    pub duration: f64,
    pub joint_limits: &'a [[f64; 2]],
    pub torque_limits: &'a [f64],
}

impl RollOut<'_> {
    /// Rolls `trajectory` out from `q0` over `duration` on `chain` (with `sub_task`'s
    /// null-space motion), judged against the plant's limits, up to the end or the first
    /// singular Jacobian (`singular_at`).
    pub fn run(&self, trajectory: &Trajectory) -> Preflight {
        let Self {
            chain,
            resolution,
            sub_task,
            q0,
            duration,
            joint_limits,
            torque_limits,
        } = *self;
        roll_out(
            chain,
            resolution,
            sub_task,
            q0,
            trajectory,
            duration,
            (joint_limits, torque_limits),
        )
    }

    /// The mirrored or turned variant of `trajectory` (`trajectory::variants`) that fits the
    /// arm with the largest margin: no joint reaches the plant's limit and J⁺ meets no singular
    /// Jacobian in its roll-out, ranked by the smallest margin of any joint. Its name, the
    /// variant and its roll-out; `None` when no variant fits.
    pub fn best_variant(&self, trajectory: &Trajectory) -> Option<(String, Trajectory, Preflight)> {
        crate::trajectory::variants()
            .into_iter()
            .map(|(name, turn)| {
                let variant = trajectory.turned(&turn);
                let p = self.run(&variant);
                (name, variant, p)
            })
            .filter(|(_, _, p)| p.singular_at.is_none() && p.refusal(self.joint_limits).is_none())
            .max_by(|a, b| a.2.smallest_margin().total_cmp(&b.2.smallest_margin()))
    }
}

fn roll_out(
    chain: &Chain,
    resolution: KinematicResolution<'_>,
    sub_task: Option<&SubTask>,
    q0: &[f64],
    trajectory: &Trajectory,
    duration: f64,
    (joint_limits, torque_limits): (&[[f64; 2]], &[f64]),
) -> Preflight {
    let n = chain.dof();
    let steps = ((duration / STEP).ceil() as usize).clamp(1, MAX_STEPS);
    let step = duration.min(STEP * MAX_STEPS as f64) / steps as f64;
    let nominal = chain.nominal_parameters();
    let mut q = q0.to_vec();
    let mut previous = vec![0.0; n];
    let mut joints: Vec<JointPreflight> = chain
        .joints()
        .iter()
        .map(|j| JointPreflight {
            joint: j.name.clone(),
            min_margin: f64::INFINITY,
            min_margin_at: 0.0,
            torque_ratio: 0.0,
            torque_ratio_at: 0.0,
        })
        .collect();
    let (mut min_sigma, mut min_sigma_at, mut max_lag) = (f64::INFINITY, 0.0, 0.0_f64);
    // Storage for every step, so that a long roll-out allocates no more than a short one (but
    // for osc's J̄, formed on M̂ at each step).
    let mut geometry = Geometry::for_chain(chain);
    let mut qd = DVector::zeros(n);
    let mut qdd = vec![0.0; n];
    let mut torque = vec![0.0; n];
    let mut self_motion = DVector::zeros(n);
    let mut workspace = SubTaskWorkspace::new(n);
    let mut evaluation = SubTaskEvaluation::zeros(n);
    let mut singular_at = None;
    let mut reached = 0.0;
    for i in 0..=steps {
        let t = i as f64 * step;
        if geometry.update(chain, &q, &previous).is_err() {
            singular_at = Some(t);
            break;
        }
        reached = t;
        let sigma = smallest_singular_value(&geometry.kin.jacobian);
        if sigma < min_sigma {
            (min_sigma, min_sigma_at) = (sigma, t);
        }
        let d = trajectory.sample(t);
        let kin = &geometry.kin;
        let lag = (d.position - kin.tip_position).norm();
        if t >= 5.0 / TASK_RATE {
            max_lag = max_lag.max(lag);
        }
        let relative = d.rotation * kin.tip_rotation.transpose();
        let e_r = nalgebra::Rotation3::from_matrix_unchecked(relative).scaled_axis();
        let mut x_dot = Vector6::zeros();
        x_dot
            .fixed_rows_mut::<3>(0)
            .copy_from(&(d.velocity + (d.position - kin.tip_position) * TASK_RATE));
        x_dot
            .fixed_rows_mut::<3>(3)
            .copy_from(&(d.angular_velocity + e_r * TASK_RATE));
        resolve(
            chain,
            resolution,
            &geometry,
            &nominal,
            &q,
            &x_dot,
            step,
            &mut self_motion,
            &mut qd,
        );
        if let Some(task) = sub_task {
            task.evaluate_into(
                chain,
                &geometry,
                &q,
                &previous,
                &mut workspace,
                &mut evaluation,
            );
            qd += &evaluation.h;
        }
        for ((a, now), before) in qdd.iter_mut().zip(qd.iter()).zip(&previous) {
            *a = if i == 0 { 0.0 } else { (now - before) / step };
        }
        chain.inverse_dynamics_into(
            &q,
            qd.as_slice(),
            qd.as_slice(),
            &qdd,
            &nominal,
            &mut torque,
        );
        judge_joints(&mut joints, t, (&q, &torque), (joint_limits, torque_limits));
        for (angle, rate) in q.iter_mut().zip(qd.iter()) {
            *angle += rate * step;
        }
        previous.copy_from_slice(qd.as_slice());
    }
    Preflight {
        horizon: reached,
        singular_at,
        joints,
        min_sigma,
        min_sigma_at,
        max_lag,
    }
}

/// Each joint's smallest margin to the plant's range and largest torque need so far, with this
/// step's angles `q` and nominal torques at `t`.
fn judge_joints(
    joints: &mut [JointPreflight],
    t: f64,
    (q, torque): (&[f64], &[f64]),
    (joint_limits, torque_limits): (&[[f64; 2]], &[f64]),
) {
    for (j, joint) in joints.iter_mut().enumerate() {
        let [lo, hi] = joint_limits[j];
        let margin = (q[j] - lo).min(hi - q[j]);
        if margin < joint.min_margin {
            (joint.min_margin, joint.min_margin_at) = (margin, t);
        }
        let ratio = torque[j].abs() / torque_limits[j];
        if ratio > joint.torque_ratio {
            (joint.torque_ratio, joint.torque_ratio_at) = (ratio, t);
        }
    }
}

/// θ̇ = A ẋ + v into `qd`, and the posture's self-motion v advanced by `step` (the sub-task's h
/// is added by the caller: it is already in J's null space), A = J⁺ or J̄ = M̂⁻¹Jᵀ(J M̂⁻¹Jᵀ)⁻¹
/// on the nominal φ; a J̄ that cannot be formed (a singular J M̂⁻¹Jᵀ) falls back to J⁺.
#[allow(clippy::too_many_arguments)]
fn resolve(
    chain: &Chain,
    resolution: KinematicResolution<'_>,
    geometry: &Geometry,
    nominal: &DVector<f64>,
    q: &[f64],
    x_dot: &Vector6<f64>,
    step: f64,
    self_motion: &mut DVector<f64>,
    qd: &mut DVector<f64>,
) {
    let jacobian = &geometry.kin.jacobian;
    let dynamically_consistent = match resolution.inverse {
        TaskInverse::PseudoInverse => None,
        TaskInverse::DynamicallyConsistent => chain
            .mass_matrix(q, nominal)
            .cholesky()
            .map(|m| m.inverse())
            .and_then(|m_inv| {
                let lambda =
                    crate::control::osc::operational_space_inertia(jacobian, &m_inv).ok()?;
                Some(crate::control::osc::dynamically_consistent_inverse(
                    jacobian, &m_inv, &lambda,
                ))
            }),
    };
    let inverse = dynamically_consistent.as_ref().unwrap_or(&geometry.pinv);
    inverse.mul_to(x_dot, qd);
    if let Some((target, stiffness, damping)) = resolution.posture {
        let mut w: DVector<f64> = -&*self_motion * damping;
        for ((w, t), x) in w.iter_mut().zip(target).zip(q) {
            *w += stiffness * (t - x);
        }
        let along_task: Vector6<f64> = jacobian * &w;
        *self_motion += (w - inverse * along_task) * step;
        *qd += &*self_motion;
    }
}

impl Preflight {
    /// The smallest margin of any joint to the plant's range along the roll-out, rad.
    pub fn smallest_margin(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| j.min_margin)
            .fold(f64::INFINITY, f64::min)
    }

    /// One line: the nearest joint limit, the lowest σ_min(J) and the largest torque need.
    pub fn describe(&self) -> String {
        let closest = self
            .joints
            .iter()
            .min_by(|a, b| a.min_margin.total_cmp(&b.min_margin));
        let heaviest = self
            .joints
            .iter()
            .max_by(|a, b| a.torque_ratio.total_cmp(&b.torque_ratio));
        match (closest, heaviest) {
            (Some(c), Some(h)) => format!(
                "kinematic roll-out over {:.1} s: nearest joint limit {} {:.4} rad at t = {:.2} s; \
                 σ_min(J) {:.4} at t = {:.2} s; nominal torque up to {:.0} % of {}'s limit",
                self.horizon,
                c.joint,
                c.min_margin,
                c.min_margin_at,
                self.min_sigma,
                self.min_sigma_at,
                100.0 * h.torque_ratio,
                h.joint
            ),
            _ => format!("kinematic roll-out over {:.1} s", self.horizon),
        }
    }

    /// Why the task cannot fit (a joint reaches the plant's limit), naming the joint, the time
    /// and the margin; `None` when it fits.
    pub fn refusal(&self, joint_limits: &[[f64; 2]]) -> Option<String> {
        let (j, p) = self
            .joints
            .iter()
            .enumerate()
            .filter(|(_, p)| p.min_margin <= 0.0)
            .min_by(|a, b| a.1.min_margin_at.total_cmp(&b.1.min_margin_at))?;
        let [lo, hi] = joint_limits[j];
        Some(format!(
            "the task drives {} (#{}) onto its limit: at t = {:.3} s it is {:.4} rad beyond the \
             plant's range [{lo:.4}, {hi:.4}] in a kinematic roll-out from the start",
            p.joint,
            j + 1,
            p.min_margin_at,
            -p.min_margin
        ))
    }

    /// What comes close without refusing: margins under 2 % of a range, σ_min under 1.5×
    /// min_sigma, a lag beyond 5 mm, a joint needing more than its torque limit.
    pub fn warnings(&self, joint_limits: &[[f64; 2]], min_sigma: f64) -> Vec<String> {
        let mut out = Vec::new();
        for (j, p) in self.joints.iter().enumerate() {
            let [lo, hi] = joint_limits[j];
            let near = NEAR_MARGIN * (hi - lo);
            if near.is_finite() && p.min_margin > 0.0 && p.min_margin < near {
                out.push(format!(
                    "{} (#{}) comes within {:.4} rad of its limit at t = {:.3} s",
                    p.joint,
                    j + 1,
                    p.min_margin,
                    p.min_margin_at
                ));
            }
            if p.torque_ratio > 1.0 {
                out.push(format!(
                    "{} (#{}) needs {:.2}× its torque limit at t = {:.3} s (nominal inverse \
                     dynamics)",
                    p.joint,
                    j + 1,
                    p.torque_ratio,
                    p.torque_ratio_at
                ));
            }
        }
        if self.min_sigma < NEAR_SIGMA * min_sigma {
            out.push(format!(
                "σ_min(J) comes down to {:.4} at t = {:.3} s ([criteria] min_sigma {min_sigma})",
                self.min_sigma, self.min_sigma_at
            ));
        }
        if let Some(t) = self.singular_at {
            out.push(format!(
                "J⁺ alone meets a singular Jacobian at t = {t:.3} s (the roll-out stops there)"
            ));
        }
        if self.max_lag > MAX_LAG {
            out.push(format!(
                "the roll-out falls {:.1} mm behind the path: part of it may be out of reach",
                self.max_lag * 1e3
            ));
        }
        out.into_iter()
            .map(|w| format!("pre-flight: {w}"))
            .collect()
    }
}
