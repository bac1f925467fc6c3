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

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng, rngs::StdRng};

use crate::mujoco::world_inertia;
use crate::mujoco::{
    Arm, Data, EndEffector, EndEffectorName, Model, MujocoError, ObjectKind, actuator_name,
};
use crate::robot::{Chain, RigidInertia};

/// Largest deviation (m or rad) that still counts as the same kinematics: 1 µm, 1 µrad. Published
/// models write their constants to about 7 significant digits (Menagerie's Panda hand quaternion
/// 0.9238795 is 35 nrad from −45°), so a tighter bound would reject faithful pairs; a real
/// mismatch (a link length or axis wrong) is orders of magnitude larger.
pub const KINEMATIC_TOLERANCE: f64 = 1e-6;

/// Deviations above [`KINEMATIC_TOLERANCE`] and up to this (m, rad) are reported as rounding:
/// published files write rotations to 5 digits (1.5708 is 3.7 µrad from π/2) and limits to 6, so
/// a faithful pair can differ by some 1e-5; a different arm differs by millimetres.
pub const ROUNDING_TOLERANCE: f64 = 1e-4;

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
    /// Where the largest deviation was found.
    pub worst: String,
    /// Deviations up to this (m, rad) are the rounding of published constants, not another arm
    /// (`--tolerance`; default [`ROUNDING_TOLERANCE`]).
    pub tolerance: f64,
    /// The constant transform of the URDF's root in the plant's world that best explains a
    /// mismatch, with what it leaves (see [`BaseFit::explains`]).
    pub base_fit: Option<BaseFit>,
    pub inertias: Vec<InertiaComparison>,
}

/// The URDF's root placed in the plant's world: `[controller] base`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseFit {
    pub translation: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    /// The largest deviations that remain with the base in place, m and rad.
    pub residual_position: f64,
    pub residual_orientation: f64,
}

impl BaseFit {
    /// Whether, with the base in place, every deviation is within `tolerance` (m, rad): then the
    /// two files describe one arm mounted differently.
    pub fn explains(&self, tolerance: f64) -> bool {
        self.residual_position <= tolerance && self.residual_orientation <= tolerance
    }

    /// The scenario key to paste: `[controller] base = { xyz = [..], rpy = [..] }` (URDF's
    /// roll-pitch-yaw about fixed x, y, z).
    pub fn scenario_key(&self) -> String {
        let (r, p, y) = Rotation3::from_matrix_unchecked(self.rotation).euler_angles();
        let t = self.translation;
        let num = |x: f64| {
            let x = if x.abs() < 1e-12 { 0.0 } else { x };
            format!("{x:.9}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        };
        format!(
            "base = {{ xyz = [{}, {}, {}], rpy = [{}, {}, {}] }}",
            num(t.x),
            num(t.y),
            num(t.z),
            num(r),
            num(p),
            num(y)
        )
    }
}

/// The largest kinematic deviations between the plant's arm and the URDF chain over some
/// configurations, and where each was largest.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmDeviation {
    /// Tip position, m.
    pub position: f64,
    /// Tip orientation, rad.
    pub orientation: f64,
    /// Joint axis direction, rad.
    pub axis: f64,
    /// Joint axis location (distance of the plant's anchor from the URDF's axis line), m.
    pub anchor: f64,
    /// Where each of the four was largest, e.g. "tip at configuration 0", "joint joint4 at
    /// configuration 3", in the order above.
    pub places: [String; 4],
}

impl ArmDeviation {
    /// Whether a position deviation exceeds `position` (m) or an angle `orientation` (rad).
    pub fn exceeds(&self, position: f64, orientation: f64) -> bool {
        let over = |value: f64, limit: f64| value.is_nan() || value > limit;
        over(self.position, position)
            || over(self.anchor, position)
            || over(self.orientation, orientation)
            || over(self.axis, orientation)
    }

    /// "tip position deviates by 1.070e-1 m (tip at configuration 0)": the largest against the
    /// limits given.
    pub fn describe(&self, position: f64, orientation: f64) -> String {
        let candidates = [
            (
                "tip position",
                self.position,
                position,
                "m",
                &self.places[0],
            ),
            (
                "tip orientation",
                self.orientation,
                orientation,
                "rad",
                &self.places[1],
            ),
            (
                "joint axis direction",
                self.axis,
                orientation,
                "rad",
                &self.places[2],
            ),
            (
                "joint axis location",
                self.anchor,
                position,
                "m",
                &self.places[3],
            ),
        ];
        let (what, value, _, unit, place) = candidates
            .into_iter()
            .max_by(|a, b| (a.1 / a.2).total_cmp(&(b.1 / b.2)))
            .unwrap_or(candidates[0]);
        format!("{what} deviates by {value:.3e} {unit} ({place})")
    }

