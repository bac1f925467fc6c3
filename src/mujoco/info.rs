//! A readable summary of any MJCF model (`mjharness info`).

use std::fmt;

use super::ffi;
use super::model::{Model, ObjectKind};

/// What `mjharness info` prints: joints, bodies, actuators and integration settings.
pub struct ModelSummary {
    pub source_name: String,
    pub timestep: f64,
    pub integrator: String,
    pub joints: Vec<JointSummary>,
    pub bodies: Vec<BodySummary>,
    pub actuators: Vec<ActuatorSummary>,
    /// Names of the keyframes (`[initial] keyframe` starts from one).
    pub keyframes: Vec<String>,
}

pub struct JointSummary {
    pub name: String,
    pub kind: &'static str,
    pub axis: [f64; 3],
    /// (min, max) when limited.
    pub range: Option<(f64, f64)>,
    pub armature: f64,
    pub damping: f64,
    pub frictionloss: f64,
    /// The limit on the total actuator force on the joint (`actuatorfrcrange`, 4.x), when set.
    pub actuator_force_range: Option<(f64, f64)>,
}

pub struct BodySummary {
    pub name: String,
    pub mass: f64,
}

pub struct ActuatorSummary {
    pub name: String,
    /// What it drives: a joint's name, or "tendon NAME".
    pub target: Option<String>,
    /// "motor" (a torque motor the plant accepts as is), "servo" (gain or bias depends on the
    /// state) or "dynamics" (activation dynamics): the last two need `actuators = "torque"` on an
    /// arm joint.
    pub kind: &'static str,
    pub gear: f64,
    pub ctrl_range: Option<(f64, f64)>,
    pub force_range: Option<(f64, f64)>,
}

impl ModelSummary {
    pub fn of(model: &Model) -> Self {
        let pair = |v: &[f64], i: usize| (v[2 * i], v[2 * i + 1]);
        let joints = (0..model.njnt())
            .map(|j| {
                let dof = model.jnt_dofadr()[j] as usize;
                JointSummary {
                    name: model.name(ObjectKind::Joint, j),
                    kind: joint_kind(model.jnt_type()[j]),
                    axis: [0, 1, 2].map(|k| model.jnt_axis()[3 * j + k]),
                    range: (model.jnt_limited(j)).then(|| pair(model.jnt_range(), j)),
                    armature: model.dof_armature()[dof],
                    damping: model.dof_damping()[dof],
                    frictionloss: model.dof_frictionloss()[dof],
                    actuator_force_range: model
                        .jnt_actuator_force_range(j)
                        .map(|[lo, hi]| (lo, hi)),
                }
            })
            .collect();
        let bodies = (1..model.nbody())
            .map(|b| BodySummary {
                name: model.name(ObjectKind::Body, b),
                mass: model.body_mass()[b],
            })
            .collect();
        let actuators = (0..model.nactuator())
            .map(|a| {
                let id = usize::try_from(model.actuator_trnid()[2 * a]).ok();
                let trntype = model.actuator_trntype()[a];
                let target = if trntype == ffi::mjtTrn::mjTRN_JOINT as i32
                    || trntype == ffi::mjtTrn::mjTRN_JOINTINPARENT as i32
                {
                    id.map(|j| model.name(ObjectKind::Joint, j))
                } else if trntype == ffi::mjtTrn::mjTRN_TENDON as i32 {
                    id.map(|t| format!("tendon {}", model.name(ObjectKind::Tendon, t)))
                } else {
                    None
                };
                let kind = if model.actuator_dyntype()[a] != ffi::mjtDyn::mjDYN_NONE as i32 {
                    "dynamics"
                } else if model.actuator_gaintype()[a] != ffi::mjtGain::mjGAIN_FIXED as i32
                    || model.actuator_biastype()[a] != ffi::mjtBias::mjBIAS_NONE as i32
                {
                    "servo"
                } else {
                    "motor"
                };
                ActuatorSummary {
                    name: model.name(ObjectKind::Actuator, a),
                    target,
                    kind,
                    gear: model.actuator_gear(a)[0],
                    ctrl_range: model
                        .actuator_ctrl_range(a)
                        .filter(|_| model.actuator_ctrllimited(a))
                        .map(|[lo, hi]| (lo, hi)),
                    force_range: (model.actuator_forcelimited(a))
                        .then(|| pair(model.actuator_forcerange(), a)),
                }
            })
            .collect();
        Self {
            source_name: model.source_name().to_string(),
            timestep: model.timestep(),
            integrator: model
                .integrator()
                .map_or_else(|| "unknown".into(), |i| i.name().to_string()),
            joints,
            bodies,
            actuators,
            keyframes: (0..model.nkey())
                .map(|k| model.name(ObjectKind::Key, k))
                .collect(),
        }
    }

