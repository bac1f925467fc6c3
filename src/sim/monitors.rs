//! Monitors: observers of the loop's ticks that turn what the plant did and what the controller
//! exposes into events (and, at the end, into the run's metrics). The loop runs whichever the
//! run has, in order, without knowing what any of them watches.

use super::limits::LimitMonitor;
use super::metrics::Metrics;
use super::outcome::Event;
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
    /// σ_min(J) (exact at every crossing of the threshold: `sim::sigma`).
    pub sigma_min: f64,
}

/// What monitors derive from a tick for the observers to show.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TickSignals {
    /// Theorem 2's (45) bound minus |y_a|, while the theorem applies in its window.
    pub theorem2_margin: Option<f64>,
}

/// Watches ticks; pushes the events that start (or end) at this one.
pub(super) trait Monitor {
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, signals: &mut TickSignals);

    /// What the monitor adds to the run's metrics.
    fn finish(&self, _metrics: &mut Metrics) {}
}

/// The monitors of a run of `controller`: every run's, plus Theorem 2's (`theorem2`) when the
/// controller runs a sub-task, and condition (46)'s when it runs one on a redundant arm.
pub(super) fn monitors_for(
    controller: &dyn Controller,
    joint_ranges: &[[f64; 2]],
    velocity_limits: &[f64],
    min_sigma: f64,
    theorem2: Option<Theorem2Monitor>,
) -> Vec<Box<dyn Monitor>> {
    let chain = controller.chain();
    let efforts: Vec<f64> = chain.joints().iter().map(|j| j.effort_limit).collect();
    let mut monitors: Vec<Box<dyn Monitor>> = vec![
        Box::new(JointRates::new(velocity_limits)),
        Box::new(LimitMonitor::new(joint_ranges, &efforts)),
        Box::new(NegativeE0::default()),
        Box::new(LowManipulability {
            min_sigma,
            below: false,
        }),
    ];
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
    fn observe(&mut self, tick: &TickView<'_>, events: &mut Vec<Event>, _: &mut TickSignals) {
        let below = tick.sigma_min < self.min_sigma;
        if below && !self.below {
            events.push(Event::LowManipulability {
                sigma_min: tick.sigma_min,
                min_sigma: self.min_sigma,
            });
        }
        self.below = below;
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