    /// Where the deviation largest against `tolerance` lies.
    pub fn worst(&self, tolerance: f64) -> String {
        self.describe(tolerance, tolerance)
    }
}

/// `samples` configurations drawn uniformly within the chain's limits: a limited joint within
/// its range (wherever it lies, beyond ±π too), a joint limited on one side over the full turn
/// from that limit, an unlimited one over [−π, π).
pub fn random_configurations(chain: &Chain, samples: usize, seed: u64) -> Vec<Vec<f64>> {
    use std::f64::consts::{PI, TAU};
    let mut rng = StdRng::seed_from_u64(seed);
    let ranges: Vec<(f64, f64)> = chain
        .joints()
        .iter()
        .map(|j| match (j.lower.is_finite(), j.upper.is_finite()) {
            (true, true) => (j.lower, j.upper),
            (true, false) => (j.lower, j.lower + TAU),
            (false, true) => (j.upper - TAU, j.upper),
            (false, false) => (-PI, PI),
        })
        .collect();
    (0..samples)
        .map(|_| {
            ranges
                .iter()
                .map(|&(lo, hi)| {
                    if lo < hi {
                        rng.random_range(lo..hi)
                    } else {
                        lo
                    }
                })
                .collect()
        })
        .collect()
}

/// Compares the plant's arm (in `data`, its other joints where they are) with `chain` at each of
/// `configurations`: the tip pose, and each joint's world axis and anchor. Moves the arm: callers
/// restore their state.
pub fn arm_deviation(
    data: &mut Data,
    arm: &Arm,
    chain: &Chain,
    configurations: &[Vec<f64>],
) -> Result<ArmDeviation, MujocoError> {
    let mut out = ArmDeviation {
        position: 0.0,
        orientation: 0.0,
        axis: 0.0,
        anchor: 0.0,
        places: Default::default(),
    };
    // A NaN deviation (a degenerate frame) is kept: it exceeds every limit.
    let note = |value: f64, best: &mut f64, place: &mut String, what: &dyn Fn() -> String| {
        if value > *best || value.is_nan() {
            *best = value;
            *place = what();
        }
    };
    for (k, q) in configurations.iter().enumerate() {
        arm.write_positions(data.qpos_mut(), q);
        data.kinematics()?;
        let kin = chain.kinematics(q);
        let (p, r) = data.frame_pose(&arm.end_effector)?;
        let (p, r) = (Vector3::from(p), Matrix3::from_row_slice(&r));
        let tip = || format!("tip at configuration {k}");
        let [at_position, at_orientation, at_axis, at_anchor] = &mut out.places;
        note(
            (p - kin.tip_position).norm(),
            &mut out.position,
            at_position,
            &tip,
        );
        note(
            rotation_angle(&(r.transpose() * kin.tip_rotation)),
            &mut out.orientation,
            at_orientation,
            &tip,
        );
        for j in 0..chain.dof() {
            let (anchor, axis) = data.joint_axis(arm.joints[j])?;
            let (anchor, axis) = (Vector3::from(anchor), Vector3::from(axis));
            let ours = kin.axes[j];
            let joint = || {
                format!(
                    "joint {} (#{}) at configuration {k}",
                    chain.joints()[j].name,
                    j + 1
                )
            };
            note(
                axis.cross(&ours).norm().atan2(axis.dot(&ours)),
                &mut out.axis,
                at_axis,
                &joint,
            );
            note(
                (anchor - kin.origins[j]).cross(&ours).norm(),
                &mut out.anchor,
                at_anchor,
                &joint,
            );
        }
    }
    Ok(out)
}

/// The constant placement B of the URDF's root in the plant's world that best explains the
/// deviations: B = T_plant(q₀) T_urdf(q₀)⁻¹ from the tip poses at the first configuration,
/// checked on all of them with the axes, with the deviations that remain (`None` without a
/// configuration). `BaseFit::explains` says whether they are within the rounding tolerance.
pub fn fit_base(
    data: &mut Data,
    arm: &Arm,
    chain: &Chain,
    configurations: &[Vec<f64>],
) -> Result<Option<BaseFit>, MujocoError> {
    let Some(q0) = configurations.first() else {
        return Ok(None);
    };
    arm.write_positions(data.qpos_mut(), q0);
    data.kinematics()?;
    let (p, r) = data.frame_pose(&arm.end_effector)?;
    let (p, r) = (Vector3::from(p), Matrix3::from_row_slice(&r));
    let kin = chain.kinematics(q0);
    let rotation = nearest_rotation(&(r * kin.tip_rotation.transpose()));
    let translation = p - rotation * kin.tip_position;
    let mut placed = chain.clone();
    placed.place_base(&rotation, &translation);
    let residual = arm_deviation(data, arm, &placed, configurations)?;
    Ok(Some(BaseFit {
        translation,
        rotation,
        residual_position: residual.position.max(residual.anchor),
        residual_orientation: residual.orientation.max(residual.axis),
    }))
}

/// The rotation nearest to `m` (the orthogonal polar factor U Vᵀ of its SVD, with the sign that
/// makes it proper). Unlike nalgebra's iterative `Rotation3::from_matrix`, which starts from the
/// identity and can stall at a half turn, it finds any rotation, a half turn included.
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let sign = (u * v_t).determinant().signum();
            u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, sign)) * v_t
        }
        _ => *m,
    }
}

