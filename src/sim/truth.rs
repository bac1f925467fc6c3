//! What only the harness knows: the plant's true parameters, expressed in the controller's φ
//! layout so that the Lyapunov probe can form φ̃ = φ − φ̂. Never given to the controller.

use nalgebra::{DVector, Matrix3, Vector3};

use crate::mujoco::{Data, MujocoError};
use crate::robot::Chain;
use crate::robot::parameters::{self, RigidInertia};

/// The plant's true φ: each MuJoCo body inertia (the body of joint j, plus any bodies welded to
/// it) moved into the URDF link frame of joint j through the world frame at θ = 0, so the two
/// descriptions may use different link frames. Viscous terms are `dof_damping`, armature
/// `dof_armature`.
pub fn true_parameters(data: &mut Data, chain: &Chain) -> Result<DVector<f64>, MujocoError> {
    let model = data.model().clone();
    let n = chain.dof();
    let zero = vec![0.0; n];
    data.qpos_mut().copy_from_slice(&zero);
    data.kinematics()?;
    let kin = chain.kinematics(&zero);
    let joint_bodies: Vec<usize> = model.jnt_bodyid().iter().map(|&b| b as usize).collect();
    let mut links = vec![RigidInertia::zero(); n];
    for body in 1..model.nbody() {
        // The joint that moves this body: the nearest ancestor (or itself) that carries one.
        let mut b = body;
        let owner = loop {
            if let Some(j) = joint_bodies.iter().rposition(|&jb| jb == b) {
                break Some(j);
            }
            if b == 0 {
                break None;
            }
            b = model.body_parentid()[b] as usize;
        };
        let Some(j) = owner else { continue }; // fixed to the base
        let (com, frame) = data.body_inertia_frame(body)?;
        let frame = Matrix3::from_row_slice(&frame);
        let principal = Vector3::from_row_slice(&model.body_inertia()[3 * body..3 * body + 3]);
        let world = RigidInertia {
            mass: model.body_mass()[body],
            com: Vector3::from(com),
            inertia_com: frame * Matrix3::from_diagonal(&principal) * frame.transpose(),
        };
        // World → link j frame: the inverse of (R_j, o_j).
        let r = kin.rotations[j];
        let in_link = world.in_parent_frame(&r.transpose(), &(-(r.transpose() * kin.origins[j])));
        links[j] = links[j].combine(&in_link);
    }
    Ok(parameters::assemble(
        &links,
        model.dof_damping(),
        model.dof_armature(),
    ))
}
