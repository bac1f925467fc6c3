//! `MujocoPlant`: the arm of a MuJoCo model, driven by joint torque motors. The arm is the chain
//! of hinge joints from the world to the end-effector frame; every other joint and actuator (a
//! gripper with its tendon, equality and servo) is simulated as the model says.

use std::sync::Arc;

use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::arm::{Arm, EndEffector, EndEffectorName, actuator_name, joint_name};
use super::data::Data;
use super::error::MujocoError;
use super::ffi;
use super::model::{Model, ObjectKind};
use crate::plant::{BodyPose, ParameterChange, Payload, Plant, PlantError, SaturatedJoints, Scene};
use crate::robot::Chain;
use crate::robot::TrueArm;

/// What drives the arm's joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum ActuatorMode {
    /// The model's own actuators, which must be torque motors.
    #[default]
    AsModelled,
    /// Each arm joint's actuator replaced by a pure torque motor (gain 1, no bias, no activation
    /// dynamics) limited at the actuator's force range.
    Torque,
}

/// How to find the arm in a model and what drives it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantOptions {
    pub end_effector: EndEffectorName,
    pub actuators: ActuatorMode,
    /// Torque limits (N·m, one per arm joint) for arm actuators whose model gives none; where it
    /// gives one, the tighter of the two applies. `None`: every arm actuator needs its own.
    pub torque_limits: Option<Vec<f64>>,
}

/// The plant: the arm's hinge joints, one torque motor each, torques clamped to the model's
/// limits. MuJoCo accepts much that such an arm cannot be (free or slide joints on the arm, position
/// servos, an actuator or equality coupling arm joints, a negative timestep); the constructors refuse
/// those with a clear reason.
pub struct MujocoPlant {
    data: Data,
    arm: Arm,
    /// Actuator driving arm joint `j`.
    actuator_of_joint: Vec<usize>,
    /// That actuator's control in `ctrl` (on 4.x its `actuator_ctrladr`, not its id).
    control_of_joint: Vec<usize>,
    /// Gear of that actuator: joint torque = gear · ctrl.
    gear: Vec<f64>,
    torque_limits: Vec<f64>,
    /// Each arm joint's range, rad (±∞ for an unlimited joint).
    joint_limits: Vec<[f64; 2]>,
    /// The arm's joint angles and velocities, gathered from `qpos`/`qvel` after every change.
    positions: Vec<f64>,
    velocities: Vec<f64>,
    /// x over all nv dofs and M x, for [`Plant::kinetic_energy`] without allocating.
    dof_rates: Vec<f64>,
    mass_times_rates: Vec<f64>,
}

impl MujocoPlant {
    /// A plant on the model's only site (or only leaf body), with the model's own actuators.
    pub fn new(model: Arc<Model>) -> Result<Self, MujocoError> {
        let end_effector = EndEffector::resolve(&model, &EndEffectorName::Only)
            .map_err(|reason| unsupported(&model, reason))?;
        Self::build(model, end_effector, None)
    }

    /// A plant on the frame `options` names, converting the arm's actuators first if asked.
    pub fn with_options(mut model: Model, options: &PlantOptions) -> Result<Self, MujocoError> {
        let end_effector = EndEffector::resolve(&model, &options.end_effector)
            .map_err(|reason| unsupported(&model, reason))?;
        let limits = options.torque_limits.as_deref();
        if limits.is_some() || options.actuators == ActuatorMode::Torque {
            let arm =
                Arm::of(&model, end_effector).map_err(|reason| unsupported(&model, reason))?;
            if let Some(limits) = limits.filter(|l| l.len() != arm.dof()) {
                return Err(MujocoError::InvalidArgument(format!(
                    "{} torque limits for {} arm joints",
                    limits.len(),
                    arm.dof()
                )));
            }
            if options.actuators == ActuatorMode::Torque {
                convert_to_torque_motors(&mut model, &arm, limits)
                    .map_err(|reason| unsupported(&model, reason))?;
            }
        }
        Self::build(Arc::new(model), end_effector, limits)
    }

