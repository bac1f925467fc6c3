//! `check-model`: does the controller's URDF describe the same arm as the MuJoCo plant?
//!
//! The plant's arm is the hinge chain from the world to its end-effector frame (a site or a body);
//! the URDF's is the chain to its tip, with the joints off it locked. Joints are paired by order
//! (names compared and reported), then axes, limits and the tip pose are compared over random
//! configurations within the limits (the plant's other joints at their reference positions, or
//! where a keyframe puts them). Inertias are compared for
//! information only: the controller adapts its parameters and never uses the plant's.

use std::fmt;
use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng, rngs::StdRng};

use super::truth::world_inertia;
use crate::mujoco::{
    Arm, Data, EndEffector, EndEffectorName, Model, MujocoError, ObjectKind, actuator_name,
};
use crate::robot::{Chain, RigidInertia};

/// Largest deviation (m or rad) that still counts as the same kinematics: 1 µm, 1 µrad. Published
/// models write their constants to about 7 significant digits (Menagerie's Panda hand quaternion
/// 0.9238795 is 35 nrad from −45°), so a tighter bound would reject faithful pairs; a real
/// mismatch (a link length or axis wrong) is orders of magnitude larger.
pub const KINEMATIC_TOLERANCE: f64 = 1e-6;

/// One joint pair, plant and controller.
#[derive(Debug, Clone)]
pub struct JointComparison {
    pub plant_name: String,
    pub urdf_name: String,
    /// Largest difference of the (lower, upper) limits, rad.
    pub limit_deviation: f64,
    /// Plant torque limit and URDF effort limit, when both exist.
    pub torque_limits: Option<(f64, f64)>,
    /// The plant actuator on this joint, if any.
    pub actuator: Option<String>,
}

/// Nominal (URDF) minus plant inertia of everything one joint moves and no later joint does
/// (welded bodies and, on the plant, fingers where they stand), in the world frame.
#[derive(Debug, Clone)]
pub struct InertiaComparison {
    pub link: String,
    pub plant_mass: f64,
    pub urdf_mass: f64,
    /// Distance between the two centres of mass, m.
    pub com_distance: f64,
    /// ‖I_urdf − I_plant‖_F about each body's own centre of mass, kg·m².
    pub inertia_difference: f64,
}

#[derive(Debug, Clone)]
pub struct ModelCheckReport {
    pub plant: String,
    pub urdf: String,
    /// The plant's end-effector frame, e.g. "site flange" or "body hand".
    pub end_effector: String,
    pub tip: String,
    pub samples: usize,
    pub joints: Vec<JointComparison>,
    /// Largest angle between paired world-frame joint axes, rad.
    pub axis_deviation: f64,
    /// Largest distance of a plant joint anchor from the URDF joint's axis line, m.
    pub anchor_deviation: f64,
    /// Largest tip position deviation, m.
    pub position_deviation: f64,
    /// Largest tip orientation deviation (angle of R_plantᵀ R_urdf), rad.
    pub orientation_deviation: f64,
    pub inertias: Vec<InertiaComparison>,
}

impl ModelCheckReport {
    /// Whether the two descriptions have the same kinematics and limits.
    pub fn passes(&self) -> bool {
        self.failures().is_empty()
    }

    /// What differs beyond [`KINEMATIC_TOLERANCE`].
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut check = |what: &str, value: f64| {
            if value.is_nan() || value > KINEMATIC_TOLERANCE {
                out.push(format!("{what} deviates by {value:.3e}"));
            }
        };
        check("tip position (m)", self.position_deviation);
        check("tip orientation (rad)", self.orientation_deviation);
        check("joint axis direction (rad)", self.axis_deviation);
        check("joint axis location (m)", self.anchor_deviation);
        for j in &self.joints {
            check(
                &format!("joint {} limits (rad)", j.plant_name),
                j.limit_deviation,
            );
        }
        out
    }
}

