//! The closed loop: physics at the MJCF timestep, the controller at its own rate with a
//! zero-order hold, torque saturation at the actuator limits, divergence detection, metrics, the
//! Lyapunov probe, and a verdict against the scenario's criteria.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;

use super::friction::FrictionLaw;
use super::initial::solve_pose;
use super::measurement::Measurement;
use super::metrics::{MetricSample, Metrics, MetricsBuilder};
use super::truth::true_parameters;
use super::{Plant, PlantError};
use crate::control::subtask::joint_limit_margin;
use crate::control::{Gains, Objective, SubTask, TickOutput, TrackingController};
use crate::mujoco::{MujocoError, MujocoPlant, ObjectKind};
use crate::robot::parameters::PARAMS_PER_JOINT;
use crate::robot::{RobotModelError, smallest_singular_value};
use crate::scenario::{
    Criteria, Disturbance, GammaByKind, InitialParameters, Scenario, ScenarioError, SubTaskKind,
};
use crate::trajectory::DesiredState;

/// Why a run could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Plant(#[from] MujocoError),
    #[error(transparent)]
    Robot(#[from] RobotModelError),
}

/// Things worth a line in the event log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Event {
    /// A joint's commanded torque started being clamped at its limit.
    SaturationStarted { joint: usize },
    /// A joint exceeded its URDF velocity limit (MuJoCo does not enforce it).
    VelocityLimitExceeded {
        joint: usize,
        velocity: f64,
        limit: f64,
    },
    /// e₀ became negative: the orientation error is on the far side of the double cover.
    NegativeE0 { e0: f64 },
    /// σ_min(J) fell below the warning level of Remark 1.
    LowManipulability { sigma_min: f64 },
    /// The arm has no redundancy (n = 6): N = 0 and the sub-task cannot act.
    NoRedundancy,
    /// ‖J_s(I − J⁺J)‖² fell to δ̄ or below: condition (46) of Theorem 2 fails.
    Condition46Failed { js_n_norm_sq: f64, delta_bar: f64 },
    /// Condition (46) holds again.
    Condition46Restored { js_n_norm_sq: f64 },
    /// A payload was welded to the end-effector body.
    PayloadAttached { mass: f64 },
    /// An external force pulse at the end effector began.
    ForcePulseStarted { force: [f64; 3], duration: f64 },
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum RunEnd {
    Completed,
    Diverged { time: f64, reason: String },
    Singular { time: f64, reason: String },
    Interrupted { time: f64 },
}

impl RunEnd {
    pub fn describe(&self) -> String {
        match self {
            Self::Completed => "completed".into(),
            Self::Diverged { time, reason } => format!("diverged at t = {time:.4} s: {reason}"),
            Self::Singular { time, reason } => format!("stopped at t = {time:.4} s: {reason}"),
            Self::Interrupted { time } => format!("interrupted at t = {time:.4} s"),
        }
    }
}

/// One criterion against its threshold.
#[derive(Debug, Clone, Serialize)]
pub struct CriterionResult {
    pub name: String,
    pub value: f64,
    pub threshold: f64,
    pub passed: bool,
}

/// The outcome of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub end: RunEnd,
    pub metrics: Metrics,
    pub criteria: Vec<CriterionResult>,
    pub passed: bool,
    /// Distance of the start pose from the trajectory's, m and rad.
    pub initial_position_error: f64,
    pub initial_orientation_error: f64,
    pub wall_time: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// φ̂ at the end, and the plant's true φ (for the summary; the controller never saw it).
    pub final_phi_hat: Vec<f64>,
    pub true_phi: Vec<f64>,
    /// Joint angles at the start and at the end.
    pub initial_q: Vec<f64>,
    pub final_q: Vec<f64>,
}

/// One control tick, as observers see it.
pub struct TickSample<'a> {
    pub time: f64,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub desired: &'a DesiredState,
    pub output: &'a TickOutput,
    /// τ after clamping at the actuator limits.
    pub applied_torque: &'a [f64],
    pub saturated: &'a [bool],
    pub phi_hat: &'a DVector<f64>,
    /// The friction torque the plant felt over the last physics step (zero without friction).
    pub friction_torque: &'a [f64],
    /// σ_min(J) at θ (Remark 1).
    pub sigma_min: f64,
    pub lyapunov: f64,
    pub lyapunov_increase: f64,
}