    fn build(
        model: Arc<Model>,
        end_effector: EndEffector,
        fallback_limits: Option<&[f64]>,
    ) -> Result<Self, MujocoError> {
        let (arm, layout) = Arm::of(&model, end_effector)
            .and_then(|arm| {
                ArmLayout::of(&model, &arm, fallback_limits).map(|layout| (arm, layout))
            })
            .map_err(|reason| unsupported(&model, reason))?;
        let mut data = Data::new(model.clone())?;
        data.forward()?;
        check_no_coupling(&model, &data, &arm, &layout.actuator_of_joint)
            .map_err(|reason| unsupported(&model, reason))?;
        let (n, nv) = (arm.dof(), model.nv());
        let joint_limits = arm
            .joints
            .iter()
            .map(|&j| match model.jnt_limited(j) {
                true => [model.jnt_range()[2 * j], model.jnt_range()[2 * j + 1]],
                false => [f64::NEG_INFINITY, f64::INFINITY],
            })
            .collect();
        let mut plant = Self {
            data,
            arm,
            joint_limits,
            actuator_of_joint: layout.actuator_of_joint,
            control_of_joint: layout.control_of_joint,
            gear: layout.gear,
            torque_limits: layout.torque_limits,
            positions: vec![0.0; n],
            velocities: vec![0.0; n],
            dof_rates: vec![0.0; nv],
            mass_times_rates: vec![0.0; nv],
        };
        plant.gather_state();
        Ok(plant)
    }

    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }

    /// Takes the torque limits off the arm (the harness's clamp, the actuators' ctrl and force
    /// ranges, the joints' actuator force ranges): the plant of a counterfactual run that asks
    /// whether the limits made a run fail (`sim::attribution`). Fails when the model is shared.
    pub fn lift_torque_limits(&mut self) -> Result<(), MujocoError> {
        let model = self.data.model_mut().ok_or_else(|| {
            MujocoError::InvalidArgument("the plant's model is shared: its limits stay".into())
        })?;
        for (&a, &joint) in self.actuator_of_joint.iter().zip(&self.arm.joints) {
            model.unlimit_actuator(a, joint);
        }
        self.torque_limits.fill(f64::INFINITY);
        Ok(())
    }

    /// The Coulomb friction (`frictionloss`, N·m) of each arm joint, as the plant simulates it:
    /// the harness's truth, for explaining a failure (never for the controller).
    pub fn arm_frictionloss(&self) -> Vec<f64> {
        let all = self.model().dof_frictionloss();
        self.arm.dofs.iter().map(|&d| all[d]).collect()
    }

    /// The MuJoCo state, for the harness's own measurements (never for the controller).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Mutable MuJoCo state. A caller that moves the arm's `qpos`/`qvel` through it must finish
    /// with [`MujocoPlant::set_state`] so that [`Plant::positions`] follows.
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Which joints are the arm, and the end-effector frame.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The actuator driving each arm joint.
    pub fn arm_actuators(&self) -> &[usize] {
        &self.actuator_of_joint
    }

    /// Sets the arm's joint angles and velocities (the other joints keep theirs) and recomputes
    /// the derived quantities.
    pub fn set_state(&mut self, positions: &[f64], velocities: &[f64]) -> Result<(), MujocoError> {
        let n = self.dof();
        if positions.len() != n || velocities.len() != n {
            return Err(MujocoError::InvalidArgument(format!(
                "state has {} positions and {} velocities, the arm has {n} joints",
                positions.len(),
                velocities.len()
            )));
        }
        self.write_arm_positions(positions);
        let qvel = self.data.qvel_mut();
        for (&adr, &v) in self.arm.dofs.iter().zip(velocities) {
            qvel[adr] = v;
        }
        let forward = self.data.forward();
        self.gather_state();
        forward
    }

    /// Writes the arm's angles into `qpos` without recomputing anything (the caller runs the
    /// kinematics it needs, and [`MujocoPlant::set_state`] afterwards).
    pub fn write_arm_positions(&mut self, positions: &[f64]) {
        self.arm.write_positions(self.data.qpos_mut(), positions);
    }

    /// Sets the generalised forces `qfrc_applied` on the arm's joints (N·m, one per arm joint).
    pub fn apply_joint_forces(&mut self, forces: &[f64]) {
        let out = self.data.qfrc_applied_mut();
        for (&adr, &f) in self.arm.dofs.iter().zip(forces) {
            out[adr] = f;
        }
    }

    /// Starts from keyframe `name` (every joint, control and activation it holds); the caller
    /// then sets the arm's state.
    pub fn reset_to_keyframe(&mut self, name: &str) -> Result<(), MujocoError> {
        let model = self.data.model().clone();
        let key = model.id(ObjectKind::Key, name).ok_or_else(|| {
            MujocoError::InvalidArgument(format!(
                "{} has no keyframe {name:?}{}",
                model.source_name(),
                keyframe_list(&model)
            ))
        })?;
        self.data.reset_to_keyframe(key)?;
        self.gather_state();
        Ok(())
    }

    /// Sets the control of an actuator that does not drive the arm (a gripper's servo; of a
    /// multi-control actuator, its first control: a `<pid>`'s position setpoint).
    pub fn set_other_control(&mut self, name: &str, value: f64) -> Result<(), MujocoError> {
        let model = self.data.model().clone();
        let invalid = |m: String| MujocoError::InvalidArgument(m);
        let a = model
            .id(ObjectKind::Actuator, name)
            .ok_or_else(|| invalid(format!("{} has no actuator {name:?}", model.source_name())))?;
        if let Some(j) = self.actuator_of_joint.iter().position(|&x| x == a) {
            return Err(invalid(format!(
                "actuator {name:?} drives arm joint {}: the controller sets its control",
                joint_name(&model, self.arm.joints[j])
            )));
        }
        if !value.is_finite() {
            return Err(invalid(format!("actuator {name:?} needs a finite control")));
        }
        // A multi-control actuator's first control: a `<pid>`'s position setpoint.
        let control = model.actuator_controls(a).start;
        self.data.ctrl_mut()[control] = value;
        Ok(())
    }

    /// The arm's angles in keyframe `name`.
    pub fn keyframe_arm_positions(&self, name: &str) -> Option<Vec<f64>> {
        let model = self.data.model();
        let key = model.id(ObjectKind::Key, name)?;
        let qpos = model.key_qpos(key);
        Some(self.arm.qpos.iter().map(|&adr| qpos[adr]).collect())
    }

    fn gather_state(&mut self) {
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        for (out, &adr) in self.positions.iter_mut().zip(&self.arm.qpos) {
            *out = qpos[adr];
        }
        for (out, &adr) in self.velocities.iter_mut().zip(&self.arm.dofs) {
            *out = qvel[adr];
        }
    }
}

