//! A trajectory written back as the `[[trajectory]]` tables that load it: the lines the task
//! pre-flight offers to paste (issue 32). Loading the text gives the same task (tested).

use std::fmt::Write;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::TrajectoryOrigin;
use crate::trajectory::{OrientationMotion, PositionMotion, Segment, Trajectory};

/// `[[trajectory]]` tables for every segment of `trajectory`, with `origin` in each.
pub fn trajectory_toml(trajectory: &Trajectory, origin: TrajectoryOrigin) -> String {
    let mut out = String::new();
    for segment in trajectory.segments() {
        out.push_str("[[trajectory]]\n");
        if origin == TrajectoryOrigin::Start {
            out.push_str("origin = \"start\"\n");
        }
        let _ = writeln!(out, "duration = {}", number(segment.duration));
        let _ = writeln!(out, "position = {}", position(segment));
        let _ = writeln!(out, "orientation = {}", orientation(segment));
    }
    out
}

/// A float as TOML reads it back, always with a point or exponent: twelve significant digits
/// (a degree converted back from radians reads 15.0, not 14.999999999999998), and a residue of
/// a turn below 1e-12 written as 0.
fn number(x: f64) -> String {
    let x = if x.abs() < 1e-12 { 0.0 } else { x };
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    format!("{rounded:?}")
}

fn vector(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", number(v.x), number(v.y), number(v.z))
}

fn rotation(r: &Matrix3<f64>) -> String {
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(*r).euler_angles();
    let rpy = Vector3::new(roll, pitch, yaw).map(f64::to_degrees);
    format!("{{ rpy_deg = {} }}", vector(&rpy))
}

fn position(segment: &Segment) -> String {
    match &segment.position {
        PositionMotion::Hold { point } => {
            format!("{{ type = \"hold\", point = {} }}", vector(point))
        }
        PositionMotion::Circle {
            center,
            radius,
            axis_a,
            axis_b,
            period,
            phase,
        } => format!(
            "{{ type = \"circle\", center = {}, radius = {}, axis_a = {}, axis_b = {}, period = {}, \
             phase_deg = {} }}",
            vector(center),
            number(*radius),
            vector(axis_a),
            vector(axis_b),
            number(*period),
            number(phase.to_degrees())
        ),
        PositionMotion::Lemniscate {
            center,
            amplitude,
            axis_a,
            axis_b,
            period,
            phase,
        } => format!(
            "{{ type = \"lemniscate\", center = {}, amplitude = {}, axis_a = {}, axis_b = {}, \
             period = {}, phase_deg = {} }}",
            vector(center),
            number(*amplitude),
            vector(axis_a),
            vector(axis_b),
            number(*period),
            number(phase.to_degrees())
        ),
        PositionMotion::MinimumJerk { from, to, .. } => format!(
            "{{ type = \"minimum-jerk\", from = {}, to = {} }}",
            vector(from),
            vector(to)
        ),
    }
}

fn orientation(segment: &Segment) -> String {
    match &segment.orientation {
        OrientationMotion::Hold { rotation: r } => {
            format!("{{ type = \"hold\", rotation = {} }}", rotation(r))
        }
        OrientationMotion::Sinusoid {
            base,
            axis,
            amplitude,
            period,
            phase,
        } => format!(
            "{{ type = \"sinusoid\", base = {}, axis = {}, amplitude_deg = {}, period = {}, \
             phase_deg = {} }}",
            rotation(base),
            vector(axis),
            number(amplitude.to_degrees()),
            number(*period),
            number(phase.to_degrees())
        ),
        OrientationMotion::MinimumJerkSlerp { from, to, .. } => format!(
            "{{ type = \"minimum-jerk-slerp\", from = {}, to = {} }}",
            rotation(from),
            rotation(to)
        ),
    }
}
