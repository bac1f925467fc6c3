//! The closed loop: physics at the MJCF timestep, the controller at its own rate with a
//! zero-order hold, torque saturation at the actuator limits, divergence detection, metrics, the
//! Lyapunov probe, and a verdict against the scenario's criteria.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{DVector, Vector3};

use super::events::Event;
use super::hardware::{HardwareInterface, HardwareMonitor, InterfaceCommand};
use super::lyapunov;
use super::metrics::{BetaTrue, MetricSample, MetricsBuilder, TrueStateSample};
use super::monitors::{Monitor, TickSignals, TickView, monitors_for};
use super::outcome::{RunEnd, RunReport, evaluate};
use super::tick_time::TickTimer;
use crate::control::subtask::joint_limit_margin;
use crate::control::subtask::theorem2::Theorem2Monitor;
use crate::control::{AutoGains, Controller, LyapunovTerms, PoseErrorTracker, TickOutput};
use crate::mujoco::MujocoError;
use crate::plant::disturbance::ActiveDisturbance;
use crate::plant::friction::FrictionLaw;
use crate::plant::{Plant, PlantError};
use crate::robot::RobotModelError;
use crate::scenario::{Scenario, ScenarioError};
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
    /// With `[hardware]`: what the robot's interface received (the controller's τ less gravity
    /// where the interface compensates it, rate-limited with `rate_limit = true`).
    pub interface_command: Option<&'a [f64]>,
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
    /// against the threshold: then σ_min is evaluated exactly at every tick. (The Rerun recorder
    /// does not ask: it solves for σ_min of the rows it keeps only, from their J.)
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
    /// The friction torque on each arm joint over the last physics step: the friction law's and
    /// the plant's own actuators' ([`Plant::add_actuator_friction`]).
    pub(super) friction_torque: Vec<f64>,
    /// Whether the plant's actuators model friction of their own.
    pub(super) actuator_friction: bool,
    /// A campaign sample's draws, by `[randomize]` key (empty for a plain run).
    pub sample_parameters: super::sample::SampleParameters,
    /// The scenario's disturbances, for this run.
    pub(super) disturbances: Vec<Box<dyn ActiveDisturbance>>,
    /// Whether any of them changes what the controller measures.
    pub(super) measures_disturbed: bool,
    /// The true end effector's quaternion branches.
    pub(super) truth: PoseErrorTracker,
    pub(super) steps_per_tick: usize,
    pub(super) velocity_limits: Vec<f64>,
    pub(super) initial_position_error: f64,
    pub(super) initial_orientation_error: f64,
    /// The law's sampled-data figures at the start, on the plant and on its nominal model.
    pub sampled_data: Option<super::sampled_data::SampledDataFigures>,
    /// The task pre-flight's roll-out.
    pub preflight: super::preflight::Preflight,
    /// The gains `gains = "auto"` chose, with the figures they were placed by.
    pub auto_gains: Option<AutoGains>,
    /// What the run was warned of at set-up (a forced sampled-data check).
    pub warnings: Vec<String>,
    /// `[hardware]`: the real robot's interface the run is judged against.
    pub hardware: Option<HardwareInterface>,
}

impl Run {
    /// The force the disturbances apply at the end effector over the physics step [now, now + h),
    /// summed; what one did when it first acts is an event.
    fn end_effector_force(
        &mut self,
        now: f64,
        observers: &mut [&mut dyn Observer],
    ) -> Option<Vector3<f64>> {
        let h = self.plant.timestep();
        let mut total: Option<Vector3<f64>> = None;
        for (i, d) in self.disturbances.iter_mut().enumerate() {
            let Some((force, started)) = d.end_effector_force(now, h) else {
                continue;
            };
            if let Some(what) = started {
                let event = Event::Disturbed {
                    kind: self.scenario.disturbances[i].0.kind(),
                    text: what.text,
                };
                for o in observers.iter_mut() {
                    o.event(now, &event);
                }
            }
            *total.get_or_insert_with(Vector3::zeros) += force;
        }
        total
    }

