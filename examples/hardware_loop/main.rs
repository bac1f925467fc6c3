//! The adaptive law as a robot's 1 kHz control callback, built without the engine:
//!
//! ```sh
//! cargo run --release --no-default-features --example hardware_loop
//! ```
//!
//! A torque-controlled arm's interface (libfranka's `Robot::control`, a ros2_control hardware
//! component, a vendor SDK) calls a function once per cycle with the measured joint state and
//! takes the joint torques it returns. [`ArmController::control`] is that function: measured θ
//! and θ̇ in, τ out, no allocation (the law's tick writes into storage it owns;
//! `tests/allocations.rs` counts), no robot library. Here a stand-in for the interface calls it
//! for 10 s on an engine-free model of the Panda (its URDF dynamics plus the rotor inertia the URDF
//! lacks), the way the real interface would call it on the arm.

use mjharness::control::{Controller, Gains, LambdaConvention, TrackingController, UdDotMethod};
use mjharness::nalgebra::{DVector, Matrix3, Vector3};
use mjharness::robot::parameters::{ARMATURE, PARAMS_PER_JOINT};
use mjharness::robot::{Chain, chain_from_urdf_str};
use mjharness::trajectory::{OrientationMotion, PositionMotion, Segment, Trajectory};

const URDF: &str = include_str!("../../models/panda.urdf");
/// The interface's cycle, s (the FCI's 1 kHz).
const CYCLE: f64 = 1e-3;

/// What the control callback keeps between cycles: the law, the task and the clock.
struct ArmController {
    law: TrackingController,
    trajectory: Trajectory,
    time: f64,
}

impl ArmController {
    /// One cycle: the measured state in, the commanded torque written into `torque`. Returns
    /// false (stop the robot) where the law has no answer (a singular Jacobian).
    fn control(&mut self, q: &[f64; 7], qd: &[f64; 7], torque: &mut [f64; 7]) -> bool {
        let desired = self.trajectory.sample(self.time);
        let Ok(output) = self.law.tick(self.time, q, qd, &desired, CYCLE) else {
            return false;
        };
        torque.copy_from_slice(output.torque.as_slice());
        self.time += CYCLE;
        true
    }
}

/// The law from the URDF and the shipped scenarios' gains, from φ̂(0) = 0, with a circle
/// (r = 0.1 m, 5 s a turn) written from the start pose `q0`.
fn arm_controller(chain: &Chain, q0: &[f64]) -> ArmController {
    let n = chain.dof();
    let gains = Gains {
        k1: Vector3::repeat(10.0),
        k2: Vector3::repeat(10.0),
        kr: DVector::from_vec(vec![40.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0]),
        // Γ by parameter kind: mass, first moment, inertia, viscous, armature.
        gamma: DVector::from_fn(n * PARAMS_PER_JOINT, |i, _| match i % PARAMS_PER_JOINT {
            0 => 200.0,
            1..=3 => 1.0,
            4..=9 => 0.2,
            10 => 1000.0,
            _ => 10.0,
        }),
    };
    let start = chain.kinematics(q0);
    let trajectory = Trajectory::new(vec![Segment {
        duration: 10.0,
        position: PositionMotion::Circle {
            center: Vector3::new(-0.1, 0.0, 0.0),
            radius: 0.1,
            axis_a: Vector3::x(),
            axis_b: Vector3::y(),
            period: 5.0,
            phase: 0.0,
        },
        orientation: OrientationMotion::Hold {
            rotation: Matrix3::identity(),
        },
    }])
    .from_origin(start.tip_position, start.tip_rotation);
    ArmController {
        law: TrackingController::new(
            chain.clone(),
            gains,
            LambdaConvention::Corrected,
            UdDotMethod::Exact,
            true,
            DVector::zeros(chain.parameter_count()),
        ),
        trajectory,
        time: 0.0,
    }
}

fn main() {
    let chain = chain_from_urdf_str("panda.urdf", URDF, Some("flange")).expect("the Panda URDF");
    let mut q = [0.0, -0.2, 0.0, -2.2, 0.0, 2.0, 0.8];
    let mut qd = [0.0; 7];
    let mut controller = arm_controller(&chain, &q);
    // The stand-in for the robot: the URDF's dynamics with 0.1 kg·m² rotor inertia per joint.
    let mut plant = chain.nominal_parameters();
    for j in 0..7 {
        plant[PARAMS_PER_JOINT * j + ARMATURE] = 0.1;
    }
    let mut torque = [0.0; 7];
    for cycle in 0..10_000 {
        if !controller.control(&q, &qd, &mut torque) {
            eprintln!("stopped at cycle {cycle}: singular Jacobian");
            std::process::exit(1);
        }
        let bias = chain.inverse_dynamics(&q, &qd, &qd, &[0.0; 7], &plant);
        let accel = chain
            .mass_matrix(&q, &plant)
            .cholesky()
            .expect("M positive definite")
            .solve(&(DVector::from_column_slice(&torque) - bias));
        for j in 0..7 {
            qd[j] += accel[j] * CYCLE;
            q[j] += qd[j] * CYCLE;
        }
    }
    let at = chain.kinematics(&q);
    let desired = controller.trajectory.sample(controller.time);
    println!(
        "after 10 s at 1 kHz: ‖e_p‖ = {:.3e} m, ‖φ̂‖ = {:.3}",
        (desired.position - at.tip_position).norm(),
        controller
            .law
            .parameter_estimate()
            .map_or(0.0, |phi| phi.norm())
    );
}
