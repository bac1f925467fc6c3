//! Desired end-effector trajectories, exact to the second derivative: p_d, ṗ_d, p̈_d, R_d (hence
//! q_d), ω_d and ω̇_d (base frame) at any time.
//!
//! A trajectory is a sequence of [`Segment`]s, each combining a position motion with an
//! orientation motion for a duration; after the last segment the final pose is held.

mod orientation;
mod position;
mod turn;

use nalgebra::{Matrix3, Vector3};

pub use orientation::OrientationMotion;
pub use position::PositionMotion;
pub use turn::variants;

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

impl DesiredState {
    /// The first quantity with a non-finite entry ("velocity", ...), or `None`.
    pub fn non_finite(&self) -> Option<&'static str> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        [
            ("position", finite(self.position.as_slice())),
            ("velocity", finite(self.velocity.as_slice())),
            ("acceleration", finite(self.acceleration.as_slice())),
            ("rotation", finite(self.rotation.as_slice())),
            ("angular velocity", finite(self.angular_velocity.as_slice())),
            (
                "angular acceleration",
                finite(self.angular_acceleration.as_slice()),
            ),
        ]
        .into_iter()
        .find(|(_, ok)| !ok)
        .map(|(name, _)| name)
    }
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
    /// The trajectory's clock at t = 0 (a campaign's random phase), s.
    phase: f64,
    /// Where the segments' poses are measured from: `None`, the world frame; else a pose (the
    /// arm's start, `origin = "start"`) with the axes the segments are written in.
    origin: Option<Origin>,
}

/// A pose the segments are measured from, p₀ and R₀ in the world frame, and the axes B (the
/// arm's base frame's, in the world; `None`: the world's own) they are written in:
/// p_d = p₀ + B p, R_d = B R Bᵀ R₀, and every rate turned by B.
#[derive(Debug, Clone, PartialEq)]
struct Origin {
    position: Vector3<f64>,
    rotation: Matrix3<f64>,
    axes: Option<Matrix3<f64>>,
}

impl Trajectory {
    /// `segments` must be non-empty with positive durations (the scenario loader checks).
    pub fn new(segments: Vec<Segment>) -> Self {
        assert!(
            !segments.is_empty(),
            "a trajectory needs at least one segment"
        );
        Self {
            segments,
            phase: 0.0,
            origin: None,
        }
    }

    /// The same trajectory measured from the pose (`position`, `rotation`) in the world frame:
    /// its positions are offsets from `position` and its rotations act on `rotation` from the
    /// left (about the world's axes), so velocities and accelerations are unchanged.
    pub fn from_origin(mut self, position: Vector3<f64>, rotation: Matrix3<f64>) -> Self {
        self.origin = Some(Origin {
            position,
            rotation,
            axes: None,
        });
        self
    }

    /// [`Trajectory::from_origin`] with the segments written in the axes `axes` (the arm's base
    /// frame turned in the world by `axes`): offsets, rotations and rates are turned with it.
    pub fn from_origin_in_axes(
        mut self,
        position: Vector3<f64>,
        rotation: Matrix3<f64>,
        axes: Matrix3<f64>,
    ) -> Self {
        self.origin = Some(Origin {
            position,
            rotation,
            axes: Some(axes),
        });
        self
    }

    /// The same trajectory started `phase` seconds into it (sampled at t + phase).
    pub fn with_phase(mut self, phase: f64) -> Self {
        self.phase = phase;
        self
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total duration of all segments, s.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.duration).sum()
    }

    /// Every discontinuity of position, velocity or acceleration (and of their rotational
    /// counterparts) at the joins before `until`, the end of the run: between segments, and into
    /// the hold at rest after the last segment when the run lasts longer. u_d jumps there, u̇_d
    /// is exact only piecewise, and so V jumps.
    pub fn jumps(&self, until: f64) -> Vec<Jump> {
        let mut out = Vec::new();
        let mut time = 0.0;
        for (i, segment) in self.segments.iter().enumerate() {
            time += segment.duration;
            let at = time - self.phase;
            if at <= 0.0 {
                continue;
            }
            if at >= until - 1e-12 {
                break;
            }
            let end = segment.sample(segment.duration);
            let next = match self.segments.get(i + 1) {
                Some(next) => next.sample(0.0),
                None => self.sample(time),
            };
            for ((quantity, tolerance), size) in CONTINUITY.iter().zip(differences(&end, &next)) {
                if size.is_nan() || size > *tolerance {
                    out.push(Jump {
                        time: at,
                        segment: i + 1,
                        quantity,
                        size,
                    });
                }
            }
        }
        out
    }

    /// The desired state at time `t`.
    pub fn sample(&self, t: f64) -> DesiredState {
        let local = self.sample_local(t);
        match &self.origin {
            None => local,
            Some(Origin {
                position,
                rotation,
                axes: None,
            }) => DesiredState {
                position: position + local.position,
                rotation: local.rotation * rotation,
                ..local
            },
            Some(Origin {
                position,
                rotation,
                axes: Some(b),
            }) => DesiredState {
                position: position + b * local.position,
                velocity: b * local.velocity,
                acceleration: b * local.acceleration,
                rotation: b * local.rotation * b.transpose() * rotation,
                angular_velocity: b * local.angular_velocity,
                angular_acceleration: b * local.angular_acceleration,
            },
        }
    }

    /// The desired state at `t` as the segments write it (before the origin).
    fn sample_local(&self, t: f64) -> DesiredState {
        let t = t + self.phase;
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

/// A discontinuity of the desired state in time: where one segment ends and the next begins, or
/// where the last one ends and the hold at rest begins.
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    pub time: f64,
    /// The segment that begins there (`segments().len()`: the hold after the last one).
    pub segment: usize,
    /// What jumps: "position", "velocity", "acceleration", "orientation", "angular velocity" or
    /// "angular acceleration", and by how much (m, m/s, m/s², rad, rad/s, rad/s²).
    pub quantity: &'static str,
    pub size: f64,
}

/// Largest difference of each quantity that still counts as continuous at a join: far above
/// rounding, far below anything a controller would notice.
const CONTINUITY: [(&str, f64); 6] = [
    ("position", 1e-9),
    ("velocity", 1e-8),
    ("acceleration", 1e-6),
    ("orientation", 1e-9),
    ("angular velocity", 1e-8),
    ("angular acceleration", 1e-6),
];

/// The size of each jump from `a` to `b`, in the order of [`CONTINUITY`].
fn differences(a: &DesiredState, b: &DesiredState) -> [f64; 6] {
    // The angle of R_aᵀR_b as atan2(sin, cos): acos of the trace alone loses half the digits
    // near zero.
    let turn = a.rotation.transpose() * b.rotation;
    let sin = 0.5
        * Vector3::new(
            turn[(2, 1)] - turn[(1, 2)],
            turn[(0, 2)] - turn[(2, 0)],
            turn[(1, 0)] - turn[(0, 1)],
        )
        .norm();
    let cos = 0.5 * (turn.trace() - 1.0);
    [
        (b.position - a.position).norm(),
        (b.velocity - a.velocity).norm(),
        (b.acceleration - a.acceleration).norm(),
        sin.atan2(cos),
        (b.angular_velocity - a.angular_velocity).norm(),
        (b.angular_acceleration - a.angular_acceleration).norm(),
    ]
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