/// Compares `model` (with its end-effector frame `end_effector`) against `chain` on `samples`
/// random configurations.
pub fn check_model(
    model: Arc<Model>,
    end_effector: &EndEffectorName,
    keyframe: Option<&str>,
    chain: &Chain,
    samples: usize,
    seed: u64,
) -> Result<ModelCheckReport, MujocoError> {
    let n = chain.dof();
    let invalid = |m: String| MujocoError::InvalidArgument(m);
    let arm = EndEffector::resolve(&model, end_effector)
        .and_then(|ee| Arm::of(&model, ee))
        .map_err(|why| invalid(format!("{}: {why}", model.source_name())))?;
    let frame = arm.end_effector;
    if arm.dof() != n {
        return Err(invalid(format!(
            "{} has {} arm joints from the world to its {}, {} has {n}: they cannot describe the \
             same arm",
            model.source_name(),
            arm.dof(),
            frame.describe(&model),
            chain.source()
        )));
    }

    let joints = compare_joints(&model, &arm, chain);
    let mut data = Data::new(model.clone())?;
    if let Some(name) = keyframe {
        let key = model
            .id(ObjectKind::Key, name)
            .ok_or_else(|| invalid(format!("{} has no keyframe {name:?}", model.source_name())))?;
        data.reset_to_keyframe(key)?;
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut position, mut orientation, mut axis_angle, mut anchor_distance) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..samples {
        let q: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = (
                    j.lower.max(-std::f64::consts::PI),
                    j.upper.min(std::f64::consts::PI),
                );
                rng.random_range(lo..hi)
            })
            .collect();
        arm.write_positions(data.qpos_mut(), &q);
        data.kinematics()?;
        let kin = chain.kinematics(&q);
        let (p, r) = data.frame_pose(&frame)?;
        let (p, r) = (Vector3::from(p), Matrix3::from_row_slice(&r));
        position = position.max((p - kin.tip_position).norm());
        orientation = orientation.max(rotation_angle(&(r.transpose() * kin.tip_rotation)));
        for j in 0..n {
            let (anchor, axis) = data.joint_axis(arm.joints[j])?;
            let (anchor, axis) = (Vector3::from(anchor), Vector3::from(axis));
            let ours = kin.axes[j];
            axis_angle = axis_angle.max(axis.cross(&ours).norm().atan2(axis.dot(&ours)));
            anchor_distance = anchor_distance.max((anchor - kin.origins[j]).cross(&ours).norm());
        }
    }
    let inertias = compare_inertias(&mut data, &arm, chain)?;
    Ok(ModelCheckReport {
        plant: model.source_name().to_string(),
        urdf: chain.source().to_string(),
        end_effector: frame.describe(&model),
        tip: chain.tip_link().to_string(),
        samples,
        joints,
        axis_deviation: axis_angle,
        anchor_deviation: anchor_distance,
        position_deviation: position,
        orientation_deviation: orientation,
        inertias,
    })
}

/// The joint-torque limit an arm joint's actuator imposes, as far as the model says: its force
/// range (times its gear), else a motor's control range times its gear.
fn actuator_torque_limit(model: &Model, joint: usize) -> Option<(usize, f64)> {
    let a = (0..model.nu()).find(|&a| model.actuator_trnid()[2 * a] == joint as i32)?;
    let gear = model.actuator_gear()[6 * a].abs();
    if model.actuator_forcelimited()[a] != 0 {
        Some((a, model.actuator_forcerange()[2 * a + 1] * gear))
    } else if model.actuator_ctrllimited()[a] != 0 {
        Some((a, model.actuator_ctrlrange()[2 * a + 1] * gear))
    } else {
        None
    }
}

