//! The closed loop: physics at the MJCF timestep, the controller at its own rate with a
//! zero-order hold, torque saturation at the actuator limits, divergence detection, metrics, the
//! Lyapunov probe, and a verdict against the scenario's criteria.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{DVector, Vector3};

use super::limits::LimitMonitor;
use super::measurement::Measurement;
use super::metrics::{BetaTrue, MetricSample, MetricsBuilder, TrueStateSample};
use super::outcome::{Event, RunEnd, RunReport, evaluate};
use super::sigma::SigmaMonitor;
use crate::control::subtask::joint_limit_margin;
use crate::control::{
    AutoGains, Controller, LyapunovTerms, PoseErrorTracker, SampledDataCheck, TickOutput,
};
use crate::mujoco::MujocoError;
use crate::plant::friction::FrictionLaw;
use crate::plant::{Payload, Plant, PlantError};
use crate::robot::RobotModelError;
use crate::scenario::{Disturbance, Scenario, ScenarioError};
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
    #[error("setting up the plant: {0}")]
    PlantState(#[from] PlantError),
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
    /// φ̂ after this tick's update, for a law that adapts one.
    pub phi_hat: Option<&'a DVector<f64>>,
    /// The friction torque the plant felt over the last physics step (zero without friction).
    pub friction_torque: &'a [f64],
    /// σ_min(J) at θ (Remark 1): exact when an observer [`uses_sigma_min`](Observer::uses_sigma_min),
    /// else exact whenever it could be a new minimum or below `min_sigma`, and a lower bound
    /// above both on the other ticks (`sim::sigma`).
    pub sigma_min: f64,
    /// The Lyapunov probe's V and its increase since the last tick, for a law that has a V.
    pub lyapunov: Option<f64>,
    pub lyapunov_increase: Option<f64>,
    /// Theorem 2's (45) bound minus |y_a|, while the theorem applies in its window.
    pub theorem2_margin: Option<f64>,
    /// The errors from the plant's true end-effector pose (and, with disturbed measurements, V
    /// from its true state): what the verdict judges.
    pub truth: TrueStateSample,
}

/// Watches a run: recorders, progress displays.
pub trait Observer {
    /// Before the first tick, with the set-up run.
    fn start(&mut self, _run: &Run) {}
    fn tick(&mut self, _sample: &TickSample<'_>) {}
    /// Whether this observer reads `TickSample::sigma_min` as a value (a plot), not only
    /// against the threshold: then σ_min is evaluated exactly at every tick.
    fn uses_sigma_min(&self) -> bool {
        false
    }
    /// At the scene rate: the plant, for 3D display ([`Plant::scene`], [`Plant::body_poses`]).
    fn scene(&mut self, _time: f64, _plant: &dyn Plant) {}
    fn event(&mut self, _time: f64, _event: &Event) {}
    /// After the last tick.
    fn finish(&mut self, _report: &RunReport) {}
}

/// A scenario with its plant and controller built, ready to run.
pub struct Run {
    pub scenario: Scenario,
    pub plant: Box<dyn Plant>,
    pub controller: Box<dyn Controller>,
    /// The plant's true φ, for the Lyapunov probe only.
    pub true_phi: DVector<f64>,
    /// Friction applied to the plant as joint torques, if the scenario has any.
    pub friction: Option<FrictionLaw>,
    /// The friction torque on each arm joint over the last physics step.
    pub(super) friction_torque: Vec<f64>,
    /// A campaign sample's draws, by `[randomize]` key (empty for a plain run).
    pub sample_parameters: super::sample::SampleParameters,
    /// What the controller measures, when the scenario disturbs it.
    pub(super) measurement: Option<Measurement>,
    /// The true end effector's quaternion branches.
    pub(super) truth: PoseErrorTracker,
    pub(super) steps_per_tick: usize,
    pub(super) velocity_limits: Vec<f64>,
    pub(super) initial_position_error: f64,
    pub(super) initial_orientation_error: f64,
    /// The law's sampled-data figure at the start, when it offers one.
    pub sampled_data: Option<SampledDataCheck>,
    /// The gains `gains = "auto"` chose, with the figures they were placed by.
    pub auto_gains: Option<AutoGains>,
    /// What the run was warned of at set-up (a forced sampled-data check).
    pub warnings: Vec<String>,
}

impl Run {
    /// Welds a payload to the end effector and updates the probe's true φ.
    fn attach_payload(&mut self, payload: &Payload) -> Result<(), PlantError> {
        self.plant.attach_payload(payload)?;
        self.true_phi = self.plant.true_parameters(self.controller.chain())?;
        Ok(())
    }

