//! Would the real robot accept the run? Every tick is judged on what the robot's controller
//! interface would receive, the commanded torque (less gravity where the interface compensates
//! it, after the vendor's rate limiter where the scenario applies it), and on the joint state
//! the plant reports (angles and velocities; accelerations and jerks as finite differences at
//! the control rate), against the limits of `[hardware]` ([`crate::plant::hardware`]).
//!
//! Before the first tick the interface holds a command of zero (Franka's controller
//! requirements: τ_d = 0 at the start), so the first command's step counts as a torque rate.

use serde::Serialize;

use super::events::Event;
use crate::plant::hardware::{Consequence, JointBounds, Limit, limit_rate};
use crate::robot::Chain;
use crate::scenario::{HardwareSpec, Scenario, ScenarioError};

/// `[hardware]` resolved for the run's arm: every list one entry per joint, with the joints'
/// names.
#[derive(Debug, Clone)]
pub struct HardwareInterface {
    pub profile: Option<String>,
    /// "Panda (franka-fci)".
    pub robot: String,
    /// The interface's cycle, s.
    pub cycle: f64,
    pub gravity_compensated: bool,
    pub limits: Vec<JointBounds>,
    /// The rates `rate_limit = true` holds the commands to, per joint.
    pub rate_limiter: Option<Vec<f64>>,
    /// The URDF's joint names, for messages.
    pub joint_names: Vec<String>,
}

impl HardwareInterface {
    /// `spec` for `chain`'s arm; a list that fits neither one value nor one per joint, or a
    /// profile made for another number of joints, is an error naming the key.
    pub fn resolve(
        spec: &HardwareSpec,
        chain: &Chain,
        scenario: &Scenario,
    ) -> Result<Self, ScenarioError> {
        let n = chain.dof();
        let resolve = |values: &[f64], key: &str| -> Result<Vec<f64>, ScenarioError> {
            match values.len() {
                1 => Ok(vec![values[0]; n]),
                len if len == n => Ok(values.to_vec()),
                len => Err(scenario.error_at(
                    key,
                    format!(
                        "{} has {len} values for an arm of {n} joints{}",
                        spec.interface.robot,
                        if spec.profile.is_some() {
                            ": the profile describes another arm"
                        } else {
                            ""
                        }
                    ),
                )),
            }
        };
        let key_of = |limit: Limit| match limit {
            Limit::Position => "hardware.profile".to_string(),
            other => format!("hardware.{}", other.name().replace(' ', "_")),
        };
        let mut limits = Vec::new();
        for bounds in &spec.interface.limits {
            let key = key_of(bounds.limit);
            let key = if scenario.lines.line_of(&key).is_some() {
                key
            } else {
                "hardware.profile".to_string()
            };
            limits.push(if bounds.limit == Limit::Position {
                if bounds.ranges.len() != n {
                    return Err(scenario.error_at(
                        &key,
                        format!(
                            "{} has joint ranges for {} joints; this arm has {n}: the profile \
                             describes another arm",
                            spec.interface.robot,
                            bounds.ranges.len()
                        ),
                    ));
                }
                bounds.clone()
            } else {
                JointBounds {
                    bounds: resolve(&bounds.bounds, &key)?,
                    ..bounds.clone()
                }
            });
        }
        let rate_limiter = spec
            .rate_limiter
            .as_deref()
            .map(|rates| resolve(rates, "hardware.rate_limit"))
            .transpose()?;
        Ok(Self {
            profile: spec.profile.clone(),
            robot: spec.interface.robot.clone(),
            cycle: spec.interface.cycle,
            gravity_compensated: spec.interface.gravity_compensated,
            limits,
            rate_limiter,
            joint_names: chain.joints().iter().map(|j| j.name.clone()).collect(),
        })
    }
}

/// What the robot's interface receives, tick by tick: the command τ_c (the controller's τ
/// less g(θ) where the interface compensates gravity), rate-limited when the scenario says so.
pub(super) struct InterfaceCommand {
    /// The interface's command at this tick (`tau_J_d`), and at the previous one (zero before
    /// the first).
    pub sent: Vec<f64>,
    pub last: Vec<f64>,
    /// g(θ) at this tick, added back for the plant (zero where the interface does not
    /// compensate gravity).
    pub gravity: Vec<f64>,
}

impl InterfaceCommand {
    pub fn new(n: usize) -> Self {
        Self {
            sent: vec![0.0; n],
            last: vec![0.0; n],
            gravity: vec![0.0; n],
        }
    }

    /// The command for the controller's `torque` (with `gravity` already in place), limited by
    /// `rate_limiter` over `dt`; what the plant then gets is `sent + gravity`, into `plant`.
    pub fn send(
        &mut self,
        torque: &[f64],
        rate_limiter: Option<&[f64]>,
        dt: f64,
        plant: &mut [f64],
    ) {
        std::mem::swap(&mut self.last, &mut self.sent);
        for ((s, t), g) in self.sent.iter_mut().zip(torque).zip(&self.gravity) {
            *s = t - g;
        }
        if let Some(rates) = rate_limiter {
            limit_rate(rates, dt, &self.last, &mut self.sent);
        }
        for ((p, s), g) in plant.iter_mut().zip(&self.sent).zip(&self.gravity) {
            *p = s + g;
        }
    }
}