fn unsupported(model: &Model, reason: String) -> MujocoError {
    MujocoError::Unsupported {
        source_name: model.source_name().to_string(),
        reason,
    }
}

/// "; it has: a, b" or "; it has none".
fn keyframe_list(model: &Model) -> String {
    let names: Vec<String> = (0..model.nkey())
        .map(|k| model.name(ObjectKind::Key, k))
        .filter(|n| !n.is_empty())
        .collect();
    if names.is_empty() {
        "; it has no named keyframes".into()
    } else {
        format!("; it has: {}", names.join(", "))
    }
}

impl Plant for MujocoPlant {
    fn dof(&self) -> usize {
        self.torque_limits.len()
    }

    fn positions(&self) -> &[f64] {
        &self.positions
    }

    fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    fn torque_limits(&self) -> &[f64] {
        &self.torque_limits
    }

    fn apply_torques(&mut self, torques: &[f64]) -> Result<SaturatedJoints, PlantError> {
        let n = self.dof();
        if torques.len() != n {
            return Err(PlantError::WrongLength {
                expected: n,
                got: torques.len(),
            });
        }
        if let Some(joint) = torques.iter().position(|t| !t.is_finite()) {
            return Err(PlantError::NonFiniteTorque {
                joint,
                value: torques[joint],
                time: self.time(),
            });
        }
        let mut saturated = SaturatedJoints::default();
        let ctrl = self.data.ctrl_mut();
        for j in 0..n {
            let limit = self.torque_limits[j];
            if torques[j].abs() > limit {
                saturated.insert(j);
            }
            ctrl[self.control_of_joint[j]] = torques[j].clamp(-limit, limit) / self.gear[j];
        }
        Ok(saturated)
    }

