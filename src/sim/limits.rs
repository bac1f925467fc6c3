//! What the arm really did against its limits: joints at or beyond the ends of their ranges (the
//! plant's ranges, which MuJoCo enforces with soft constraints) and applied torques above the
//! URDF's effort limits (which nothing enforces). Each is an event when it starts (and, for a
//! joint limit, when it ends) and a metric of the run.

use serde::Serialize;

use super::events::Event;

/// A joint within this distance of an end of its range counts as on its limit, rad. MuJoCo's
/// limits are soft: a joint pressed against one sits a little beyond it, one resting on it may
/// sit a hair inside.
pub const JOINT_LIMIT_TOLERANCE: f64 = 1e-3;

/// Ticks spent on the joint limits.
#[derive(Debug, Clone, Default, Serialize)]
pub struct JointLimitMetrics {
    /// Fraction of ticks each joint was at or beyond an end of its range.
    pub fraction_per_joint: Vec<f64>,
    /// Fraction of ticks with any joint there.
    pub fraction_any: f64,
    /// The first tick a joint reached its limit: time (s) and joint (from 0).
    pub first_at: Option<f64>,
    pub first_joint: Option<usize>,
    /// The joint with the largest fraction (when any joint reached its limit).
    pub worst_joint: Option<usize>,
    /// [`JOINT_LIMIT_TOLERANCE`], rad.
    pub tolerance: f64,
}

/// Applied torques against the URDF's effort limits.
#[derive(Debug, Clone, Default, Serialize)]
pub struct EffortMetrics {
    /// Fraction of ticks with some joint's applied |τ| above its URDF effort.
    pub fraction: f64,
    /// Largest |τᵢ| / effortᵢ over the run (0 when no joint has an effort limit).
    pub worst_ratio: f64,
    /// The joint (from 0) and time (s) of that largest ratio.
    pub joint: Option<usize>,
    pub at: Option<f64>,
}

/// Watches the joint angles and applied torques tick by tick.
pub struct LimitMonitor {
    ranges: Vec<[f64; 2]>,
    efforts: Vec<f64>,
    on_limit: Vec<bool>,
    over_effort: Vec<bool>,
    limit_ticks: Vec<usize>,
    limit_any: usize,
    first: Option<(f64, usize)>,
    effort_ticks: usize,
    worst: (f64, Option<usize>, Option<f64>),
    ticks: usize,
}

impl LimitMonitor {
    /// `ranges`: the plant's joint ranges; `efforts`: the URDF's effort limits (∞ where none).
    pub fn new(ranges: &[[f64; 2]], efforts: &[f64]) -> Self {
        let n = ranges.len();
        Self {
            ranges: ranges.to_vec(),
            efforts: efforts.to_vec(),
            on_limit: vec![false; n],
            over_effort: vec![false; n],
            limit_ticks: vec![0; n],
            limit_any: 0,
            first: None,
            effort_ticks: 0,
            worst: (0.0, None, None),
            ticks: 0,
        }
    }

    /// One tick at the true θ with the applied (clamped) τ; pushes the events that start or end.
    pub fn observe(&mut self, time: f64, q: &[f64], torque: &[f64], events: &mut Vec<Event>) {
        self.ticks += 1;
        let (mut any_limit, mut any_effort) = (false, false);
        for (j, (&q, &[lower, upper])) in q.iter().zip(&self.ranges).enumerate() {
            let side = if q <= lower + JOINT_LIMIT_TOLERANCE {
                Some(lower)
            } else if q >= upper - JOINT_LIMIT_TOLERANCE {
                Some(upper)
            } else {
                None
            };
            match (side, self.on_limit[j]) {
                (Some(limit), false) => events.push(Event::JointLimitReached {
                    joint: j,
                    position: q,
                    limit,
                }),
                (None, true) => events.push(Event::JointLimitLeft {
                    joint: j,
                    position: q,
                }),
                _ => {}
            }
            self.on_limit[j] = side.is_some();
            if side.is_some() {
                any_limit = true;
                self.limit_ticks[j] += 1;
                self.first.get_or_insert((time, j));
            }
        }
        for (j, (&tau, &effort)) in torque.iter().zip(&self.efforts).enumerate() {
            let ratio = tau.abs() / effort;
            let over = ratio > 1.0;
            if over && !self.over_effort[j] {
                events.push(Event::EffortExceeded {
                    joint: j,
                    torque: tau,
                    effort,
                });
            }
            self.over_effort[j] = over;
            any_effort |= over;
            if ratio > self.worst.0 {
                self.worst = (ratio, Some(j), Some(time));
            }
        }
        self.limit_any += usize::from(any_limit);
        self.effort_ticks += usize::from(any_effort);
    }

    pub fn finish(&self) -> (JointLimitMetrics, EffortMetrics) {
        let fraction = |count: usize| match self.ticks {
            0 => 0.0,
            ticks => count as f64 / ticks as f64,
        };
        let worst_joint = (0..self.limit_ticks.len())
            .filter(|&j| self.limit_ticks[j] > 0)
            .max_by_key(|&j| self.limit_ticks[j]);
        (
            JointLimitMetrics {
                fraction_per_joint: self.limit_ticks.iter().map(|&c| fraction(c)).collect(),
                fraction_any: fraction(self.limit_any),
                first_at: self.first.map(|(t, _)| t),
                first_joint: self.first.map(|(_, j)| j),
                worst_joint,
                tolerance: JOINT_LIMIT_TOLERANCE,
            },
            EffortMetrics {
                fraction: fraction(self.effort_ticks),
                worst_ratio: self.worst.0,
                joint: self.worst.1,
                at: self.worst.2,
            },
        )
    }
}
