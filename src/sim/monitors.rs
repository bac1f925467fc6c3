//! Monitors: observers of the loop's ticks that turn what the plant did and what the controller
//! exposes into events (and, at the end, into the run's metrics). The loop runs whichever the
//! run has, in order, without knowing what any of them watches.

use nalgebra::DVector;

use super::events::Event;
use super::limits::LimitMonitor;
use super::lyapunov;
use super::metrics::Metrics;
use super::sigma::SigmaMonitor;
use crate::control::subtask::theorem2::Theorem2Monitor;
use crate::control::{Controller, TickOutput};

/// One control tick as the monitors see it: the plant's true state, the torque it applied, and
/// what the controller reported.
pub(super) struct TickView<'a> {
    pub time: f64,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// τ after clamping at the actuator limits.
    pub applied: &'a [f64],
    pub saturated: &'a [bool],
    pub output: &'a TickOutput,
    /// What the controller exposes beyond its output (its Lyapunov terms).
    pub controller: &'a dyn Controller,
    /// The plant's true φ (the Lyapunov probe's only knowledge of the plant's parameters).
    pub true_phi: &'a DVector<f64>,
    /// ½rᵀMr for the law's r by the plant's own M at θ ([`Plant::kinetic_energy`]), when the
    /// plant has it at hand.
    ///
    /// [`Plant::kinetic_energy`]: crate::plant::Plant::kinetic_energy
    pub true_kinetic_energy: Option<f64>,
}

/// What monitors derive from a tick, for the later monitors, the metrics and the observers.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TickSignals {
    /// σ_min(J) (Remark 1), from [`SigmaProbe`].
    pub sigma_min: f64,
    /// V completed with the plant's truth, from [`LyapunovProbe`], for a law that has one.
    pub lyapunov: Option<f64>,
    /// Theorem 2's (45) bound minus |y_a|, while the theorem applies in its window.
    pub theorem2_margin: Option<f64>,
}

/// Watches ticks; pushes the events that start (or end) at this one.
pub(super) trait Monitor {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, signals: &mut TickSignals);

    /// What the monitor adds to the run's metrics.
    fn finish(&self, _metrics: &mut Metrics) {}
}

/// The monitors of a run of `controller`, in the order they see a tick (a monitor may read
/// the signals of those before it): σ_min; the Lyapunov probe for a law that exposes its
/// Lyapunov terms; every run's events; condition (46)'s for a sub-task on a redundant arm; and
/// Theorem 2's (`theorem2`) for a sub-task. `exact_sigma`: σ_min exactly at every tick (an
/// observer plots it).
pub(super) fn monitors_for(
    controller: &dyn Controller,
    joint_ranges: &[[f64; 2]],
    velocity_limits: &[f64],
    (min_sigma, exact_sigma): (f64, bool),
    theorem2: Option<Theorem2Monitor>,
) -> Vec<Box<dyn Monitor>> {
    let chain = controller.chain();
    let efforts: Vec<f64> = chain.joints().iter().map(|j| j.effort_limit).collect();
    let mut monitors: Vec<Box<dyn Monitor>> = vec![Box::new(SigmaProbe {
        sigma: SigmaMonitor::new(min_sigma),
        exact: exact_sigma,
    })];
    if controller.lyapunov_terms().is_some() {
        monitors.push(Box::new(LyapunovProbe));
    }
    monitors.extend::<[Box<dyn Monitor>; 4]>([
        Box::new(JointRates::new(velocity_limits)),
        Box::new(LimitMonitor::new(joint_ranges, &efforts)),
        Box::new(NegativeE0::default()),
        Box::new(LowManipulability {
            min_sigma,
            below: false,
        }),
    ]);
    if let Some(task) = controller.sub_task()
        && chain.dof() > 6
    {
        monitors.push(Box::new(Condition46 {
            delta_bar: task.delta_bar,
            holds: true,
        }));
    }
    if let Some(monitor) = theorem2 {
        monitors.push(Box::new(monitor));
    }
    monitors
}

/// Theorem 2 over its window, from the sub-task's evaluation the controller reports
/// ([`Theorem2Monitor`]): the margin of (45) at each tick, the report at the end.
impl Monitor for Theorem2Monitor {
    fn observe(&mut self, tick: &TickView<'_>, _: &mut Vec<Event>, signals: &mut TickSignals) {
        if let Some(evaluation) = &tick.output.sub_task {
            signals.theorem2_margin = self.add(tick.time, evaluation);
        }
    }

    fn finish(&self, metrics: &mut Metrics) {
        if let Some(st) = metrics.sub_task.as_mut() {
            st.theorem2 = Theorem2Monitor::finish(self);
        }
    }
}