    fn step(&mut self) -> Result<(), PlantError> {
        let stepped = self.data.step().map_err(|err| match err {
            MujocoError::Diverged { time, reason } => PlantError::Diverged {
                time,
                reason: reason.to_string(),
            },
            other => PlantError::Engine {
                time: self.data.time(),
                message: other.to_string(),
            },
        });
        self.gather_state();
        stepped
    }

    fn time(&self) -> f64 {
        self.data.time()
    }

    fn timestep(&self) -> f64 {
        self.data.model().timestep()
    }

    fn joint_limits(&self) -> &[[f64; 2]] {
        &self.joint_limits
    }

    /// The end-effector frame's pose after the first half of the next step ([`Data::begin_step`]),
    /// whose work the step then reuses: the truth costs no second pass of the kinematics.
    fn end_effector_pose(&mut self) -> Result<(Vector3<f64>, Matrix3<f64>), PlantError> {
        let time = self.data.time();
        self.data.begin_step().map_err(|e| engine_error(e, time))?;
        let (p, r) = self
            .data
            .frame_pose(&self.arm.end_effector)
            .map_err(|e| engine_error(e, time))?;
        Ok((Vector3::from(p), Matrix3::from_row_slice(&r)))
    }

    fn set_state(&mut self, positions: &[f64], velocities: &[f64]) -> Result<(), PlantError> {
        let time = self.data.time();
        MujocoPlant::set_state(self, positions, velocities).map_err(|e| engine_error(e, time))
    }

    fn apply_joint_forces(&mut self, forces: &[f64]) {
        MujocoPlant::apply_joint_forces(self, forces);
    }

    /// `xfrc_applied` of the end effector's body: the force, and the torque it makes about that
    /// body's centre of mass, where MuJoCo applies it.
    fn apply_end_effector_force(&mut self, force: Option<Vector3<f64>>) -> Result<(), PlantError> {
        let time = self.data.time();
        let frame = self.arm.end_effector;
        let body = frame.body(self.data.model());
        let wrench = match force {
            None => [0.0; 6],
            Some(f) => {
                let (site, _) = self
                    .data
                    .frame_pose(&frame)
                    .map_err(|e| engine_error(e, time))?;
                let (com, _) = self
                    .data
                    .body_inertia_frame(body)
                    .map_err(|e| engine_error(e, time))?;
                let torque = (Vector3::from(site) - Vector3::from(com)).cross(&f);
                [f.x, f.y, f.z, torque.x, torque.y, torque.z]
            }
        };
        self.data.xfrc_applied_mut()[6 * body..6 * body + 6].copy_from_slice(&wrench);
        Ok(())
    }