/// Watches a run: recorders, progress displays.
pub trait Observer {
    /// Before the first tick, with the set-up run.
    fn start(&mut self, _run: &Run) {}
    fn tick(&mut self, _sample: &TickSample<'_>) {}
    /// At the scene rate: the plant's state for 3D display.
    fn scene(&mut self, _time: f64, _plant: &MujocoPlant) {}
    fn event(&mut self, _time: f64, _event: &Event) {}
    /// After the last tick.
    fn finish(&mut self, _report: &RunReport) {}
}

/// σ_min(J) below which a [`Event::LowManipulability`] is logged.
pub const LOW_SIGMA: f64 = 0.02;

/// A scenario with its plant and controller built, ready to run.
pub struct Run {
    pub scenario: Scenario,
    pub plant: MujocoPlant,
    pub controller: TrackingController,
    /// The plant's true φ, for the Lyapunov probe only.
    pub true_phi: DVector<f64>,
    /// The plant's end-effector site (the true end-effector frame, for display).
    pub site: usize,
    /// Friction applied to the plant as joint torques, if the scenario has any.
    pub friction: Option<FrictionLaw>,
    /// What the controller measures, when the scenario disturbs it.
    measurement: Option<Measurement>,
    gamma_inverse: DVector<f64>,
    steps_per_tick: usize,
    velocity_limits: Vec<f64>,
    initial_position_error: f64,
    initial_orientation_error: f64,
}

/// Γ laid out like φ.
fn gamma_vector(n: usize, g: &GammaByKind) -> DVector<f64> {
    let block = [
        g.mass,
        g.first_moment,
        g.first_moment,
        g.first_moment,
        g.inertia,
        g.inertia,
        g.inertia,
        g.inertia,
        g.inertia,
        g.inertia,
        g.viscous,
        g.armature,
    ];
    DVector::from_iterator(PARAMS_PER_JOINT * n, (0..n).flat_map(|_| block))
}

impl Run {
    /// Loads the models, applies the plant overrides, places the arm and builds the controller.
    pub fn prepare(scenario: Scenario) -> Result<Self, SetupError> {
        let mut chain = scenario
            .controller
            .urdf
            .load_urdf(scenario.controller.tip.as_deref())?;
        let n = chain.dof();
        let per_joint =
            |key: &str, values: &[f64]| -> Result<Vec<f64>, ScenarioError> {
                match values.len() {
                    1 => Ok(vec![values[0]; n]),
                    len if len == n => Ok(values.to_vec()),
                    len => Err(scenario
                        .error_at(key, format!("has {len} entries; the arm has {n} joints"))),
                }
            };

        let mut model = scenario.plant.model.load_mjcf()?;
        if model.njnt() != n {
            return Err(scenario
                .error_at(
                    "plant.model",
                    format!(
                        "{} has {} joints; the URDF chain has {n}",
                        model.source_name(),
                        model.njnt()
                    ),
                )
                .into());
        }
        let overrides = &scenario.plant.overrides;
        if let Some(v) = &overrides.damping {
            model
                .dof_damping_mut()
                .copy_from_slice(&per_joint("plant.damping", v)?);
        }
        if let Some(v) = &overrides.frictionloss {
            model
                .dof_frictionloss_mut()
                .copy_from_slice(&per_joint("plant.frictionloss", v)?);
        }
        if let Some(v) = &overrides.armature {
            model
                .dof_armature_mut()
                .copy_from_slice(&per_joint("plant.armature", v)?);
        }
        let friction = scenario.plant.friction.clone();
        if let Some(law) = &friction {
            law.check_size(n)
                .map_err(|why| scenario.error_at("plant.friction", why))?;
        }
        // At most one measurement disturbance (the scenario loader checks); its bias per joint.
        let measurement = scenario
            .disturbances
            .iter()
            .enumerate()
            .find_map(|(i, d)| match d {
                Disturbance::Measurement {
                    noise_q,
                    noise_qd,
                    bias_q,
                    delay_ticks,
                    seed,
                } => Some((i, *noise_q, *noise_qd, bias_q, *delay_ticks, *seed)),
                _ => None,
            })
            .map(|(i, noise_q, noise_qd, bias, delay_ticks, seed)| {
                let bias = match bias {
                    Some(b) => per_joint(&format!("disturbance[{i}]"), b)?,
                    None => vec![0.0; n],
                };
                Ok::<_, ScenarioError>(Measurement::new(noise_q, noise_qd, bias, delay_ticks, seed))
            })
            .transpose()?;
        let timestep = model.timestep();
        let site = model
            .id(ObjectKind::Site, &scenario.plant.site)
            .ok_or_else(|| {
                scenario.error_at(
                    "plant.site",
                    format!(
                        "{} has no site {:?}",
                        model.source_name(),
                        scenario.plant.site
                    ),
                )
            })?;
        let mut plant = MujocoPlant::new(Arc::new(model))?;

        let ratio = 1.0 / (scenario.controller.rate * timestep);
        let steps_per_tick = ratio.round() as usize;
        if steps_per_tick == 0 || (ratio - ratio.round()).abs() > 1e-6 {
            return Err(scenario
                .error_at(
                    "controller.rate",
                    format!(
                        "the control period must be a whole number of physics steps ({timestep} s)"
                    ),
                )
                .into());
        }

        let kr = per_joint("controller.gains.kr", &scenario.controller.kr)?;
        if let Some(armature) = &scenario.controller.nominal_armature {
            chain.set_nominal_armature(&per_joint("controller.nominal_armature", armature)?);
        }
        let phi0 = match scenario.controller.initial_parameters {
            InitialParameters::Zero => DVector::zeros(chain.parameter_count()),
            InitialParameters::Nominal { scale } => chain.nominal_parameters() * scale,
        };
        let gains = Gains {
            k1: scenario.controller.k1,
            k2: scenario.controller.k2,
            kr: DVector::from_vec(kr),
            gamma: gamma_vector(n, &scenario.controller.gamma),
        };
        let gamma_inverse = gains.gamma.map(|g| 1.0 / g);

        // Place the arm.
        let initial = &scenario.initial;
        if initial.q.len() != n {
            return Err(scenario
                .error_at(
                    "initial.q",
                    format!("has {} angles; the arm has {n} joints", initial.q.len()),
                )
                .into());
        }
        let start = scenario.trajectory.sample(0.0);
        let q0 = match &initial.offset {
            None => initial.q.clone(),
            Some(offset) => {
                let target_p = start.position + offset.position;
                let target_r = offset.rotation * start.rotation;
                let (q, ep, er) = solve_pose(&chain, &initial.q, &target_p, &target_r);
                if ep > 1e-6 || er > 1e-6 {
                    return Err(scenario
                        .error_at("initial.offset_position", format!("the offset start pose is out of reach from initial.q (IK left {ep:.2e} m, {er:.2e} rad)"))
                        .into());
                }
                q
            }
        };
        for (j, (&q, joint)) in q0.iter().zip(chain.joints()).enumerate() {
            if q < joint.lower || q > joint.upper {
                return Err(scenario
                    .error_at(
                        "initial.q",
                        format!(
                            "joint {} starts at {q:.4} rad, outside [{}, {}]",
                            j + 1,
                            joint.lower,
                            joint.upper
                        ),
                    )
                    .into());
            }
        }
        let kin = chain.kinematics(&q0);
        let initial_position_error = (start.position - kin.tip_position).norm();
        let initial_orientation_error = nalgebra::Rotation3::from_matrix_unchecked(
            start.rotation.transpose() * kin.tip_rotation,
        )
        .angle();

        let true_phi = true_parameters(plant.data_mut(), &chain)?;
        plant.set_state(&q0, &initial.qd)?;
        let velocity_limits = chain.joints().iter().map(|j| j.velocity_limit).collect();
        let sub_task = match &scenario.sub_task {
            None => None,
            Some(spec) => Some(SubTask {
                objective: match &spec.kind {
                    SubTaskKind::Manipulability => Objective::Manipulability,
                    SubTaskKind::JointLimits => Objective::JointLimits,
                    SubTaskKind::ImpactForce { direction } => Objective::ImpactForce {
                        direction: *direction,
                        nominal: chain.nominal_parameters(),
                    },
                    SubTaskKind::PotentialEnergy { p_max } => Objective::PotentialEnergy {
                        p_max: *p_max,
                        nominal: chain.nominal_parameters(),
                    },
                    SubTaskKind::Posture { target } => {
                        if target.len() != n {
                            return Err(scenario
                                .error_at(
                                    "sub_task.target",
                                    format!("has {} angles; the arm has {n} joints", target.len()),
                                )
                                .into());
                        }
                        Objective::Posture {
                            target: target.clone(),
                        }
                    }
                },
                alpha: spec.alpha,
                gain: spec.gain,
                delta_bar: spec.delta_bar,
                delta_2: spec.delta_2,
                active: spec.active,
            }),
        };
        let mut controller = TrackingController::new(
            chain,
            gains,
            scenario.controller.lambda,
            scenario.controller.ud_dot,
            scenario.controller.adapt,
            phi0,
        );
        if let Some(sub_task) = sub_task {
            controller = controller.with_sub_task(sub_task);
        }
        Ok(Self {
            scenario,
            plant,
            controller,
            true_phi,
            site,
            friction,
            measurement,
            gamma_inverse,
            steps_per_tick,
            velocity_limits,
            initial_position_error,
            initial_orientation_error,
        })
    }