/// One limit's record on one joint.
#[derive(Debug, Clone, Copy, Default)]
struct JointRecord {
    over: bool,
    ticks: usize,
    first_t: Option<f64>,
    /// The value when first exceeded, and its ratio.
    first_value: f64,
    first_ratio: f64,
    /// The value at the largest ratio, and the ratio.
    worst_value: f64,
    worst_ratio: f64,
}

/// Watches every tick against the interface's limits.
pub(super) struct HardwareMonitor {
    interface: HardwareInterface,
    dt: f64,
    /// Per limit of `interface.limits`, per joint.
    records: Vec<Vec<JointRecord>>,
    last_qd: Vec<f64>,
    acceleration: Vec<f64>,
    last_acceleration: Vec<f64>,
    ticks: usize,
}

impl HardwareMonitor {
    pub fn new(interface: HardwareInterface, dt: f64) -> Self {
        let n = interface.joint_names.len();
        let records = vec![vec![JointRecord::default(); n]; interface.limits.len()];
        Self {
            interface,
            dt,
            records,
            last_qd: vec![0.0; n],
            acceleration: vec![0.0; n],
            last_acceleration: vec![0.0; n],
            ticks: 0,
        }
    }

    pub fn interface(&self) -> &HardwareInterface {
        &self.interface
    }

    /// One tick: the command the interface received now and before, the plant's θ and θ̇.
    pub fn observe(
        &mut self,
        time: f64,
        command: &InterfaceCommand,
        q: &[f64],
        qd: &[f64],
        events: &mut Vec<Event>,
    ) {
        let k = self.ticks;
        self.ticks += 1;
        std::mem::swap(&mut self.acceleration, &mut self.last_acceleration);
        for ((a, v), last) in self.acceleration.iter_mut().zip(qd).zip(&self.last_qd) {
            *a = (v - last) / self.dt;
        }
        self.last_qd.copy_from_slice(qd);
        for (bounds, records) in self.interface.limits.iter().zip(&mut self.records) {
            for (j, record) in records.iter_mut().enumerate() {
                let value = match bounds.limit {
                    Limit::TorqueRate => (command.sent[j] - command.last[j]) / self.dt,
                    Limit::Torque => command.sent[j],
                    Limit::Position => q[j],
                    Limit::Velocity => qd[j],
                    // Differences need one and two earlier ticks.
                    Limit::Acceleration if k >= 1 => self.acceleration[j],
                    Limit::Jerk if k >= 2 => {
                        (self.acceleration[j] - self.last_acceleration[j]) / self.dt
                    }
                    Limit::Acceleration | Limit::Jerk => continue,
                };
                let (ratio, bound) = ratio_and_bound(bounds, j, value);
                let over = ratio > 1.0;
                if ratio > record.worst_ratio {
                    record.worst_ratio = ratio;
                    record.worst_value = value;
                }
                if over {
                    record.ticks += 1;
                    if record.first_t.is_none() {
                        record.first_t = Some(time);
                        record.first_value = value;
                        record.first_ratio = ratio;
                    }
                }
                if over && !record.over {
                    events.push(Event::HardwareLimitExceeded {
                        limit: bounds.limit,
                        joint: j,
                        value,
                        bound,
                    });
                } else if !over && record.over {
                    events.push(Event::HardwareLimitLeft {
                        limit: bounds.limit,
                        joint: j,
                        value,
                    });
                }
                record.over = over;
            }
        }
    }

    /// The run's account against the interface.
    pub fn finish(&self) -> HardwareReport {
        let mut violations = Vec::new();
        let mut worst_ratio = Vec::new();
        for (bounds, records) in self.interface.limits.iter().zip(&self.records) {
            let worst = records.iter().map(|r| r.worst_ratio).fold(0.0, f64::max);
            worst_ratio.push(WorstRatio {
                limit: bounds.limit,
                ratio: worst,
                consequence: bounds.consequence,
            });
            for (j, r) in records.iter().enumerate() {
                let Some(first_t) = r.first_t else { continue };
                violations.push(Violation {
                    limit: bounds.limit,
                    joint: self.interface.joint_names[j].clone(),
                    joint_index: j,
                    first_t,
                    first_value: r.first_value,
                    first_ratio: r.first_ratio,
                    worst_value: r.worst_value,
                    worst_ratio: r.worst_ratio,
                    bound: ratio_and_bound(bounds, j, r.worst_value).1,
                    ticks: r.ticks,
                    consequence: bounds.consequence,
                });
            }
        }
        // By when each was first exceeded; at one tick, the furthest beyond its bound first.
        violations.sort_by(|a, b| {
            a.first_t
                .total_cmp(&b.first_t)
                .then(b.first_ratio.total_cmp(&a.first_ratio))
        });
        let stop = violations
            .iter()
            .find(|v| v.consequence == Consequence::Stops)
            .cloned();
        HardwareReport {
            profile: self.interface.profile.clone(),
            robot: self.interface.robot.clone(),
            cycle: self.interface.cycle,
            gravity_compensated: self.interface.gravity_compensated,
            rate_limited: self.interface.rate_limiter.is_some(),
            accepted: stop.is_none(),
            stop,
            violations,
            worst_ratio,
        }
    }
}