    /// Adds the payload's inertia to the end effector's body (`mj_setConst` moves the state,
    /// which is kept). The model must be the plant's own (not shared).
    fn attach_payload(&mut self, payload: &Payload) -> Result<(), PlantError> {
        let time = self.data.time();
        let model = self.data.model();
        let body = self.arm.end_effector.body(model);
        let (sp, sq) = self.arm.end_effector.pose_in_body(model);
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(sq[0], sq[1], sq[2], sq[3]));
        let com_body = Vector3::from(sp) + rotation * payload.com;
        self.data
            .attach_payload(body, payload.mass, com_body.into(), payload.inertia.into())
            .map_err(|e| engine_error(e, time))?;
        self.gather_state();
        Ok(())
    }

    fn scene(&self) -> Scene {
        super::scene::scene_of(self.model())
    }

    fn body_poses(&self, out: &mut Vec<BodyPose>) -> Result<(), PlantError> {
        out.clear();
        for body in 1..self.model().nbody() {
            let pose = self
                .data
                .body_pose(body)
                .map_err(|e| engine_error(e, self.data.time()))?;
            out.push(pose);
        }
        Ok(())
    }

    fn true_parameters(&mut self, chain: &Chain) -> Result<DVector<f64>, PlantError> {
        let time = self.data.time();
        let (q, qd) = (self.positions.clone(), self.velocities.clone());
        super::truth::true_parameters(self, chain)
            .and_then(|phi| MujocoPlant::set_state(self, &q, &qd).map(|()| phi))
            .map_err(|e| engine_error(e, time))
    }

    fn true_arm(&mut self) -> Result<TrueArm, PlantError> {
        let time = self.data.time();
        super::truth::true_arm(self).map_err(|e| engine_error(e, time))
    }

    /// ½xᵀMx by MuJoCo's own `qM`, which the first half of the pending step computed at this
    /// state ([`Data::mass_matrix_times`]): x on the arm's dofs, zero on every other dof.
    fn kinetic_energy(&mut self, x: &[f64]) -> Option<f64> {
        self.dof_rates.fill(0.0);
        for (&dof, &rate) in self.arm.dofs.iter().zip(x) {
            self.dof_rates[dof] = rate;
        }
        if !self
            .data
            .mass_matrix_times(&self.dof_rates, &mut self.mass_times_rates)
        {
            return None;
        }
        let twice: f64 = self
            .arm
            .dofs
            .iter()
            .zip(x)
            .map(|(&dof, &rate)| rate * self.mass_times_rates[dof])
            .sum();
        Some(0.5 * twice)
    }

    fn link_count(&self) -> usize {
        super::perturb::perturbable_links(self.model(), &self.arm).len()
    }

    fn has_actuator_friction(&self) -> bool {
        let model = self.model();
        self.actuator_of_joint
            .iter()
            .any(|&a| model.actuator_is_dcmotor(a))
    }

    /// A dcmotor's torque beyond the one it was commanded (clipped at its current limit, as MuJoCo
    /// clips it): its LuGre friction and cogging over the last step, as MuJoCo applied them.
    fn add_actuator_friction(&self, out: &mut [f64]) {
        let model = self.model();
        let ranges = model.actuator_forcerange();
        for (j, &a) in self.actuator_of_joint.iter().enumerate() {
            if !model.actuator_is_dcmotor(a) {
                continue;
            }
            let commanded = self.data.ctrl()[self.control_of_joint[j]];
            let commanded = match model.actuator_forcelimited(a) {
                true => commanded.clamp(ranges[2 * a], ranges[2 * a + 1]),
                false => commanded,
            };
            let gear = model.actuator_gear(a)[0];
            out[j] += gear * (self.data.actuator_force_of(a) - commanded);
        }
    }

    fn perturb(&mut self, changes: &[ParameterChange]) -> Result<(), PlantError> {
        let time = self.data.time();
        let model = self.data.model_mut().ok_or_else(|| PlantError::Engine {
            time,
            message: "the model is shared; a campaign's changes need the plant's own model".into(),
        })?;
        let inertias_changed = super::perturb::change_model(model, &self.arm, changes)
            .map_err(|e| engine_error(e, time))?;
        if inertias_changed {
            self.data
                .recompute_constants()
                .map_err(|e| engine_error(e, time))?;
        }
        self.gather_state();
        Ok(())
    }
}

/// A MuJoCo failure at simulation time `time`, as the loop sees it.
fn engine_error(err: MujocoError, time: f64) -> PlantError {
    PlantError::Engine {
        time,
        message: err.to_string(),
    }
}

/// How the arm's joints map onto actuators.
struct ArmLayout {
    actuator_of_joint: Vec<usize>,
    /// Where each arm joint's actuator reads its control in `ctrl` (its `actuator_ctrladr`).
    control_of_joint: Vec<usize>,
    gear: Vec<f64>,
    torque_limits: Vec<f64>,
}

