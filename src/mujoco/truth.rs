//! What only the harness knows: the plant's true parameters, expressed in the controller's φ
//! layout so that the Lyapunov probe can form φ̃ = φ − φ̂, and the sub-task's β on the plant's
//! truth. Never given to the controller.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::{Data, MujocoError, MujocoPlant};
use crate::plant::Plant;
use crate::robot::Chain;
use crate::robot::TrueArm;
use crate::robot::parameters::{self, RigidInertia};

/// The plant's true φ: each MuJoCo body inertia (the body of arm joint j, plus every body it
/// carries that no other arm joint moves: welded bodies, fingers at their current positions)
/// moved into the URDF link frame of joint j through the world frame at θ = 0, so the two
/// descriptions may use different link frames. Viscous terms are `dof_damping`, armature
/// `dof_armature`, of the arm's dofs, each with what the joint's actuators add (4.x's actuator
/// `damping` and `armature`, times the gear squared). Leaves the arm at θ = 0: callers restore their state.
pub fn true_parameters(
    plant: &mut MujocoPlant,
    chain: &Chain,
) -> Result<DVector<f64>, MujocoError> {
    let model = plant.model().clone();
    let arm = plant.arm().clone();
    let n = chain.dof();
    let zero = vec![0.0; n];
    plant.write_arm_positions(&zero);
    let data = plant.data_mut();
    data.kinematics()?;
    let kin = chain.kinematics(&zero);
    let mut links = vec![RigidInertia::zero(); n];
    for body in 1..model.nbody() {
        let Some(j) = arm.joint_moving(&model, body) else {
            continue; // fixed to the base
        };
        let world = world_inertia(data, body)?;
        // World → link j frame: the inverse of (R_j, o_j).
        let r = kin.rotations[j];
        let in_link = world.in_parent_frame(&r.transpose(), &(-(r.transpose() * kin.origins[j])));
        links[j] = links[j].combine(&in_link);
    }
    // The dof's own terms plus what its actuators add (4.x's actuator armature and damping).
    let reflected: Vec<(f64, f64)> = arm
        .joints
        .iter()
        .map(|&j| model.joint_actuator_armature_damping(j))
        .collect();
    let damping: Vec<f64> = arm
        .dofs
        .iter()
        .zip(&reflected)
        .map(|(&d, (_, c))| model.dof_damping()[d] + c)
        .collect();
    let armature: Vec<f64> = arm
        .dofs
        .iter()
        .zip(&reflected)
        .map(|(&d, (i, _))| model.dof_armature()[d] + i)
        .collect();
    Ok(parameters::assemble(&links, &damping, &armature))
}

/// A MuJoCo body's inertia in the world frame, from the last kinematics pass: its mass, centre of
/// mass, and principal moments turned by its principal axes.
pub fn world_inertia(data: &Data, body: usize) -> Result<RigidInertia, MujocoError> {
    let model = data.model();
    let (com, frame) = data.body_inertia_frame(body)?;
    let frame = Matrix3::from_row_slice(&frame);
    let principal = Vector3::from_row_slice(&model.body_inertia()[3 * body..3 * body + 3]);
    Ok(RigidInertia {
        mass: model.body_mass()[body],
        com: Vector3::from(com),
        inertia_com: frame * Matrix3::from_diagonal(&principal) * frame.transpose(),
    })
}

/// The plant's [`TrueArm`] at its current state, from which a sub-task's measure computes the
/// true β: MuJoCo's Jacobian of the end-effector frame, its mass matrix of the arm's dofs
/// (armature included; joints off the arm held), the potential energy of every body an arm joint
/// moves (the plant's masses and gravity), and the plant's joint ranges. Runs `mj_forward` at
/// the current state, which the next step recomputes anyway.
pub fn true_arm(plant: &mut MujocoPlant) -> Result<TrueArm, MujocoError> {
    let q = plant.positions().to_vec();
    let ranges = plant.joint_limits().to_vec();
    let arm = plant.arm().clone();
    let model = plant.model().clone();
    let data = plant.data_mut();
    data.forward()?;
    let (jp, jr) = data.frame_jacobian(&arm.end_effector)?;
    let nv = model.nv();
    let n = arm.dof();
    let jacobian = DMatrix::from_fn(6, n, |row, col| {
        let dof = arm.dofs[col];
        if row < 3 {
            jp[row * nv + dof]
        } else {
            jr[(row - 3) * nv + dof]
        }
    });
    let full = data.full_mass_matrix();
    let mass = DMatrix::from_fn(n, n, |i, j| full[arm.dofs[i] * nv + arm.dofs[j]]);
    let gravity = Vector3::from(model.gravity());
    let mut potential = 0.0;
    for body in 1..model.nbody() {
        if arm.joint_moving(&model, body).is_some() {
            let inertia = world_inertia(data, body)?;
            potential -= inertia.mass * gravity.dot(&inertia.com);
        }
    }
    Ok(TrueArm {
        q,
        jacobian,
        mass,
        potential,
        ranges,
    })
}
