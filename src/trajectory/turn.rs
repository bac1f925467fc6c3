//! A task turned or mirrored in the axes it is written in: the variants the task pre-flight
//! offers when a task written from the start pose does not fit the arm (issue 32).
//!
//! An orthogonal T (a rotation, or a mirror when det T = −1) maps every point and direction of
//! a segment, p ↦ T p. A rotation R of the path is conjugated, R ↦ T R Tᵀ (a proper rotation
//! even when T mirrors), so its axis maps as the axial vector it is, k ↦ det(T) T k, and so do
//! ω_d and ω̇_d: the turned task samples as T p_d, T ṗ_d, T p̈_d, T R_d Tᵀ and det(T) T ω_d.

use nalgebra::{Matrix3, Unit};

use super::{OrientationMotion, PositionMotion, Segment, Trajectory};

impl PositionMotion {
    /// The same motion with its points and directions mapped by the orthogonal `t`.
    pub fn turned(&self, t: &Matrix3<f64>) -> Self {
        match self.clone() {
            Self::Hold { point } => Self::Hold { point: t * point },
            Self::Circle {
                center,
                radius,
                axis_a,
                axis_b,
                period,
                phase,
            } => Self::Circle {
                center: t * center,
                radius,
                axis_a: t * axis_a,
                axis_b: t * axis_b,
                period,
                phase,
            },
            Self::Lemniscate {
                center,
                amplitude,
                axis_a,
                axis_b,
                period,
                phase,
            } => Self::Lemniscate {
                center: t * center,
                amplitude,
                axis_a: t * axis_a,
                axis_b: t * axis_b,
                period,
                phase,
            },
            Self::MinimumJerk { from, to, duration } => Self::MinimumJerk {
                from: t * from,
                to: t * to,
                duration,
            },
        }
    }
}

impl OrientationMotion {
    /// The same motion conjugated by the orthogonal `t`: R ↦ T R Tᵀ, an axis k ↦ det(T) T k.
    pub fn turned(&self, t: &Matrix3<f64>) -> Self {
        let conjugate = |r: Matrix3<f64>| t * r * t.transpose();
        match self.clone() {
            Self::Hold { rotation } => Self::Hold {
                rotation: conjugate(rotation),
            },
            Self::Sinusoid {
                base,
                axis,
                amplitude,
                period,
                phase,
            } => Self::Sinusoid {
                base: conjugate(base),
                axis: Unit::new_normalize(t * axis.into_inner() * t.determinant().signum()),
                amplitude,
                period,
                phase,
            },
            Self::MinimumJerkSlerp { from, to, duration } => Self::MinimumJerkSlerp {
                from: conjugate(from),
                to: conjugate(to),
                duration,
            },
        }
    }
}

impl Segment {
    /// The segment with its position and orientation motions mapped by the orthogonal `t`.
    pub fn turned(&self, t: &Matrix3<f64>) -> Self {
        Self {
            duration: self.duration,
            position: self.position.turned(t),
            orientation: self.orientation.turned(t),
        }
    }
}

impl Trajectory {
    /// The task with every segment mapped by the orthogonal `t` in the axes it is written in
    /// (the base's; for a task anchored at the start, about the start pose), its phase and
    /// origin kept.
    pub fn turned(&self, t: &Matrix3<f64>) -> Self {
        Self {
            segments: self.segments.iter().map(|s| s.turned(t)).collect(),
            phase: self.phase,
            origin: self.origin.clone(),
        }
    }
}

/// The mirrors and turns of a task in its base's x–y plane (the eight symmetries of a square,
/// about the base's vertical axis), each also mirrored up–down: fifteen variants besides the
/// task itself, named as a user would say them.
pub fn variants() -> Vec<(String, Matrix3<f64>)> {
    let turns = [
        ("", Matrix3::identity()),
        (
            "turned 90° about the base's z axis",
            Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        ),
        (
            "turned 180° about the base's z axis",
            Matrix3::from_diagonal(&[-1.0, -1.0, 1.0].into()),
        ),
        (
            "turned −90° about the base's z axis",
            Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        ),
        (
            "mirrored in the base's y–z plane (x ↦ −x)",
            Matrix3::from_diagonal(&[-1.0, 1.0, 1.0].into()),
        ),
        (
            "mirrored in the base's x–z plane (y ↦ −y)",
            Matrix3::from_diagonal(&[1.0, -1.0, 1.0].into()),
        ),
        (
            "mirrored across the base's x = y plane (x ↔ y)",
            Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        ),
        (
            "mirrored across the base's x = −y plane (x ↔ −y)",
            Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        ),
    ];
    let flip = Matrix3::from_diagonal(&[1.0, 1.0, -1.0].into());
    let mut out = Vec::new();
    for (name, t) in turns {
        if !name.is_empty() {
            out.push((name.to_string(), t));
        }
        let flipped = if name.is_empty() {
            "mirrored up–down (z ↦ −z)".to_string()
        } else {
            format!("{name}, and mirrored up–down (z ↦ −z)")
        };
        out.push((flipped, flip * t));
    }
    out
}