    /// The force the pulses apply over the physics step [now, now + h): each pulse's force times
    /// the fraction of the step it overlaps, so that every pulse delivers exactly the impulse
    /// F·duration it describes, whatever its start and length against the steps. A pulse's first
    /// step with some overlap is its start event.
    fn pulse_force(
        &self,
        now: f64,
        started: &mut [bool],
        observers: &mut [&mut dyn Observer],
    ) -> Option<Vector3<f64>> {
        let h = self.plant.timestep();
        let mut total: Option<Vector3<f64>> = None;
        for (i, d) in self.scenario.disturbances.iter().enumerate() {
            let Disturbance::ForcePulse {
                time,
                duration,
                force,
            } = d
            else {
                continue;
            };
            let overlap = (now + h).min(time + duration) - now.max(*time);
            if overlap <= 0.0 {
                continue;
            }
            if !started[i] {
                started[i] = true;
                for o in observers.iter_mut() {
                    o.event(
                        now,
                        &Event::ForcePulseStarted {
                            force: (*force).into(),
                            duration: *duration,
                        },
                    );
                }
            }
            *total.get_or_insert_with(Vector3::zeros) += force * (overlap.min(h) / h);
        }
        total
    }

    /// The sub-task's β on the plant's truth at the current state (NaN without a sub-task or
    /// where MuJoCo fails).
    fn true_beta(&mut self) -> f64 {
        match self.controller.sub_task() {
            Some(task) => self
                .plant
                .true_beta(&task.objective, self.controller.chain())
                .unwrap_or(f64::NAN),
            None => f64::NAN,
        }
    }

    /// The plant as its own type (`None` if it is another), for what only that engine offers
    /// (a test reading MuJoCo's model, say).
    pub fn plant_as<P: Plant>(&self) -> Option<&P> {
        (self.plant.as_ref() as &dyn std::any::Any).downcast_ref::<P>()
    }

    /// The physics steps the run takes to its end: its work, before it starts.
    pub fn physics_steps(&self) -> f64 {
        self.scenario.duration / self.plant.timestep()
    }

    /// Control period, s.
    pub fn control_period(&self) -> f64 {
        self.steps_per_tick as f64 * self.plant.timestep()
    }

    /// V = ½e_pᵀe_p + (1 − e₀)² + e_vᵀe_v + ½rᵀMr + ½φ̃ᵀΓ⁻¹φ̃, the law's terms completed with the
    /// plant's true M (at the true θ) and φ, which only the harness knows.
    fn lyapunov(&self, q: &[f64], terms: &LyapunovTerms<'_>) -> f64 {
        // ½rᵀMr is the kinetic energy at joint velocity r: one forward pass, no M.
        let kinetic = self
            .controller
            .chain()
            .kinetic_energy(q, terms.r.as_slice(), &self.true_phi);
        let estimation: f64 = self
            .true_phi
            .as_slice()
            .iter()
            .zip(terms.phi_hat.as_slice())
            .zip(terms.gamma_inverse.as_slice())
            .map(|((phi, phi_hat), g)| (phi - phi_hat) * (phi - phi_hat) * g)
            .sum();
        terms.tracking + kinetic + 0.5 * estimation
    }