    /// Sum of all body masses except the world, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
}

pub(crate) fn joint_kind(raw: i32) -> &'static str {
    match raw {
        x if x == ffi::mjtJoint::mjJNT_FREE as i32 => "free",
        x if x == ffi::mjtJoint::mjJNT_BALL as i32 => "ball",
        x if x == ffi::mjtJoint::mjJNT_SLIDE as i32 => "slide",
        _ => "hinge",
    }
}

fn range_text(range: Option<(f64, f64)>) -> String {
    range.map_or_else(
        || "unlimited".into(),
        |(lo, hi)| format!("[{lo:.4}, {hi:.4}]"),
    )
}

impl fmt::Display for ModelSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "model      {}", self.source_name)?;
        writeln!(f, "engine     {}", super::engine())?;
        writeln!(
            f,
            "timestep   {} s, integrator {}",
            self.timestep, self.integrator
        )?;
        // Name columns as wide as the longest name (published models have long ones).
        let width = |names: &mut dyn Iterator<Item = usize>| names.max().unwrap_or(0).max(12);
        let jw = width(&mut self.joints.iter().map(|j| j.name.chars().count()));
        let bw = width(&mut self.bodies.iter().map(|b| b.name.chars().count()));
        let aw = width(&mut self.actuators.iter().map(|a| a.name.chars().count()));
        let tw = width(
            &mut self
                .actuators
                .iter()
                .map(|a| a.target.as_deref().map_or(1, |t| t.chars().count())),
        );
        writeln!(f, "\njoints ({})", self.joints.len())?;
        writeln!(
            f,
            "  {:<jw$} {:<6} {:<22} {:<20} {:>8} {:>8} {:>8}  {:<20}",
            "name",
            "type",
            "axis",
            "range (rad or m)",
            "armature",
            "damping",
            "friction",
            "actuator force range"
        )?;
        for j in &self.joints {
            let axis = format!("({:.3}, {:.3}, {:.3})", j.axis[0], j.axis[1], j.axis[2]);
            writeln!(
                f,
                "  {:<jw$} {:<6} {:<22} {:<20} {:>8.4} {:>8.4} {:>8.4}  {:<20}",
                j.name,
                j.kind,
                axis,
                range_text(j.range),
                j.armature,
                j.damping,
                j.frictionloss,
                range_text(j.actuator_force_range)
            )?;
        }
        writeln!(
            f,
            "\nbodies ({}), total mass {:.6} kg",
            self.bodies.len(),
            self.total_mass()
        )?;
        for b in &self.bodies {
            writeln!(f, "  {:<bw$} {:>10.6} kg", b.name, b.mass)?;
        }
        writeln!(f, "\nactuators ({})", self.actuators.len())?;
        writeln!(
            f,
            "  {:<aw$} {:<tw$} {:<8} {:>6} {:<20} {:<20}",
            "name", "drives", "kind", "gear", "ctrl range", "force range"
        )?;
        for a in &self.actuators {
            writeln!(
                f,
                "  {:<aw$} {:<tw$} {:<8} {:>6.2} {:<20} {:<20}",
                a.name,
                a.target.as_deref().unwrap_or("none"),
                a.kind,
                a.gear,
                range_text(a.ctrl_range),
                range_text(a.force_range)
            )?;
        }
        if !self.keyframes.is_empty() {
            let names: Vec<&str> = self
                .keyframes
                .iter()
                .map(|k| {
                    if k.is_empty() {
                        "(unnamed)"
                    } else {
                        k.as_str()
                    }
                })
                .collect();
            writeln!(
                f,
                "
keyframes ({}): {}",
                names.len(),
                names.join(", ")
            )?;
        }
        Ok(())
    }
}
