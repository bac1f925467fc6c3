//! The starting configuration: given directly, or solved by inverse kinematics for a pose offset
//! from the trajectory's start.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

use crate::robot::Chain;

/// Damped least-squares inverse kinematics from `seed` to the pose (p, R), staying within the
/// joint limits. Returns the configuration and the remaining (position, orientation) error.
pub fn solve_pose(
    chain: &Chain,
    seed: &[f64],
    position: &Vector3<f64>,
    rotation: &Matrix3<f64>,
) -> (Vec<f64>, f64, f64) {
    const DAMPING: f64 = 1e-3;
    const ITERATIONS: usize = 2000;
    const MAX_STEP: f64 = 0.1;
    let limits = chain.position_limits();
    let mut q = seed.to_vec();
    let mut errors = (f64::INFINITY, f64::INFINITY);
    for _ in 0..ITERATIONS {
        let kin = chain.kinematics(&q);
        let e_p = position - kin.tip_position;
        let relative = rotation * kin.tip_rotation.transpose();
        let mut e_r = Rotation3::from_matrix_unchecked(relative).scaled_axis();
        if !e_r.iter().all(|x| x.is_finite()) {
            // Near a half turn the matrix's rounding can put its angle's cosine past −1; the
            // quaternion of the matrix has no such edge.
            e_r = UnitQuaternion::from_matrix(&relative).scaled_axis();
        }
        errors = (e_p.norm(), e_r.norm());
        if errors.0 < 1e-12 && errors.1 < 1e-12 {
            break;
        }
        let mut e = Vector6::zeros();
        e.fixed_rows_mut::<3>(0).copy_from(&e_p);
        e.fixed_rows_mut::<3>(3).copy_from(&e_r);
        let j = &kin.jacobian;
        let jjt: Matrix6<f64> = j * j.transpose() + Matrix6::identity() * (DAMPING * DAMPING);
        let Some(mut step) = jjt.cholesky().map(|c| j.transpose() * c.solve(&e)) else {
            break;
        };
        // Short steps keep the iteration on the seed's branch and out of overshoot.
        let length = step.norm();
        if length > MAX_STEP {
            step *= MAX_STEP / length;
        }
        for (i, qi) in q.iter_mut().enumerate() {
            let (lo, hi) = limits[i];
            *qi = (*qi + step[i]).clamp(lo, hi);
        }
    }
    (q, errors.0, errors.1)
}