    /// The sub-task's β on the plant's truth at the current state (NaN without a sub-task or
    /// where MuJoCo fails).
    fn true_beta(&mut self) -> f64 {
        match self.controller.sub_task() {
            Some(task) => self.plant.true_arm().map_or(f64::NAN, |arm| {
                task.objective.true_beta(&arm, self.controller.chain())
            }),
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
        if !self.measures_disturbed {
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
            (Some(terms), Some(state)) => Some(lyapunov::complete(
                self.controller.chain(),
                &self.true_phi,
                q,
                &LyapunovTerms {
                    tracking: state.tracking,
                    r: &state.r,
                    ..terms
                },
                None,
            )),
            _ => None,
        };
        Ok(TrueStateSample {
            position_error: errors.e_p.norm(),
            orientation_error: errors.e_v.norm(),
            lyapunov,
        })
    }

    /// Runs to the scenario's duration, or until divergence, a singular Jacobian or `cancel`:
    /// each control tick is sense → control → judge → actuate → observe → step.
    pub fn execute(
        mut self,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> RunReport {
        for o in observers.iter_mut() {
            o.start(&self);
        }
        let mut state = self.begin(observers);
        let wall = Instant::now();
        let mut end = RunEnd::Completed;
        for k in 0..state.ticks {
            if let Err(stop) = self.tick(k, &mut state, observers, cancel) {
                end = stop;
                break;
            }
        }
        if end == RunEnd::Completed {
            for o in observers.iter_mut() {
                o.scene(self.plant.time(), self.plant.as_ref());
            }
        }
        let wall_time = wall.elapsed().as_secs_f64();
        self.conclude(state, end, wall_time, observers)
    }

    /// The loop's state, before the first tick.
    fn begin(&mut self, observers: &mut [&mut dyn Observer]) -> LoopState {
        let n = self.plant.dof();
        let dt = self.control_period();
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
        let theorem2 = self
            .controller
            .sub_task()
            .map(|t| Theorem2Monitor::new(t, redundancy, theorem2_window));
        let metrics = MetricsBuilder::new(
            n,
            self.scenario.duration,
            &criteria,
            self.controller
                .sub_task()
                .zip(theorem2.as_ref())
                .map(|(t, monitor)| (t, redundancy, monitor.finish())),
        );
        if self.controller.sub_task().is_some() && redundancy == 0 {
            for o in observers.iter_mut() {
                o.event(0.0, &Event::NoRedundancy);
            }
        }
        let ticks = (self.scenario.duration / dt).round() as usize;
        LoopState {
            ticks,
            timer: TickTimer::with_capacity(ticks),
            interface: self.hardware.clone().map(|interface| {
                (
                    HardwareMonitor::new(interface, dt),
                    InterfaceCommand::new(n),
                    vec![0.0; n],
                )
            }),
            dt,
            scene_every: ((1.0 / (self.scenario.record.scene_rate * dt)).round() as usize).max(1),
            initial_q: self.plant.positions().to_vec(),
            beta_true_initial: self.true_beta(),
            metrics,
            monitors: monitors_for(
                self.controller.as_ref(),
                self.plant.joint_limits(),
                &self.velocity_limits,
                (
                    criteria.min_sigma,
                    observers.iter().any(|o| o.uses_sigma_min()),
                ),
                theorem2,
            ),
            // Jumps of the desired trajectory (only an `allow_jumps` scenario has any): each is
            // an event, and the tick that first sees it is left out of the Lyapunov probe.
            jumps: self.scenario.trajectory.jumps(self.scenario.duration),
            next_jump: 0,
            q_seen: vec![0.0; n],
            qd_seen: vec![0.0; n],
            torque_limits: self.plant.torque_limits().to_vec(),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            saturated: vec![false; n],
            applied: vec![0.0; n],
            // Room for more events than one tick has in practice (each interface limit may
            // start or end on every joint at once): pushing them allocates nothing.
            events: Vec::with_capacity(
                8 * n + 8 + n * self.hardware.as_ref().map_or(0, |h| h.limits.len()),
            ),
        }
    }

    /// One control tick; `Err` ends the run.
    fn tick(
        &mut self,
        k: usize,
        state: &mut LoopState,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> Result<(), RunEnd> {
        let t = self.plant.time();
        if cancel.load(Ordering::Relaxed) {
            return Err(RunEnd::Interrupted { time: t });
        }
        self.disturb_plant(t, observers)?;
        let desired = self.scenario.trajectory.sample(t);
        self.sense(t, state);
        let started = Instant::now();
        self.control(t, &desired, state)?;
        state.timer.add(started.elapsed());
        let truth = self.judge(t, &desired, state)?;
        self.actuate(t, state)?;
        self.observe(k, t, &desired, truth, state, observers);
        self.step(t, observers, cancel)
    }

    /// What the disturbances do to the plant at the tick at `t` (a payload welded on), each an
    /// event; the probe's true φ follows a change of the plant's parameters.
    fn disturb_plant(&mut self, t: f64, observers: &mut [&mut dyn Observer]) -> Result<(), RunEnd> {
        for i in 0..self.disturbances.len() {
            let kind = self.scenario.disturbances[i].0.kind();
            let acted = self.disturbances[i]
                .at_tick(t, self.plant.as_mut())
                .map_err(|err| RunEnd::Diverged {
                    time: t,
                    reason: format!("{kind}: {err}"),
                })?;
            let Some(what) = acted else { continue };
            if what.parameters_changed {
                self.true_phi =
                    (self.plant.true_parameters(self.controller.chain())).map_err(|err| {
                        RunEnd::Diverged {
                            time: t,
                            reason: format!("{kind}: {err}"),
                        }
                    })?;
            }
            let event = Event::Disturbed {
                kind,
                text: what.text,
            };
            for o in observers.iter_mut() {
                o.event(t, &event);
            }
        }
        Ok(())
    }

    /// The plant's true state into the loop's buffers, and what the controller measures of it
    /// when the scenario disturbs the measurement; this tick's trajectory jumps as events.
    fn sense(&mut self, t: f64, state: &mut LoopState) {
        state.q.copy_from_slice(self.plant.positions());
        state.qd.copy_from_slice(self.plant.velocities());
        if self.measures_disturbed {
            state.q_seen.copy_from_slice(&state.q);
            state.qd_seen.copy_from_slice(&state.qd);
            for d in &mut self.disturbances {
                d.measure(&mut state.q_seen, &mut state.qd_seen);
            }
        }
        state.events.clear();
        while let Some(jump) = state
            .jumps
            .get(state.next_jump)
            .filter(|j| j.time <= t + 1e-12)
        {
            state.events.push(Event::TrajectoryJump {
                quantity: jump.quantity,
                size: jump.size,
                segment: jump.segment,
            });
            state.next_jump += 1;
        }
    }

    /// The controller's tick on what it measures.
    fn control(&mut self, t: f64, desired: &DesiredState, state: &LoopState) -> Result<(), RunEnd> {
        let (q_seen, qd_seen) = match self.measures_disturbed {
            true => (state.q_seen.as_slice(), state.qd_seen.as_slice()),
            false => (state.q.as_slice(), state.qd.as_slice()),
        };
        self.controller
            .tick(t, q_seen, qd_seen, desired, state.dt)
            .map(|_| ())
            .map_err(|err| RunEnd::Singular {
                time: t,
                reason: err.to_string(),
            })
    }

    /// What the verdict judges at this tick, before the torque acts: the plant's true errors
    /// (and, with disturbed measurements, V at the true state).
    fn judge(
        &mut self,
        t: f64,
        desired: &DesiredState,
        state: &LoopState,
    ) -> Result<TrueStateSample, RunEnd> {
        self.true_state(t, &state.q, &state.qd, desired)
            .map_err(|err| plant_end(t, err))
    }

    /// The controller's torque to the plant, clamped at its limits; with `[hardware]`, through
    /// the robot's interface (gravity taken off and added back where the interface compensates
    /// it, the vendor's rate limiter where the scenario applies it).
    fn actuate(&mut self, t: f64, state: &mut LoopState) -> Result<(), RunEnd> {
        let mut torque = self.controller.last_output().torque.as_slice();
        if let Some((monitor, command, to_plant)) = &mut state.interface {
            let interface = monitor.interface();
            if interface.gravity_compensated {
                // The interface's own gravity model is the robot's: the plant's true φ.
                self.controller.chain().gravity_torque_into(
                    &state.q,
                    &self.true_phi,
                    &mut command.gravity,
                );
            }
            command.send(
                torque,
                interface.rate_limiter.as_deref(),
                state.dt,
                to_plant,
            );
            torque = to_plant;
        }
        let saturated = self
            .plant
            .apply_torques(torque)
            .map_err(|err| plant_end(t, err))?;
        for (j, s) in state.saturated.iter_mut().enumerate() {
            *s = saturated.contains(j);
        }
        for ((a, t), l) in state
            .applied
            .iter_mut()
            .zip(torque.iter())
            .zip(&state.torque_limits)
        {
            *a = t.clamp(-l, *l);
        }
        Ok(())
    }

    /// The tick to the monitors (events and signals), the metrics and the observers.
    fn observe(
        &mut self,
        k: usize,
        t: f64,
        desired: &DesiredState,
        truth: TrueStateSample,
        state: &mut LoopState,
        observers: &mut [&mut dyn Observer],
    ) {
        let out = self.controller.last_output();
        // The events so far are the trajectory's jumps: V's change there is not an increase.
        let trajectory_jump = !state.events.is_empty();
        // ½rᵀMr by the plant's own M at the true θ, where the plant has it at hand.
        let true_kinetic_energy = self
            .controller
            .lyapunov_terms()
            .and_then(|terms| self.plant.kinetic_energy(terms.r.as_slice()));
        let view = TickView {
            time: t,
            q: &state.q,
            qd: &state.qd,
            applied: &state.applied,
            saturated: &state.saturated,
            output: out,
            controller: self.controller.as_ref(),
            true_phi: &self.true_phi,
            true_kinetic_energy,
        };
        let mut signals = TickSignals::default();
        for monitor in &mut state.monitors {
            monitor.observe(&view, &mut state.events, &mut signals);
        }
        if let Some((monitor, command, _)) = &mut state.interface {
            monitor.observe(t, command, &state.q, &state.qd, &mut state.events);
        }
        let derived = state.metrics.add(&MetricSample {
            time: t,
            controller_position_error: out.errors.e_p.norm(),
            controller_orientation_error: out.errors.e_v.norm(),
            e0: out.errors.e0,
            filtered_error: out.filtered_error,
            saturated: &state.saturated,
            velocities: &state.qd,
            velocity_limits: &self.velocity_limits,
            sigma_min: signals.sigma_min,
            phi_norm: self.controller.parameter_estimate().map(|phi| phi.norm()),
            truth,
            trajectory_jump,
            lyapunov: signals.lyapunov,
            torque: &state.applied,
            self_motion: out.self_motion.norm(),
            joint_limit_margin: joint_limit_margin(self.controller.chain(), &state.q),
            sub_task: out.sub_task.as_ref(),
        });
        let sample = TickSample {
            time: t,
            q: &state.q,
            qd: &state.qd,
            desired,
            output: out,
            applied_torque: &state.applied,
            interface_command: state.interface.as_ref().map(|(_, c, _)| c.sent.as_slice()),
            saturated: &state.saturated,
            phi_hat: self.controller.parameter_estimate(),
            friction_torque: &self.friction_torque,
            sigma_min: signals.sigma_min,
            lyapunov: signals.lyapunov,
            lyapunov_increase: derived.lyapunov_increase,
            truth,
            theorem2_margin: signals.theorem2_margin,
        };
        for o in observers.iter_mut() {
            for e in &state.events {
                o.event(t, e);
            }
            o.tick(&sample);
            if k.is_multiple_of(state.scene_every) {
                o.scene(t, self.plant.as_ref());
            }
        }
    }

    /// The physics over one control period, with the disturbances' end-effector forces and the
    /// plant-side friction applied at each step.
    fn step(
        &mut self,
        t: f64,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> Result<(), RunEnd> {
        for step in 0..self.steps_per_tick {
            // A long tick (a tiny timestep) still answers an interrupt within ~1000 steps.
            if step % 1024 == 1023 && cancel.load(Ordering::Relaxed) {
                return Err(RunEnd::Interrupted {
                    time: self.plant.time(),
                });
            }
            let now = self.plant.time();
            let force = self.end_effector_force(now, observers);
            self.plant
                .apply_end_effector_force(force)
                .map_err(|err| plant_end(t, err))?;
            if let Some(law) = &self.friction {
                law.applied(self.plant.velocities(), &mut self.friction_torque);
                self.plant.apply_joint_forces(&self.friction_torque);
            }
            self.plant.step().map_err(|err| plant_end(t, err))?;
            if self.actuator_friction {
                if self.friction.is_none() {
                    self.friction_torque.fill(0.0);
                }
                self.plant.add_actuator_friction(&mut self.friction_torque);
            }
        }
        Ok(())
    }

    /// The metrics, the verdict and the report, after the last tick.
    fn conclude(
        mut self,
        state: LoopState,
        end: RunEnd,
        wall_time: f64,
        observers: &mut [&mut dyn Observer],
    ) -> RunReport {
        let criteria = self.scenario.criteria;
        let mut metrics = state.metrics.finish();
        for monitor in &state.monitors {
            monitor.finish(&mut metrics);
        }
        let beta_true_final = self.true_beta();
        if let Some(st) = metrics.sub_task.as_mut() {
            st.beta_true = BetaTrue::new(state.beta_true_initial, beta_true_final);
        }
        let hardware = state
            .interface
            .as_ref()
            .map(|(monitor, _, _)| monitor.finish());
        let cycle = self.hardware.as_ref().map_or(state.dt, |h| h.cycle);
        let results = evaluate(
            &criteria,
            &metrics,
            &end,
            self.controller.sub_task().is_some(),
            hardware.as_ref(),
            &self
                .controller
                .chain()
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect::<Vec<_>>(),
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
            initial_q: state.initial_q,
            final_q: self.plant.positions().to_vec(),
            sampled_data: self.sampled_data.clone(),
            preflight: self.preflight.clone(),
            auto_gains: self.auto_gains.clone(),
            warnings: self.warnings.clone(),
            hardware,
            tick_time: state.timer.finish(cycle),
            thresholds: criteria,
            attribution: Vec::new(),
        };
        for o in observers.iter_mut() {
            o.finish(&report);
        }
        report
    }
}

/// What the loop keeps across ticks, allocated once before the first.
struct LoopState {
    ticks: usize,
    /// The law's compute time at each tick.
    timer: TickTimer,
    /// With `[hardware]`: the judge of the interface's limits, what the interface receives, and
    /// the torque that then reaches the plant.
    interface: Option<(HardwareMonitor, InterfaceCommand, Vec<f64>)>,
    /// The control period, s.
    dt: f64,
    /// Observers see the scene every this many ticks.
    scene_every: usize,
    initial_q: Vec<f64>,
    beta_true_initial: f64,
    metrics: MetricsBuilder,
    monitors: Vec<Box<dyn Monitor>>,
    jumps: Vec<crate::trajectory::Jump>,
    next_jump: usize,
    torque_limits: Vec<f64>,
    /// The plant's true θ, θ̇ at this tick.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// What the controller measures of them, when a disturbance changes it.
    q_seen: Vec<f64>,
    qd_seen: Vec<f64>,
    saturated: Vec<bool>,
    /// τ as the plant applied it (clamped).
    applied: Vec<f64>,
    /// This tick's events.
    events: Vec<Event>,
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
        PlantError::WrongLength { .. } | PlantError::Unsupported(_) => RunEnd::Diverged {
            time: fallback_time,
            reason: err.to_string(),
        },
    }
}