fn compare_joints(model: &Model, arm: &Arm, chain: &Chain) -> Vec<JointComparison> {
    chain
        .joints()
        .iter()
        .zip(&arm.joints)
        .map(|(urdf, &j)| {
            let (lo, hi) = if model.jnt_limited()[j] != 0 {
                (model.jnt_range()[2 * j], model.jnt_range()[2 * j + 1])
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            let gap = |a: f64, b: f64| if a == b { 0.0 } else { (a - b).abs() };
            JointComparison {
                plant_name: model.name(ObjectKind::Joint, j),
                urdf_name: urdf.name.clone(),
                limit_deviation: gap(lo, urdf.lower).max(gap(hi, urdf.upper)),
                torque_limits: actuator_torque_limit(model, j)
                    .map(|(_, limit)| (limit, urdf.effort_limit)),
                actuator: actuator_torque_limit(model, j).map(|(a, _)| actuator_name(model, a)),
            }
        })
        .collect()
}

/// Inertias compared at θ = 0 (the plant's other joints where the keyframe, if any, put them), in the
/// world frame, so that the two descriptions may use different link frames.
fn compare_inertias(
    data: &mut Data,
    arm: &Arm,
    chain: &Chain,
) -> Result<Vec<InertiaComparison>, MujocoError> {
    let model = data.model().clone();
    let q = vec![0.0; chain.dof()];
    arm.write_positions(data.qpos_mut(), &q);
    data.kinematics()?;
    let kin = chain.kinematics(&q);
    let mut plant = vec![RigidInertia::zero(); chain.dof()];
    for body in 1..model.nbody() {
        let Some(j) = arm.joint_moving(&model, body) else {
            continue;
        };
        plant[j] = plant[j].combine(&world_inertia(data, body)?);
    }
    Ok(chain
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let nominal = chain.link_inertia(j);
            let r = kin.rotations[j];
            let urdf_com = kin.origins[j] + r * nominal.com;
            let urdf_inertia = r * nominal.inertia_com * r.transpose();
            InertiaComparison {
                link: joint.link.clone(),
                plant_mass: plant[j].mass,
                urdf_mass: nominal.mass,
                com_distance: (urdf_com - plant[j].com).norm(),
                inertia_difference: (urdf_inertia - plant[j].inertia_com).norm(),
            }
        })
        .collect())
}

/// The rotation angle of a rotation matrix, accurate near 0 and π.
fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let skew = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    (0.5 * skew.norm()).atan2(0.5 * (r.trace() - 1.0))
}

impl fmt::Display for ModelCheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "plant  {} ({})", self.plant, self.end_effector)?;
        writeln!(f, "urdf   {} (tip {})", self.urdf, self.tip)?;
        writeln!(f, "\njoints (paired by order)")?;
        writeln!(
            f,
            "  {:<14} {:<14} {:>12} {:>18}  {:<12}",
            "plant", "urdf", "limits Δ", "torque / effort", "actuator"
        )?;
        for j in &self.joints {
            let torque = j
                .torque_limits
                .map_or_else(|| "-".into(), |(p, u)| format!("{p:.1} / {u:.1}"));
            let mark = if j.plant_name == j.urdf_name {
                ""
            } else {
                "  (names differ)"
            };
            writeln!(
                f,
                "  {:<14} {:<14} {:>12.3e} {:>18}  {:<12}{mark}",
                j.plant_name,
                j.urdf_name,
                j.limit_deviation,
                torque,
                j.actuator.as_deref().unwrap_or("-")
            )?;
        }
        writeln!(
            f,
            "\nover {} random configurations within the limits:",
            self.samples
        )?;
        writeln!(
            f,
            "  max tip position deviation     {:.3e} m",
            self.position_deviation
        )?;
        writeln!(
            f,
            "  max tip orientation deviation  {:.3e} rad",
            self.orientation_deviation
        )?;
        writeln!(
            f,
            "  max joint axis angle           {:.3e} rad",
            self.axis_deviation
        )?;
        writeln!(
            f,
            "  max joint anchor offset        {:.3e} m",
            self.anchor_deviation
        )?;
        writeln!(
            f,
            "\nnominal (URDF) vs plant inertia, for information (the controller adapts its own):"
        )?;
        writeln!(
            f,
            "  {:<12} {:>10} {:>10} {:>12} {:>14}",
            "link", "plant kg", "urdf kg", "com Δ (m)", "‖ΔI_c‖ kg·m²"
        )?;
        for i in &self.inertias {
            writeln!(
                f,
                "  {:<12} {:>10.4} {:>10.4} {:>12.3e} {:>14.3e}",
                i.link, i.plant_mass, i.urdf_mass, i.com_distance, i.inertia_difference
            )?;
        }
        let failures = self.failures();
        if failures.is_empty() {
            writeln!(
                f,
                "\nverdict: same kinematics and limits (tolerance {KINEMATIC_TOLERANCE:e})"
            )
        } else {
            writeln!(f, "\nverdict: MISMATCH")?;
            for failure in failures {
                writeln!(f, "  - {failure}")?;
            }
            Ok(())
        }
    }
}
