//! Orientation parts of a trajectory segment.

use std::f64::consts::TAU;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::minimum_jerk;

/// How the desired orientation moves during a segment (time `t` is local to the segment).
#[derive(Debug, Clone, PartialEq)]
pub enum OrientationMotion {
    /// Keep one orientation.
    Hold { rotation: Matrix3<f64> },
    /// R_d = Rot(k, A sin(φ₀ + 2πt/T)) R₀ with k a unit axis of the base frame.
    Sinusoid {
        base: Matrix3<f64>,
        axis: Unit<Vector3<f64>>,
        amplitude: f64,
        period: f64,
        phase: f64,
    },
    /// Minimum-jerk SLERP from `from` to `to`: R_d = R₀ Rot(k, s(t)Θ), k and Θ the axis (in the
    /// frame of R₀) and angle of R₀ᵀR₁.
    MinimumJerkSlerp {
        from: Matrix3<f64>,
        to: Matrix3<f64>,
        duration: f64,
    },
}

impl OrientationMotion {
    /// (R_d, ω_d, ω̇_d) at local time `t`, ω in the base frame.
    pub fn sample(&self, t: f64) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
        match *self {
            Self::Hold { rotation } => (rotation, Vector3::zeros(), Vector3::zeros()),
            Self::Sinusoid {
                base,
                axis,
                amplitude,
                period,
                phase,
            } => {
                let w = TAU / period;
                let (s, c) = (phase + w * t).sin_cos();
                let angle = amplitude * s;
                // A rotation about a fixed base-frame axis: ω = k·anglė.
                let rotation = Rotation3::from_axis_angle(&axis, angle).matrix() * base;
                (
                    rotation,
                    axis.into_inner() * (amplitude * w * c),
                    axis.into_inner() * (-amplitude * w * w * s),
                )
            }
            Self::MinimumJerkSlerp { from, to, duration } => {
                let relative = Rotation3::from_matrix_unchecked(from.transpose() * to);
                let Some((axis, angle)) = relative.axis_angle() else {
                    return (from, Vector3::zeros(), Vector3::zeros());
                };
                let (s, ds, dds) = minimum_jerk(t, duration);
                let rotation = from * Rotation3::from_axis_angle(&axis, s * angle).matrix();
                // The axis is fixed in the frame of R₀, so in the base frame it is R₀k.
                let k = from * axis.into_inner();
                (rotation, k * (angle * ds), k * (angle * dds))
            }
        }
    }
}
