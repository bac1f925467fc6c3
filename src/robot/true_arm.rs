//! The plant's true arm at a state, as a plant reports it (`plant::Plant::true_arm`) and a
//! sub-task's measure reads it for the true β: plain data below both the plant and the
//! controller, so that neither needs the other.

use nalgebra::DMatrix;

/// The plant's true arm at its current state, as a plant reports it for the true β: θ, the
/// end-effector Jacobian, the mass matrix of the arm's joints, the potential energy of the
/// bodies the arm moves, and the joint ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueArm {
    pub q: Vec<f64>,
    /// 6 × n, [linear; angular].
    pub jacobian: DMatrix<f64>,
    pub mass: DMatrix<f64>,
    pub potential: f64,
    pub ranges: Vec<[f64; 2]>,
}