impl ArmLayout {
    fn of(model: &Model, arm: &Arm, fallback_limits: Option<&[f64]>) -> Result<Self, String> {
        let timestep = model.timestep();
        if !(timestep.is_finite() && timestep > 0.0) {
            return Err(format!("timestep {timestep} must be positive"));
        }
        let n = arm.dof();
        let mut actuator_of_joint = Vec::with_capacity(n);
        let mut control_of_joint = Vec::with_capacity(n);
        let mut gear = Vec::with_capacity(n);
        let mut torque_limits = Vec::with_capacity(n);
        for (j, &joint) in arm.joints.iter().enumerate() {
            let a = match model.actuators_on_joint(joint).as_slice() {
                [a] => *a,
                [] => {
                    return Err(format!(
                        "arm joint {} has no actuator; one torque motor per arm joint is required",
                        joint_name(model, joint)
                    ));
                }
                [a, b, ..] => {
                    return Err(format!(
                        "arm joint {} is driven by two actuators ({} and {})",
                        joint_name(model, joint),
                        actuator_name(model, *a),
                        actuator_name(model, *b)
                    ));
                }
            };
            let name = actuator_name(model, a);
            one_control(model, a, joint)?;
            // A dcmotor's control is the joint torque (its feedforward input, gear 1); a motor's
            // is the torque over gear × gain.
            let g = if model.actuator_is_dcmotor(a) {
                model.actuator_gear(a)[0]
            } else {
                check_motor(model, a).map_err(|why| format!("actuator {name} {why}"))?;
                model.actuator_gear(a)[0] * model.actuator_gainprm()[ffi::mjNGAIN as usize * a]
            };
            if !(g.is_finite() && g != 0.0) {
                return Err(format!("actuator {name} has zero gear or gain"));
            }
            actuator_of_joint.push(a);
            control_of_joint.push(model.actuator_controls(a).start);
            gear.push(g);
            let fallback = fallback_limits.map(|l| l[j]);
            torque_limits.push(
                torque_limit(model, a, joint, fallback)
                    .map_err(|why| format!("actuator {name} {why}"))?,
            );
        }
        Ok(Self {
            actuator_of_joint,
            control_of_joint,
            gear,
            torque_limits,
        })
    }
}

/// An arm joint's actuator takes one control, the torque: a multi-control actuator (4.x's
/// `<pid>`, with its position and velocity setpoints) is refused, naming it, not converted.
fn one_control(model: &Model, a: usize, joint: usize) -> Result<(), String> {
    match model.actuator_controls(a).len() {
        1 => Ok(()),
        k => Err(format!(
            "actuator {} on arm joint {} takes {k} controls (a <pid>'s position and velocity \
             setpoints, say); the controller drives each arm joint with one torque: give the \
             joint a <motor> in its place",
            actuator_name(model, a),
            joint_name(model, joint)
        )),
    }
}

/// `[plant] actuators = "torque"`: each arm joint's actuator that is not already a torque motor
/// becomes a pure one whose limit is its force range (times its gear, as MuJoCo applies the range
/// before the gear).
fn convert_to_torque_motors(
    model: &mut Model,
    arm: &Arm,
    fallback_limits: Option<&[f64]>,
) -> Result<(), String> {
    for (j, &joint) in arm.joints.iter().enumerate() {
        for a in model.actuators_on_joint(joint) {
            one_control(model, a, joint)?;
            if check_motor(model, a).is_ok() || model.actuator_is_dcmotor(a) {
                continue; // already a torque motor or a dcmotor: kept with its own gear and limits
            }
            let name = actuator_name(model, a);
            let fallback = fallback_limits.map(|l| l[j]);
            // A servo's control range is no torque: its force range (times its gear) and the
            // joint's actuatorfrcrange are what bound the torque motor that replaces it.
            let ranges = model.actuator_joint_torque_ranges(a, joint);
            if let Some([lo, hi]) = ranges
                .iter()
                .find(|[lo, hi]| !(*hi > 0.0 && (lo + hi).abs() <= 1e-9 * hi))
            {
                return Err(format!(
                    "actuator {name} (arm joint {}) has a torque range [{lo:?}, {hi:?}] (its force \
                     range times its gear, or the joint's actuatorfrcrange); a torque motor \
                     needs one symmetric about 0",
                    joint_name(model, joint)
                ));
            }
            let limit = ranges
                .iter()
                .map(|[_, hi]| *hi)
                .chain(fallback)
                .reduce(f64::min)
                .ok_or_else(|| {
                    format!(
                        "actuator {name} (arm joint {}) has no forcerange, so the torque motor \
                         that replaces it would have no limit: set [plant] torque_limits = \
                         \"urdf\" (the URDF's efforts) or one value per joint (N·m)",
                        joint_name(model, joint)
                    )
                })?;
            model.make_torque_motor(a, limit);
        }
    }
    Ok(())
}