    /// Welds a payload (centre of mass in the site frame, principal moments along the axes of the
    /// body carrying the site) to that body, and updates the probe's true φ.
    fn attach_payload(
        &mut self,
        mass: f64,
        com: &Vector3<f64>,
        inertia: &Vector3<f64>,
    ) -> Result<(), MujocoError> {
        let model = self.plant.model().clone();
        let body = model.site_bodyid()[self.site] as usize;
        let sp = Vector3::from_row_slice(&model.site_pos()[3 * self.site..3 * self.site + 3]);
        let sq = &model.site_quat()[4 * self.site..4 * self.site + 4];
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(sq[0], sq[1], sq[2], sq[3]));
        let com_body = sp + rotation * com;
        drop(model);
        let data = self.plant.data_mut();
        // mj_setConst and the truth computation both move the state: keep it.
        let (q, qd) = (data.qpos().to_vec(), data.qvel().to_vec());
        data.attach_payload(body, mass, com_body.into(), (*inertia).into())?;
        self.true_phi = true_parameters(data, self.controller.chain())?;
        self.plant.set_state(&q, &qd)
    }

    /// Sets (or clears) the external force at the end-effector site: force and the torque it makes
    /// about the site body's centre of mass, where MuJoCo applies `xfrc_applied`.
    fn apply_pulse(&mut self, force: Option<Vector3<f64>>) {
        let body = self.plant.model().site_bodyid()[self.site] as usize;
        let data = self.plant.data_mut();
        let wrench = match force {
            None => [0.0; 6],
            Some(f) => {
                let site = data
                    .site_position(self.site)
                    .map(Vector3::from)
                    .unwrap_or_default();
                let com = data
                    .body_inertia_frame(body)
                    .map(|(c, _)| Vector3::from(c))
                    .unwrap_or_default();
                let torque = (site - com).cross(&f);
                [f.x, f.y, f.z, torque.x, torque.y, torque.z]
            }
        };
        data.xfrc_applied_mut()[6 * body..6 * body + 6].copy_from_slice(&wrench);
    }

