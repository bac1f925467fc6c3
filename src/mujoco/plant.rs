//! `MujocoPlant`: a MuJoCo model of a fixed-base serial arm driven by joint torque motors.

use std::sync::Arc;

use super::data::Data;
use super::error::MujocoError;
use super::ffi;
use super::info::joint_kind;
use super::model::{Model, ObjectKind};
use crate::plant::{Plant, PlantError, SaturatedJoints};

/// The plant: hinge joints in one chain, one motor per joint, torques clamped to the model's
/// limits. MuJoCo accepts much that such an arm cannot be (free or slide joints, position servos,
/// several chains, a negative timestep); [`MujocoPlant::new`] refuses those with a clear reason.
pub struct MujocoPlant {
    data: Data,
    /// Actuator driving joint `j` (joints and dofs coincide: every joint is a hinge).
    actuator_of_joint: Vec<usize>,
    /// Gear of that actuator: joint torque = gear · ctrl.
    gear: Vec<f64>,
    torque_limits: Vec<f64>,
}

impl MujocoPlant {
    /// Checks that `model` is a torque-driven serial hinge arm and allocates its state.
    pub fn new(model: Arc<Model>) -> Result<Self, MujocoError> {
        let layout = ArmLayout::of(&model).map_err(|reason| MujocoError::Unsupported {
            source_name: model.source_name().to_string(),
            reason,
        })?;
        let mut data = Data::new(model)?;
        data.forward()?;
        Ok(Self {
            data,
            actuator_of_joint: layout.actuator_of_joint,
            gear: layout.gear,
            torque_limits: layout.torque_limits,
        })
    }

    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }

    /// The MuJoCo state, for the harness's own measurements (never for the controller).
    pub fn data(&self) -> &Data {
        &self.data
    }

    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Sets joint angles and velocities and recomputes the derived quantities.
    pub fn set_state(&mut self, positions: &[f64], velocities: &[f64]) -> Result<(), MujocoError> {
        let n = self.dof();
        if positions.len() != n || velocities.len() != n {
            return Err(MujocoError::InvalidArgument(format!(
                "state has {} positions and {} velocities, the plant has {n} joints",
                positions.len(),
                velocities.len()
            )));
        }
        self.data.qpos_mut().copy_from_slice(positions);
        self.data.qvel_mut().copy_from_slice(velocities);
        self.data.forward()
    }
}

impl Plant for MujocoPlant {
    fn dof(&self) -> usize {
        self.torque_limits.len()
    }

    fn positions(&self) -> &[f64] {
        self.data.qpos()
    }

    fn velocities(&self) -> &[f64] {
        self.data.qvel()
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
        let ctrl: Vec<f64> = (0..n)
            .map(|j| {
                let limit = self.torque_limits[j];
                if torques[j].abs() > limit {
                    saturated.insert(j);
                }
                torques[j].clamp(-limit, limit) / self.gear[j]
            })
            .collect();
        let out = self.data.ctrl_mut();
        for (j, &actuator) in self.actuator_of_joint.iter().enumerate() {
            out[actuator] = ctrl[j];
        }
        Ok(saturated)
    }

    fn step(&mut self) -> Result<(), PlantError> {
        self.data.step().map_err(|err| match err {
            MujocoError::Diverged { time, reason } => PlantError::Diverged {
                time,
                reason: reason.to_string(),
            },
            other => PlantError::Engine {
                time: self.data.time(),
                message: other.to_string(),
            },
        })
    }

    fn time(&self) -> f64 {
        self.data.time()
    }

    fn timestep(&self) -> f64 {
        self.data.model().timestep()
    }
}

/// How the model's joints and actuators map onto a serial arm.
struct ArmLayout {
    actuator_of_joint: Vec<usize>,
    gear: Vec<f64>,
    torque_limits: Vec<f64>,
}