/// Nothing but its own actuator may move an arm joint: no other actuator (through a tendon, say)
/// and no equality constraint on an arm joint, or the controller's model would be wrong by
/// construction. Actuator moments are read after `mj_forward`.
fn check_no_coupling(
    model: &Model,
    data: &Data,
    arm: &Arm,
    arm_actuators: &[usize],
) -> Result<(), String> {
    let nv = model.nv();
    let moment = data.actuator_moment();
    for a in (0..model.nactuator()).filter(|a| !arm_actuators.contains(a)) {
        if let Some(i) = arm.dofs.iter().position(|&d| moment[a * nv + d] != 0.0) {
            return Err(format!(
                "actuator {} moves arm joint {} (it is not that joint's own actuator); only the \
                 arm's own motors may act on its joints",
                actuator_name(model, a),
                joint_name(model, arm.joints[i])
            ));
        }
    }
    for e in 0..model.neq() {
        if model.eq_type()[e] != ffi::mjtEq::mjEQ_JOINT as i32 {
            continue;
        }
        for obj in [model.eq_obj1id()[e], model.eq_obj2id()[e]] {
            if let Some(i) = usize::try_from(obj)
                .ok()
                .and_then(|j| arm.index_of_joint(j))
            {
                return Err(format!(
                    "a joint equality constraint (#{e}) couples arm joint {}; the arm's joints \
                     must move freely",
                    joint_name(model, arm.joints[i])
                ));
            }
        }
    }
    Ok(())
}

/// A torque motor: joint transmission, no activation dynamics, fixed gain, no bias.
fn check_motor(model: &Model, a: usize) -> Result<(), String> {
    if model.actuator_trntype()[a] != ffi::mjtTrn::mjTRN_JOINT as i32 {
        return Err("does not use a joint transmission".into());
    }
    if model.actuator_dyntype()[a] != ffi::mjtDyn::mjDYN_NONE as i32 {
        return Err(
            "has activation dynamics; a torque motor (<motor>) is required, or set [plant] \
             actuators = \"torque\" to replace it with one"
                .into(),
        );
    }
    if model.actuator_gaintype()[a] != ffi::mjtGain::mjGAIN_FIXED as i32
        || model.actuator_biastype()[a] != ffi::mjtBias::mjBIAS_NONE as i32
    {
        return Err(
            "is a servo (it has a bias or a non-constant gain); a torque motor (<motor>) is \
             required, or set [plant] actuators = \"torque\" to replace it with one"
                .into(),
        );
    }
    Ok(())
}

/// The joint-torque limit of actuator `a` on `joint`: the tightest of the ranges the model gives
/// ([`Model::actuator_joint_torque_ranges`]) and the scenario's `fallback`. Limits must be
/// symmetric about zero; without any, the scenario must give one.
fn torque_limit(
    model: &Model,
    a: usize,
    joint: usize,
    fallback: Option<f64>,
) -> Result<f64, String> {
    let ranges = model.actuator_joint_torque_ranges(a, joint);
    if ranges.is_empty() && fallback.is_none() {
        return Err(
            "has no torque limit: set its ctrlrange or forcerange, or [plant] torque_limits = \
             \"urdf\" (the URDF's efforts) or one value per joint (N·m)"
                .into(),
        );
    }
    let mut limit = fallback.unwrap_or(f64::INFINITY);
    for [lo, hi] in ranges {
        if !(hi > 0.0 && (lo + hi).abs() <= 1e-9 * hi) {
            return Err(format!(
                "has torque range [{lo:?}, {hi:?}]; it must be symmetric about 0"
            ));
        }
        limit = limit.min(hi);
    }
    Ok(limit)
}