/// |value| over its bound (for a position, its distance from the range's middle over half the
/// range: 1 at either end; 0 for a joint without a finite range), and the bound it is judged
/// against (for a position, the nearer end).
fn ratio_and_bound(bounds: &JointBounds, j: usize, value: f64) -> (f64, f64) {
    if bounds.limit == Limit::Position {
        let [lower, upper] = bounds.ranges[j];
        let middle = 0.5 * (lower + upper);
        let end = if value < middle { lower } else { upper };
        if !(lower.is_finite() && upper.is_finite()) {
            return (0.0, end);
        }
        ((value - middle).abs() / (0.5 * (upper - lower)), end)
    } else {
        (value.abs() / bounds.bounds[j], bounds.bounds[j])
    }
}

/// One limit exceeded on one joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    pub limit: Limit,
    pub joint: String,
    /// From 0, in the URDF chain's order.
    pub joint_index: usize,
    /// The first tick it was exceeded, s, the value then and its ratio to the bound (for a
    /// position, its distance from the range's middle over half the range).
    pub first_t: f64,
    pub first_value: f64,
    pub first_ratio: f64,
    /// The value at its largest ratio to the bound over the run, and that ratio.
    pub worst_value: f64,
    pub worst_ratio: f64,
    /// The bound it was judged against (for a position, the nearer end of the range).
    pub bound: f64,
    /// Ticks it was exceeded on.
    pub ticks: usize,
    pub consequence: Consequence,
}

impl Violation {
    /// "torque rate 52,786 N·m/s on panda_joint4 (limit 1000)", at the worst tick.
    pub fn describe(&self) -> String {
        self.describe_value(self.worst_value)
    }

    /// The same at the first tick it was exceeded: where the robot would have stopped.
    pub fn describe_first(&self) -> String {
        self.describe_value(self.first_value)
    }

    fn describe_value(&self, value: f64) -> String {
        format!(
            "{} {} {} on {} (limit {})",
            self.limit.name(),
            significant(value),
            self.limit.unit(),
            self.joint,
            significant(self.bound)
        )
    }
}

/// The largest ratio to one limit over every joint and tick (> 1: exceeded).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstRatio {
    pub limit: Limit,
    pub ratio: f64,
    pub consequence: Consequence,
}

/// `report.hardware`: the run judged against the robot's interface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HardwareReport {
    pub profile: Option<String>,
    pub robot: String,
    /// The interface's cycle, s.
    pub cycle: f64,
    pub gravity_compensated: bool,
    /// The commands went through the interface's rate limiter (`rate_limit = true`).
    pub rate_limited: bool,
    /// No limit whose breach stops the robot was exceeded.
    pub accepted: bool,
    /// The first such breach: where the robot would have stopped.
    pub stop: Option<Violation>,
    /// Every limit exceeded on every joint, by when it first was.
    pub violations: Vec<Violation>,
    pub worst_ratio: Vec<WorstRatio>,
}

impl HardwareReport {
    /// The verdict's line: "a real Panda (franka-fci) would have stopped at t = 0.001 s: torque
    /// rate 52,786 N·m/s on panda_joint4 (limit 1000)", or what it accepted.
    pub fn describe(&self) -> String {
        match &self.stop {
            Some(stop) => format!(
                "a real {} would have stopped at t = {:.3} s: {}",
                self.robot,
                stop.first_t,
                stop.describe_first()
            ),
            None => {
                let clipped = self
                    .violations
                    .iter()
                    .map(Violation::describe)
                    .collect::<Vec<_>>();
                let mut text = format!("a real {} would have accepted the run", self.robot);
                if !clipped.is_empty() {
                    text.push_str(&format!(" (it would not deliver {})", clipped.join("; ")));
                }
                text
            }
        }
    }

    /// The largest ratio over the limits whose breach stops the robot (0 with none).
    pub fn worst_stopping_ratio(&self) -> f64 {
        self.worst_ratio
            .iter()
            .filter(|w| w.consequence == Consequence::Stops)
            .map(|w| w.ratio)
            .fold(0.0, f64::max)
    }
}

/// `x` to 4 significant digits, whole numbers from 1000 on, grouped in thousands from 10,000
/// on: 52,786; 1000; 15.72; 0.01234.
fn significant(x: f64) -> String {
    let magnitude = x.abs();
    if !magnitude.is_finite() || magnitude == 0.0 {
        return format!("{x}");
    }
    if magnitude < 1000.0 {
        let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
        return format!("{x:.decimals$}");
    }
    let digits = format!("{magnitude:.0}");
    if magnitude < 10_000.0 {
        return if x < 0.0 {
            format!("-{digits}")
        } else {
            digits
        };
    }
    let mut grouped = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push(',');
        }
        grouped.push(c);
    }
    if x < 0.0 {
        format!("-{grouped}")
    } else {
        grouped
    }
}