    /// The errors from the plant's true end-effector pose (MuJoCo's kinematics at the true state)
    /// against the desired pose, and, with disturbed measurements, V from the law's terms at the
    /// true θ, θ̇.
    fn true_state(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        desired: &DesiredState,
    ) -> Result<TrueStateSample, PlantError> {
        let (position, rotation) = self.plant.end_effector_pose()?;
        let errors = self.truth.track(&position, &rotation, desired).errors;
        if self.measurement.is_none() {
            return Ok(TrueStateSample {
                position_error: errors.e_p.norm(),
                orientation_error: errors.e_v.norm(),
                lyapunov: None,
            });
        }
        let lyapunov = match (
            self.controller.lyapunov_terms(),
            self.controller.lyapunov_terms_at(t, q, qd, desired),
        ) {
            (Some(terms), Some(state)) => Some(self.lyapunov(
                q,
                &LyapunovTerms {
                    tracking: state.tracking,
                    r: &state.r,
                    ..terms
                },
            )),
            _ => None,
        };
        Ok(TrueStateSample {
            position_error: errors.e_p.norm(),
            orientation_error: errors.e_v.norm(),
            lyapunov,
        })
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
        let redundancy = n.saturating_sub(6);
        let theorem2_window = self
            .scenario
            .sub_task
            .as_ref()
            .and_then(|s| s.theorem2_window)
            .unwrap_or([
                (self.scenario.duration - criteria.final_window).max(0.0),
                self.scenario.duration,
            ]);
        let mut metrics = MetricsBuilder::new(
            n,
            self.scenario.duration,
            &criteria,
            self.controller
                .sub_task()
                .map(|t| (t, redundancy, theorem2_window)),
        );
        if self.controller.sub_task().is_some() && redundancy == 0 {
            for o in observers.iter_mut() {
                o.event(0.0, &Event::NoRedundancy);
            }
        }
        let initial_q = self.plant.positions().to_vec();
        let beta_true_initial = self.true_beta();
        let mut condition_46 = true;
        let disturbances = self.scenario.disturbances.clone();
        let mut payload_attached = vec![false; disturbances.len()];
        let mut pulse_started = vec![false; disturbances.len()];
        let scene_every = ((1.0 / (self.scenario.record.scene_rate * dt)).round() as usize).max(1);
        let limits = self.plant.torque_limits().to_vec();
        let mut was_saturated = vec![false; n];
        // Per-tick buffers, allocated once.
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        let mut saturated = vec![false; n];
        let mut applied = vec![0.0; n];
        let mut was_fast = vec![false; n];
        let mut negative_e0 = false;
        let mut low_sigma = false;
        let mut sigma = SigmaMonitor::new(criteria.min_sigma);
        let exact_sigma = observers.iter().any(|o| o.uses_sigma_min());
        // Jumps of the desired trajectory (only an `allow_jumps` scenario has any): each is an
        // event, and the tick that first sees it is left out of the Lyapunov probe.
        let jumps = self.scenario.trajectory.jumps(self.scenario.duration);
        let mut next_jump = 0;
        let wall = Instant::now();
        let mut end = RunEnd::Completed;

        // Room for more events than one tick has in practice: pushing them allocates nothing.
        let mut events: Vec<Event> = Vec::with_capacity(8 * n + 8);
        let efforts: Vec<f64> = self
            .controller
            .chain()
            .joints()
            .iter()
            .map(|j| j.effort_limit)
            .collect();
        let mut limits_monitor = LimitMonitor::new(self.plant.joint_limits(), &efforts);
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
                    let payload = Payload {
                        mass: *mass,
                        com: *com,
                        inertia: *inertia,
                    };
                    if let Err(err) = self.attach_payload(&payload) {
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
            q.copy_from_slice(self.plant.positions());
            qd.copy_from_slice(self.plant.velocities());
            let measured = self.measurement.as_mut().map(|m| m.observe(&q, &qd));
            let (q_seen, qd_seen) = match &measured {
                Some((q_seen, qd_seen)) => (q_seen.as_slice(), qd_seen.as_slice()),
                None => (q.as_slice(), qd.as_slice()),
            };
            let desired = self.scenario.trajectory.sample(t);
            // This tick's events, in storage kept across ticks.
            events.clear();
            events.extend(std::iter::from_fn(|| {
                let jump = jumps.get(next_jump).filter(|j| j.time <= t + 1e-12)?;
                next_jump += 1;
                Some(Event::TrajectoryJump {
                    quantity: jump.quantity,
                    size: jump.size,
                    segment: jump.segment,
                })
            }));
            let trajectory_jump = !events.is_empty();
            if let Err(err) = self.controller.tick(t, q_seen, qd_seen, &desired, dt) {
                end = RunEnd::Singular {
                    time: t,
                    reason: err.to_string(),
                };
                break;
            }
            let lyapunov = self
                .controller
                .lyapunov_terms()
                .map(|terms| self.lyapunov(&q, &terms));
            let truth = match self.true_state(t, &q, &qd, &desired) {
                Ok(sample) => sample,
                Err(err) => {
                    end = plant_end(t, err);
                    break;
                }
            };
            let out = self.controller.last_output();
            let sigma_min = sigma.observe(&out.jacobian, exact_sigma);
            let saturated_joints = match self.plant.apply_torques(out.torque.as_slice()) {
                Ok(s) => s,
                Err(err) => {
                    end = plant_end(t, err);
                    break;
                }
            };
            for (j, s) in saturated.iter_mut().enumerate() {
                *s = saturated_joints.contains(j);
            }
            for ((a, t), l) in applied.iter_mut().zip(out.torque.iter()).zip(&limits) {
                *a = t.clamp(-l, *l);
            }
            let derived = metrics.add(&MetricSample {
                time: t,
                controller_position_error: out.errors.e_p.norm(),
                controller_orientation_error: out.errors.e_v.norm(),
                e0: out.errors.e0,
                filtered_error: out.filtered_error,
                saturated: &saturated,
                velocities: &qd,
                velocity_limits: &self.velocity_limits,
                sigma_min,
                phi_norm: self.controller.parameter_estimate().map(|phi| phi.norm()),
                truth,
                trajectory_jump,
                lyapunov,
                torque: &applied,
                self_motion: out.self_motion.norm(),
                joint_limit_margin: joint_limit_margin(self.controller.chain(), &q),
                sub_task: out.sub_task.as_ref(),
            });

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
            limits_monitor.observe(t, &q, &applied, &mut events);
            if out.errors.e0 < 0.0 && !negative_e0 {
                events.push(Event::NegativeE0 { e0: out.errors.e0 });
            }
            negative_e0 = out.errors.e0 < 0.0;
            if sigma_min < criteria.min_sigma && !low_sigma {
                events.push(Event::LowManipulability {
                    sigma_min,
                    min_sigma: criteria.min_sigma,
                });
            }
            low_sigma = sigma_min < criteria.min_sigma;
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
                output: out,
                applied_torque: &applied,
                saturated: &saturated,
                phi_hat: self.controller.parameter_estimate(),
                friction_torque: &self.friction_torque,
                sigma_min,
                lyapunov,
                lyapunov_increase: derived.lyapunov_increase,
                truth,
                theorem2_margin: derived.theorem2_margin,
            };
            for o in observers.iter_mut() {
                for e in &events {
                    o.event(t, e);
                }
                o.tick(&sample);
                if k.is_multiple_of(scene_every) {
                    o.scene(t, self.plant.as_ref());
                }
            }
            for step in 0..self.steps_per_tick {
                // A long tick (a tiny timestep) still answers an interrupt within ~1000 steps.
                if step % 1024 == 1023 && cancel.load(Ordering::Relaxed) {
                    end = RunEnd::Interrupted {
                        time: self.plant.time(),
                    };
                    break 'ticks;
                }
                let now = self.plant.time();
                let force = self.pulse_force(now, &mut pulse_started, observers);
                if let Err(err) = self.plant.apply_end_effector_force(force) {
                    end = plant_end(t, err);
                    break 'ticks;
                }
                if let Some(law) = &self.friction {
                    law.applied(self.plant.velocities(), &mut self.friction_torque);
                    self.plant.apply_joint_forces(&self.friction_torque);
                }
                if let Err(err) = self.plant.step() {
                    end = plant_end(t, err);
                    break 'ticks;
                }
            }
        }
        if end == RunEnd::Completed {
            for o in observers.iter_mut() {
                o.scene(self.plant.time(), self.plant.as_ref());
            }
        }
        let wall_time = wall.elapsed().as_secs_f64();
        let mut metrics = metrics.finish();
        metrics.sigma_exact_evaluations = sigma.exact_evaluations();
        (metrics.joint_limits, metrics.effort) = limits_monitor.finish();
        let beta_true_final = self.true_beta();
        if let Some(st) = metrics.sub_task.as_mut() {
            st.beta_true = BetaTrue::new(beta_true_initial, beta_true_final);
        }
        let results = evaluate(
            &criteria,
            &metrics,
            &end,
            self.controller.sub_task().is_some(),
        );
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
            controller: self.controller.kind().to_string(),
            final_phi_hat: self
                .controller
                .parameter_estimate()
                .map(|phi| phi.as_slice().to_vec()),
            true_phi: self.true_phi.as_slice().to_vec(),
            initial_q,
            final_q: self.plant.positions().to_vec(),
            sampled_data: self.sampled_data.clone(),
            auto_gains: self.auto_gains.clone(),
            warnings: self.warnings.clone(),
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