/// Saturation starting on a joint, and a joint's speed exceeding the URDF's velocity limit
/// (which MuJoCo does not enforce).
struct JointRates {
    velocity_limits: Vec<f64>,
    was_saturated: Vec<bool>,
    was_fast: Vec<bool>,
}

impl JointRates {
    fn new(velocity_limits: &[f64]) -> Self {
        let n = velocity_limits.len();
        Self {
            velocity_limits: velocity_limits.to_vec(),
            was_saturated: vec![false; n],
            was_fast: vec![false; n],
        }
    }
}

impl Monitor for JointRates {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, _: &mut TickSignals) {
        for j in 0..self.velocity_limits.len() {
            if tick.saturated[j] && !self.was_saturated[j] {
                events.push(Event::SaturationStarted { joint: j });
            }
            self.was_saturated[j] = tick.saturated[j];
            let fast = tick.qd[j].abs() > self.velocity_limits[j];
            if fast && !self.was_fast[j] {
                events.push(Event::VelocityLimitExceeded {
                    joint: j,
                    velocity: tick.qd[j],
                    limit: self.velocity_limits[j],
                });
            }
            self.was_fast[j] = fast;
        }
    }
}

impl Monitor for LimitMonitor {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, _: &mut TickSignals) {
        LimitMonitor::observe(self, tick.time, tick.q, tick.applied, events);
    }

    fn finish(&self, metrics: &mut Metrics) {
        (metrics.joint_limits, metrics.effort) = LimitMonitor::finish(self);
    }
}

/// The orientation error passing to the far side of the double cover (e₀ < 0).
#[derive(Default)]
struct NegativeE0 {
    negative: bool,
}

impl Monitor for NegativeE0 {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, _: &mut TickSignals) {
        let e0 = tick.output.errors.e0;
        if e0 < 0.0 && !self.negative {
            events.push(Event::NegativeE0 { e0 });
        }
        self.negative = e0 < 0.0;
    }
}

/// σ_min(J) falling below Remark 1's δ (`[criteria] min_sigma`).
struct LowManipulability {
    min_sigma: f64,
    below: bool,
}

impl Monitor for LowManipulability {
    fn observe(&mut self, _: &TickView<'_>, events: &mut Vec<Event>, signals: &mut TickSignals) {
        let below = signals.sigma_min < self.min_sigma;
        if below && !self.below {
            events.push(Event::LowManipulability {
                sigma_min: signals.sigma_min,
                min_sigma: self.min_sigma,
            });
        }
        self.below = below;
    }
}

/// Remark 1's σ_min(J) of the Jacobian the controller reports, without an eigen-solve at every
/// tick where it provably stays above the running minimum and δ ([`SigmaMonitor`]).
struct SigmaProbe {
    sigma: SigmaMonitor,
    exact: bool,
}

impl Monitor for SigmaProbe {
    fn observe(&mut self, tick: &TickView<'_>, _: &mut Vec<Event>, signals: &mut TickSignals) {
        signals.sigma_min = self.sigma.observe(&tick.output.jacobian, self.exact);
    }

    fn finish(&self, metrics: &mut Metrics) {
        metrics.sigma_exact_evaluations = self.sigma.exact_evaluations();
    }
}

/// The Lyapunov probe: the law's plant-free terms of V at this tick
/// ([`Controller::lyapunov_terms`]) completed with the plant's true M and φ.
struct LyapunovProbe;

impl Monitor for LyapunovProbe {
    fn observe(&mut self, tick: &TickView<'_>, _: &mut Vec<Event>, signals: &mut TickSignals) {
        signals.lyapunov = tick.controller.lyapunov_terms().map(|terms| {
            lyapunov::complete(
                tick.controller.chain(),
                tick.true_phi,
                tick.q,
                &terms,
                tick.true_kinetic_energy,
            )
        });
    }
}

/// Condition (46), ‖J_s(I − J⁺J)‖² > δ̄, failing and holding again, from the sub-task's
/// evaluation the controller reports.
struct Condition46 {
    delta_bar: f64,
    holds: bool,
}

impl Monitor for Condition46 {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, _: &mut TickSignals) {
        let Some(st) = &tick.output.sub_task else {
            return;
        };
        if st.condition_46 == self.holds {
            return;
        }
        events.push(if st.condition_46 {
            Event::Condition46Restored {
                js_n_norm_sq: st.js_n_norm_sq,
            }
        } else {
            Event::Condition46Failed {
                js_n_norm_sq: st.js_n_norm_sq,
                delta_bar: self.delta_bar,
            }
        });
        self.holds = st.condition_46;
    }
}
