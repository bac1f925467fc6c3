//! Position parts of a trajectory segment.

use std::f64::consts::TAU;

use nalgebra::Vector3;

use super::minimum_jerk;

/// How the desired position moves during a segment (time `t` is local to the segment).
#[derive(Debug, Clone, PartialEq)]
pub enum PositionMotion {
    /// Stay at a point.
    Hold { point: Vector3<f64> },
    /// p = c + r(cos φ a + sin φ b), φ = φ₀ + 2πt/T, with a, b orthonormal spanning the plane.
    Circle {
        center: Vector3<f64>,
        radius: f64,
        /// Unit vector from the centre towards the point at φ = 0.
        axis_a: Vector3<f64>,
        /// Unit vector in the plane, perpendicular to `axis_a` (direction of travel at φ = 0).
        axis_b: Vector3<f64>,
        period: f64,
        phase: f64,
    },
    /// Gerono's lemniscate (a figure-eight): p = c + A(sin φ a + sin φ cos φ b), φ = φ₀ + 2πt/T.
    Lemniscate {
        center: Vector3<f64>,
        amplitude: f64,
        axis_a: Vector3<f64>,
        axis_b: Vector3<f64>,
        period: f64,
        phase: f64,
    },
    /// A minimum-jerk straight line from `from` to `to` over `duration`.
    MinimumJerk {
        from: Vector3<f64>,
        to: Vector3<f64>,
        duration: f64,
    },
}

impl PositionMotion {
    /// (p, ṗ, p̈) at local time `t`.
    pub fn sample(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        match *self {
            Self::Hold { point } => (point, Vector3::zeros(), Vector3::zeros()),
            Self::Circle {
                center,
                radius,
                axis_a,
                axis_b,
                period,
                phase,
            } => {
                let w = TAU / period;
                let (s, c) = (phase + w * t).sin_cos();
                (
                    center + (axis_a * c + axis_b * s) * radius,
                    (axis_b * c - axis_a * s) * (radius * w),
                    (axis_a * c + axis_b * s) * (-radius * w * w),
                )
            }
            Self::Lemniscate {
                center,
                amplitude,
                axis_a,
                axis_b,
                period,
                phase,
            } => {
                let w = TAU / period;
                let phi = phase + w * t;
                let (s, c) = phi.sin_cos();
                let (s2, c2) = (2.0 * phi).sin_cos();
                // sin φ cos φ = ½ sin 2φ.
                (
                    center + (axis_a * s + axis_b * (0.5 * s2)) * amplitude,
                    (axis_a * c + axis_b * c2) * (amplitude * w),
                    (axis_a * (-s) + axis_b * (-2.0 * s2)) * (amplitude * w * w),
                )
            }
            Self::MinimumJerk { from, to, duration } => {
                let (s, ds, dds) = minimum_jerk(t, duration);
                let d = to - from;
                (from + d * s, d * ds, d * dds)
            }
        }
    }
}