    /// Control period, s.
    pub fn control_period(&self) -> f64 {
        self.steps_per_tick as f64 * self.plant.timestep()
    }

    /// V = ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v + ½rᵀMr + ½φ̃ᵀΓ⁻¹φ̃ with the plant's true M and φ.
    fn lyapunov(&self, q: &[f64], out: &TickOutput, phi_hat: &DVector<f64>) -> f64 {
        let e = &out.errors;
        let mr = self
            .controller
            .chain()
            .mass_times(q, out.r.as_slice(), &self.true_phi);
        let phi_tilde = &self.true_phi - phi_hat;
        0.5 * e.e_p.norm_squared()
            + (1.0 - e.e0).powi(2)
            + e.e_v.norm_squared()
            + 0.5 * out.r.dot(&mr)
            + 0.5 * phi_tilde.component_mul(&phi_tilde).dot(&self.gamma_inverse)
    }

    /// Runs to the scenario's duration, or until divergence, a singular Jacobian or `cancel`.
    pub fn execute(
        mut self,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> RunReport {
        for o in observers.iter_mut() {
            o.start(&self);
        }
        let n = self.plant.dof();
        let dt = self.control_period();
        let ticks = (self.scenario.duration / dt).round() as usize;
        let criteria = self.scenario.criteria;
        let tolerance = criteria.max_lyapunov_increase.unwrap_or(1e-6);
        let redundancy = n.saturating_sub(6);
        let mut metrics = MetricsBuilder::new(
            n,
            self.scenario.duration,
            criteria.final_window,
            tolerance,
            self.controller.sub_task().map(|t| (t, redundancy)),
        );
        if self.controller.sub_task().is_some() && redundancy == 0 {
            for o in observers.iter_mut() {
                o.event(0.0, &Event::NoRedundancy);
            }
        }
        let initial_q = self.plant.positions().to_vec();
        let mut condition_46 = true;
        let disturbances = self.scenario.disturbances.clone();
        let mut payload_attached = vec![false; disturbances.len()];
        let mut pulse_active = false;
        let scene_every = ((1.0 / (self.scenario.record.scene_rate * dt)).round() as usize).max(1);
        let limits = self.plant.torque_limits().to_vec();
        let mut was_saturated = vec![false; n];
        let mut was_fast = vec![false; n];
        let mut negative_e0 = false;
        let mut low_sigma = false;
        let wall = Instant::now();
        let mut end = RunEnd::Completed;

        'ticks: for k in 0..ticks {
            let t = self.plant.time();
            if cancel.load(Ordering::Relaxed) {
                end = RunEnd::Interrupted { time: t };
                break;
            }
            for (i, d) in disturbances.iter().enumerate() {
                if let Disturbance::Payload {
                    time,
                    mass,
                    com,
                    inertia,
                } = d
                    && t >= *time
                    && !payload_attached[i]
                {
                    payload_attached[i] = true;
                    if let Err(err) = self.attach_payload(*mass, com, inertia) {
                        end = RunEnd::Diverged {
                            time: t,
                            reason: format!("payload: {err}"),
                        };
                        break 'ticks;
                    }
                    for o in observers.iter_mut() {
                        o.event(t, &Event::PayloadAttached { mass: *mass });
                    }
                }
            }
            let q = self.plant.positions().to_vec();
            let qd = self.plant.velocities().to_vec();
            let (q_seen, qd_seen) = match self.measurement.as_mut() {
                Some(m) => m.observe(&q, &qd),
                None => (q.clone(), qd.clone()),
            };
            let desired = self.scenario.trajectory.sample(t);
            let phi_hat = self.controller.phi_hat().clone();
            let out = match self.controller.tick(t, &q_seen, &qd_seen, &desired, dt) {
                Ok(out) => out,
                Err(err) => {
                    end = RunEnd::Singular {
                        time: t,
                        reason: err.to_string(),
                    };
                    break;
                }
            };
            let lyapunov = self.lyapunov(&q, &out, &phi_hat);
            let sigma_min = smallest_singular_value(&out.jacobian);
            let saturated_joints = match self.plant.apply_torques(out.torque.as_slice()) {
                Ok(s) => s,
                Err(err) => {
                    end = plant_end(t, err);
                    break;
                }
            };
            let saturated: Vec<bool> = (0..n).map(|j| saturated_joints.contains(j)).collect();
            let applied: Vec<f64> = out
                .torque
                .iter()
                .zip(&limits)
                .map(|(t, l)| t.clamp(-l, *l))
                .collect();
            let increase = metrics.add(&MetricSample {
                time: t,
                position_error: out.errors.e_p.norm(),
                orientation_error: out.errors.e_v.norm(),
                e0: out.errors.e0,
                filtered_error: out.r.norm(),
                saturated: &saturated,
                velocities: &qd,
                velocity_limits: &self.velocity_limits,
                sigma_min,
                phi_norm: self.controller.phi_hat().norm(),
                lyapunov,
                torque: &applied,
                self_motion: out.self_motion.norm(),
                joint_limit_margin: joint_limit_margin(self.controller.chain(), &q),
                sub_task: out.sub_task.as_ref(),
            });

            let mut events = Vec::new();
            for j in 0..n {
                if saturated[j] && !was_saturated[j] {
                    events.push(Event::SaturationStarted { joint: j });
                }
                let fast = qd[j].abs() > self.velocity_limits[j];
                if fast && !was_fast[j] {
                    events.push(Event::VelocityLimitExceeded {
                        joint: j,
                        velocity: qd[j],
                        limit: self.velocity_limits[j],
                    });
                }
                was_fast[j] = fast;
            }
            was_saturated.copy_from_slice(&saturated);
            if out.errors.e0 < 0.0 && !negative_e0 {
                events.push(Event::NegativeE0 { e0: out.errors.e0 });
            }
            negative_e0 = out.errors.e0 < 0.0;
            if sigma_min < LOW_SIGMA && !low_sigma {
                events.push(Event::LowManipulability { sigma_min });
            }
            low_sigma = sigma_min < LOW_SIGMA;
            if let Some(st) = &out.sub_task
                && redundancy > 0
                && st.condition_46 != condition_46
            {
                events.push(if st.condition_46 {
                    Event::Condition46Restored {
                        js_n_norm_sq: st.js_n_norm_sq,
                    }
                } else {
                    Event::Condition46Failed {
                        js_n_norm_sq: st.js_n_norm_sq,
                        delta_bar: self.controller.sub_task().map_or(0.0, |t| t.delta_bar),
                    }
                });
                condition_46 = st.condition_46;
            }

            let sample = TickSample {
                time: t,
                q: &q,
                qd: &qd,
                desired: &desired,
                output: &out,
                applied_torque: &applied,
                saturated: &saturated,
                phi_hat: self.controller.phi_hat(),
                friction_torque: self.plant.data().qfrc_applied(),
                sigma_min,
                lyapunov,
                lyapunov_increase: increase,
            };
            for o in observers.iter_mut() {
                for e in &events {
                    o.event(t, e);
                }
                o.tick(&sample);
                if k.is_multiple_of(scene_every) {
                    o.scene(t, &self.plant);
                }
            }
            for _ in 0..self.steps_per_tick {
                let now = self.plant.time();
                let pulse = disturbances.iter().find_map(|d| match d {
                    Disturbance::ForcePulse {
                        time,
                        duration,
                        force,
                    } if now >= *time && now < time + duration => Some((*force, *duration)),
                    _ => None,
                });
                if let Some((force, duration)) = pulse
                    && !pulse_active
                {
                    for o in observers.iter_mut() {
                        o.event(
                            now,
                            &Event::ForcePulseStarted {
                                force: force.into(),
                                duration,
                            },
                        );
                    }
                }
                pulse_active = pulse.is_some();
                self.apply_pulse(pulse.map(|(f, _)| f));
                if let Some(law) = &self.friction {
                    let data = self.plant.data_mut();
                    let velocities = data.qvel().to_vec();
                    law.applied(&velocities, data.qfrc_applied_mut());
                }
                if let Err(err) = self.plant.step() {
                    end = plant_end(t, err);
                    break 'ticks;
                }
            }
        }
        if end == RunEnd::Completed {
            for o in observers.iter_mut() {
                o.scene(self.plant.time(), &self.plant);
            }
        }
        let wall_time = wall.elapsed().as_secs_f64();
        let metrics = metrics.finish();
        let results = evaluate(&criteria, &metrics);
        let passed = end == RunEnd::Completed && results.iter().all(|c| c.passed);
        let report = RunReport {
            scenario: self.scenario.name.clone(),
            end,
            criteria: results,
            passed,
            initial_position_error: self.initial_position_error,
            initial_orientation_error: self.initial_orientation_error,
            wall_time,
            real_time_factor: metrics.simulated_time / wall_time.max(1e-9),
            metrics,
            final_phi_hat: self.controller.phi_hat().as_slice().to_vec(),
            true_phi: self.true_phi.as_slice().to_vec(),
            initial_q,
            final_q: self.plant.positions().to_vec(),
        };
        for o in observers.iter_mut() {
            o.finish(&report);
        }
        report
    }
}