impl ArmLayout {
    fn of(model: &Model) -> Result<Self, String> {
        let timestep = model.timestep();
        if !(timestep.is_finite() && timestep > 0.0) {
            return Err(format!("timestep {timestep} must be positive"));
        }
        let n = model.njnt();
        if n == 0 {
            return Err("it has no joints".into());
        }
        if model.nq() != n || model.nv() != n {
            return Err(format!(
                "nq = {}, nv = {} but {n} joints: only hinge joints are supported",
                model.nq(),
                model.nv()
            ));
        }
        let joint_name = |j: usize| {
            let name = model.name(ObjectKind::Joint, j);
            if name.is_empty() {
                format!("#{j}")
            } else {
                name
            }
        };
        for j in 0..n {
            if model.jnt_type()[j] != ffi::mjtJoint::mjJNT_HINGE as i32 {
                return Err(format!(
                    "joint {} is a {} joint; only hinge joints are supported",
                    joint_name(j),
                    joint_kind(model.jnt_type()[j])
                ));
            }
        }
        check_serial_chain(model, &joint_name)?;

        if model.nu() != n {
            return Err(format!(
                "it has {} actuators for {n} joints; one torque motor per joint is required",
                model.nu()
            ));
        }
        let mut actuator_of_joint = vec![usize::MAX; n];
        let mut gear = vec![0.0; n];
        let mut torque_limits = vec![0.0; n];
        for a in 0..n {
            let actuator_name = {
                let name = model.name(ObjectKind::Actuator, a);
                if name.is_empty() {
                    format!("#{a}")
                } else {
                    name
                }
            };
            check_motor(model, a).map_err(|why| format!("actuator {actuator_name} {why}"))?;
            let joint = usize::try_from(model.actuator_trnid()[2 * a])
                .ok()
                .filter(|&j| j < n)
                .ok_or_else(|| format!("actuator {actuator_name} drives no joint"))?;
            if actuator_of_joint[joint] != usize::MAX {
                return Err(format!(
                    "joint {} is driven by two actuators",
                    joint_name(joint)
                ));
            }
            let g =
                model.actuator_gear()[6 * a] * model.actuator_gainprm()[ffi::mjNGAIN as usize * a];
            if !(g.is_finite() && g != 0.0) {
                return Err(format!("actuator {actuator_name} has zero gear or gain"));
            }
            actuator_of_joint[joint] = a;
            gear[joint] = g;
            torque_limits[joint] = torque_limit(model, a, g)
                .map_err(|why| format!("actuator {actuator_name} {why}"))?;
        }
        Ok(Self {
            actuator_of_joint,
            gear,
            torque_limits,
        })
    }
}

/// Joints must form one unbranched chain from the fixed base: each joint's body is a descendant
/// of the previous joint's body.
fn check_serial_chain(model: &Model, joint_name: &dyn Fn(usize) -> String) -> Result<(), String> {
    let parents = model.body_parentid();
    let bodies = model.jnt_bodyid();
    let is_descendant = |mut body: usize, ancestor: usize| {
        while body != 0 {
            if body == ancestor {
                return true;
            }
            body = parents[body] as usize;
        }
        ancestor == 0
    };
    for j in 1..bodies.len() {
        if !is_descendant(bodies[j] as usize, bodies[j - 1] as usize) {
            return Err(format!(
                "joint {} is not below joint {}: the joints form more than one kinematic chain",
                joint_name(j),
                joint_name(j - 1)
            ));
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
        return Err("has activation dynamics; a torque motor (<motor>) is required".into());
    }
    if model.actuator_gaintype()[a] != ffi::mjtGain::mjGAIN_FIXED as i32
        || model.actuator_biastype()[a] != ffi::mjtBias::mjBIAS_NONE as i32
    {
        return Err(
            "is a servo (it has a bias or a non-constant gain); a torque motor (<motor>) is required"
                .into(),
        );
    }
    Ok(())
}

/// The joint-torque limit of actuator `a` with total gain `g`: the tighter of its force range and
/// its control range times the gain. Limits must be symmetric about zero.
fn torque_limit(model: &Model, a: usize, g: f64) -> Result<f64, String> {
    let mut ranges = Vec::with_capacity(2);
    if model.actuator_forcelimited()[a] != 0 {
        let r = &model.actuator_forcerange()[2 * a..2 * a + 2];
        ranges.push((r[0], r[1]));
    }
    if model.actuator_ctrllimited()[a] != 0 {
        let r = &model.actuator_ctrlrange()[2 * a..2 * a + 2];
        let (x, y) = (r[0] * g, r[1] * g);
        ranges.push((x.min(y), x.max(y)));
    }
    if ranges.is_empty() {
        return Err("has no torque limit (set ctrlrange or forcerange)".into());
    }
    let mut limit = f64::INFINITY;
    for (lo, hi) in ranges {
        if !(hi > 0.0 && (lo + hi).abs() <= 1e-9 * hi) {
            return Err(format!(
                "has torque range [{lo}, {hi}]; it must be symmetric about 0"
            ));
        }
        limit = limit.min(hi);
    }
    Ok(limit)
}
