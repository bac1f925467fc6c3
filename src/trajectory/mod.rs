//! Desired end-effector trajectories, exact to the second derivative: p_d, ṗ_d, p̈_d, R_d (hence
//! q_d), ω_d and ω̇_d (base frame) at any time.
//!
//! A trajectory is a sequence of [`Segment`]s, each combining a position motion with an
//! orientation motion for a duration; after the last segment the final pose is held.

mod orientation;
mod position;

use nalgebra::{Matrix3, Vector3};

pub use orientation::OrientationMotion;
pub use position::PositionMotion;

/// The desired pose and its derivatives at one instant, all in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredState {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// R_d (20).
    pub rotation: Matrix3<f64>,
    /// ω_d, with Ṙ_d = ω_d^× R_d.
    pub angular_velocity: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

/// One piece of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Length of the segment, s (> 0).
    pub duration: f64,
    pub position: PositionMotion,
    pub orientation: OrientationMotion,
}

impl Segment {
    /// The state `t` seconds into the segment.
    pub fn sample(&self, t: f64) -> DesiredState {
        let (position, velocity, acceleration) = self.position.sample(t);
        let (rotation, angular_velocity, angular_acceleration) = self.orientation.sample(t);
        DesiredState {
            position,
            velocity,
            acceleration,
            rotation,
            angular_velocity,
            angular_acceleration,
        }
    }
}

/// A sequence of segments. Time runs from 0; before 0 the first sample is used, after the end
/// the final pose is held at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    segments: Vec<Segment>,
}

impl Trajectory {
    /// `segments` must be non-empty with positive durations (the scenario loader checks).
    pub fn new(segments: Vec<Segment>) -> Self {
        assert!(
            !segments.is_empty(),
            "a trajectory needs at least one segment"
        );
        Self { segments }
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total duration of all segments, s.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.duration).sum()
    }

    /// The desired state at time `t`.
    pub fn sample(&self, t: f64) -> DesiredState {
        let mut start = 0.0;
        for segment in &self.segments {
            if t < start + segment.duration {
                return segment.sample((t - start).max(0.0));
            }
            start += segment.duration;
        }
        let last = self.segments.last().expect("non-empty");
        let end = last.sample(last.duration);
        DesiredState {
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            ..end
        }
    }
}

/// The quintic minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ over `duration`, with ṡ and s̈.
pub(crate) fn minimum_jerk(t: f64, duration: f64) -> (f64, f64, f64) {
    let tau = (t / duration).clamp(0.0, 1.0);
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / duration;
    let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (duration * duration);
    (s, ds, dds)
}