/// How a plant failure ends the run, at the simulation time the failure itself reports (MuJoCo
/// may already have reset its clock).
fn plant_end(fallback_time: f64, err: PlantError) -> RunEnd {
    match err {
        PlantError::Diverged { time, reason } => RunEnd::Diverged { time, reason },
        PlantError::Engine { time, message } => RunEnd::Diverged {
            time,
            reason: format!("engine error: {message}"),
        },
        PlantError::NonFiniteTorque { time, .. } => RunEnd::Diverged {
            time,
            reason: err.to_string(),
        },
        PlantError::WrongLength { .. } => RunEnd::Diverged {
            time: fallback_time,
            reason: err.to_string(),
        },
    }
}

/// The scenario's criteria against the metrics.
pub fn evaluate(criteria: &Criteria, m: &Metrics) -> Vec<CriterionResult> {
    let mut out = Vec::new();
    let mut check = |name: &str, value: f64, threshold: Option<f64>| {
        if let Some(threshold) = threshold {
            out.push(CriterionResult {
                name: name.to_string(),
                value,
                threshold,
                passed: value.is_finite() && value <= threshold,
            });
        }
    };
    check(
        "final-window max ‖e_p‖ (m)",
        m.position_error.window_max,
        criteria.max_final_position_error,
    );
    check(
        "final-window max ‖e_v‖",
        m.orientation_error.window_max,
        criteria.max_final_orientation_error,
    );
    check(
        "saturated tick fraction",
        m.saturation_any,
        criteria.max_saturation,
    );
    check(
        "largest Lyapunov increase",
        m.max_lyapunov_increase,
        criteria.max_lyapunov_increase,
    );
    out
}