impl ModelCheckReport {
    /// Whether the two descriptions have the same kinematics and limits (up to rounding).
    pub fn passes(&self) -> bool {
        self.failures(self.tolerance).is_empty()
    }

    /// Whether everything agrees to [`KINEMATIC_TOLERANCE`], with no rounding to report.
    pub fn exact(&self) -> bool {
        self.failures(KINEMATIC_TOLERANCE).is_empty()
    }

    /// What differs beyond `tolerance` (m, rad).
    pub fn failures(&self, tolerance: f64) -> Vec<String> {
        let mut out = Vec::new();
        let mut check = |what: &str, value: f64| {
            if value.is_nan() || value > tolerance {
                out.push(format!("{what} deviates by {value:.3e}"));
            }
        };
        check("tip position (m)", self.position_deviation);
        check("tip orientation (rad)", self.orientation_deviation);
        check("joint axis direction (rad)", self.axis_deviation);
        check("joint axis location (m)", self.anchor_deviation);
        for (k, j) in self.joints.iter().enumerate() {
            check(
                &format!("{} (#{}) limits (rad)", j.plant_name, k + 1),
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
    tolerance: f64,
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
    let configurations = random_configurations(chain, samples, seed);
    let deviation = arm_deviation(&mut data, &arm, chain, &configurations)?;
    let base_fit = match deviation.exceeds(KINEMATIC_TOLERANCE, KINEMATIC_TOLERANCE) {
        true => fit_base(&mut data, &arm, chain, &configurations)?,
        false => None,
    };
    let inertias = compare_inertias(&mut data, &arm, chain)?;
    Ok(ModelCheckReport {
        plant: model.source_name().to_string(),
        urdf: chain.source().to_string(),
        end_effector: frame.describe(&model),
        tip: chain.tip_link().to_string(),
        samples,
        joints,
        axis_deviation: deviation.axis,
        anchor_deviation: deviation.anchor,
        position_deviation: deviation.position,
        orientation_deviation: deviation.orientation,
        worst: deviation.worst(tolerance),
        tolerance,
        base_fit,
        inertias,
    })
}

/// The joint-torque limit an arm joint's actuator imposes, as far as the model says: the
/// tightest of [`Model::actuator_joint_torque_ranges`] (its force range times its gear, the
/// joint's `actuatorfrcrange`, a torque motor's control range times gain and gear). The actuator
/// is the one whose joint transmission drives the joint.
fn actuator_torque_limit(model: &Model, joint: usize) -> Option<(usize, f64)> {
    let a = *model.actuators_on_joint(joint).first()?;
    let limit = model
        .actuator_joint_torque_ranges(a, joint)
        .iter()
        .map(|[_, hi]| *hi)
        .reduce(f64::min)?;
    Some((a, limit))
}

fn compare_joints(model: &Model, arm: &Arm, chain: &Chain) -> Vec<JointComparison> {
    chain
        .joints()
        .iter()
        .zip(&arm.joints)
        .map(|(urdf, &j)| {
            let (lo, hi) = if model.jnt_limited(j) {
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
        // Name columns as wide as the longest name (published models have long ones).
        let longest = |names: &mut dyn Iterator<Item = usize>| names.max().unwrap_or(0).max(14);
        let pw = longest(&mut self.joints.iter().map(|j| j.plant_name.chars().count()));
        let uw = longest(&mut self.joints.iter().map(|j| j.urdf_name.chars().count()));
        let lw = longest(&mut self.inertias.iter().map(|i| i.link.chars().count()));
        writeln!(f, "\njoints (paired by order)")?;
        writeln!(
            f,
            "  {:<pw$} {:<uw$} {:>12} {:>18}  {:<12}",
            "plant", "urdf", "limits Δ", "torque / effort", "actuator"
        )?;
        for j in &self.joints {
            let torque = j
                .torque_limits
                .map_or_else(|| "none".into(), |(p, u)| format!("{p:.1} / {u:.1}"));
            let mark = if j.plant_name == j.urdf_name {
                ""
            } else {
                "  (names differ)"
            };
            writeln!(
                f,
                "  {:<pw$} {:<uw$} {:>12.3e} {:>18}  {:<12}{mark}",
                j.plant_name,
                j.urdf_name,
                j.limit_deviation,
                torque,
                j.actuator.as_deref().unwrap_or("none")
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
            "  {:<lw$} {:>10} {:>10} {:>12} {:>14}",
            "link", "plant kg", "urdf kg", "com Δ (m)", "‖ΔI_c‖ kg·m²"
        )?;
        for i in &self.inertias {
            writeln!(
                f,
                "  {:<lw$} {:>10.4} {:>10.4} {:>12.3e} {:>14.3e}",
                i.link, i.plant_mass, i.urdf_mass, i.com_distance, i.inertia_difference
            )?;
        }
        self.fmt_verdict(f)
    }
}

impl ModelCheckReport {
    /// The verdict: same kinematics, up to rounding (quoting what crossed the tier), or a
    /// mismatch with its worst figure and what a base placement would leave.
    fn fmt_verdict(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let failures = self.failures(self.tolerance);
        if self.exact() {
            writeln!(
                f,
                "\nverdict: same kinematics and limits (tolerance {KINEMATIC_TOLERANCE:e})"
            )
        } else if failures.is_empty() {
            // Quote what crossed the exact tier, not the largest figure of another kind.
            writeln!(
                f,
                "\nverdict: same kinematics and limits up to rounding: {} (above \
                 {KINEMATIC_TOLERANCE:e} but within {:e}), the rounding of published constants, \
                 not another arm",
                self.failures(KINEMATIC_TOLERANCE).join("; "),
                self.tolerance
            )
        } else {
            writeln!(f, "\nverdict: MISMATCH (tolerance {:e})", self.tolerance)?;
            for failure in failures {
                writeln!(f, "  - {failure}")?;
            }
            writeln!(f, "  worst: {}", self.worst)?;
            let before = self.position_deviation.max(self.anchor_deviation);
            match &self.base_fit {
                Some(fit) if fit.explains(self.tolerance) => writeln!(
                    f,
                    "one constant base transform explains it (residual {:.1e} m, {:.1e} rad): the \
                     URDF's root sits elsewhere in the plant's world. Paste under [controller]:\n  \
                     {}",
                    fit.residual_position,
                    fit.residual_orientation,
                    fit.scenario_key()
                ),
                // Most of it is a placement, the rest the files' own difference.
                Some(fit) if fit.residual_position < 0.1 * before => writeln!(
                    f,
                    "the best constant base transform takes it from {before:.1e} m to {:.1e} m, \
                     {:.1e} rad, above the rounding tolerance: the URDF's root sits elsewhere in \
                     the plant's world and the two files also differ by that much (rounded link \
                     lengths, say). Paste under [controller]:\n  {}\nand, knowing the pair \
                     differs by that much, under [criteria]:\n  max_model_mismatch = {{ position \
                     = {:.1e}, orientation = {:.1e} }}",
                    fit.residual_position,
                    fit.residual_orientation,
                    fit.scenario_key(),
                    (1.5 * fit.residual_position).max(1e-3),
                    (1.5 * fit.residual_orientation).max(1e-3)
                ),
                _ => writeln!(
                    f,
                    "no constant base transform explains it: the two files describe different \
                     arms or end-effector frames"
                ),
            }
        }
    }
}
