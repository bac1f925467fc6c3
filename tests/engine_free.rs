//! The controller side built alone (`cargo test --no-default-features --test engine_free`): no
//! libmujoco, no bindgen, no Rerun. The adaptive law of Tatlicioglu et al., made from the URDF
//! and its gains through the library API, drives an engine-free plant — the Panda's own rigid-body
//! model with the rotor inertia the URDF lacks, M(θ)θ̈ + V_m θ̇ + G + F_d θ̇ = τ, stepped by
//! semi-implicit Euler at 1 kHz — from φ̂(0) = 0 along a circle written from the start pose, and
//! tracks it as it tracks MuJoCo's Panda: within 1 mm in the last 2 s, φ̂ having adapted.

use mjharness::control::{Controller, Gains, LambdaConvention, TrackingController, UdDotMethod};
use mjharness::robot::chain_from_urdf_str;
use mjharness::robot::parameters::{ARMATURE, PARAMS_PER_JOINT};
use mjharness::trajectory::{OrientationMotion, PositionMotion, Segment, Trajectory};
use nalgebra::{DVector, Matrix3, Vector3};

const URDF: &str = include_str!("../models/panda.urdf");

/// Γ by parameter kind (m, m·c, inertia, F_d, I_a): the shipped scenarios' values.
fn gamma(n: usize) -> DVector<f64> {
    DVector::from_fn(n * PARAMS_PER_JOINT, |i, _| match i % PARAMS_PER_JOINT {
        0 => 200.0,
        1..=3 => 1.0,
        4..=9 => 0.2,
        10 => 1000.0,
        _ => 10.0,
    })
}

#[test]
fn the_adaptive_law_built_without_the_engine_tracks_an_engine_free_plant() {
    let chain = chain_from_urdf_str("panda.urdf", URDF, Some("flange")).expect("the URDF");
    let n = chain.dof();
    // The plant: the URDF's own dynamics plus 0.1 kg·m² of rotor inertia per joint, which the
    // controller does not know (φ̂(0) = 0) and adapts.
    let mut truth = chain.nominal_parameters();
    for j in 0..n {
        truth[PARAMS_PER_JOINT * j + ARMATURE] = 0.1;
    }
    let gains = Gains {
        k1: Vector3::repeat(10.0),
        k2: Vector3::repeat(10.0),
        kr: DVector::from_vec(vec![40.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0]),
        gamma: gamma(n),
    };
    let mut law = TrackingController::new(
        chain.clone(),
        gains,
        LambdaConvention::Corrected,
        UdDotMethod::Exact,
        true,
        DVector::zeros(chain.parameter_count()),
    );
    let mut q = vec![0.0, -0.2, 0.0, -2.2, 0.0, 2.0, 0.8];
    let mut qd = vec![0.0; n];
    let start = chain.kinematics(&q);
    // r = 0.1 m in the base's x–y plane through the start, 5 s a turn, the start orientation held.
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
    let dt = 1e-3;
    let mut worst_late = 0.0_f64;
    for tick in 0..10_000 {
        let t = tick as f64 * dt;
        let desired = trajectory.sample(t);
        let torque = law
            .tick(t, &q, &qd, &desired, dt)
            .expect("no singular Jacobian")
            .torque
            .clone();
        // θ̈ = M⁻¹(τ − V_m θ̇ − G − F_d θ̇) on the plant's own parameters.
        let bias = chain.inverse_dynamics(&q, &qd, &qd, &vec![0.0; n], &truth);
        let mass = chain.mass_matrix(&q, &truth);
        let qdd = mass
            .cholesky()
            .expect("M positive definite")
            .solve(&(torque - bias));
        for j in 0..n {
            qd[j] += qdd[j] * dt;
            q[j] += qd[j] * dt;
        }
        if t >= 8.0 {
            let at = chain.kinematics(&q);
            let d = trajectory.sample(t + dt);
            worst_late = worst_late.max((d.position - at.tip_position).norm());
        }
    }
    assert!(
        worst_late < 1e-3,
        "the last 2 s: ‖e_p‖ up to {worst_late:.3e} m"
    );
    let phi_hat = law.parameter_estimate().expect("the law adapts φ̂");
    assert!(phi_hat.norm() > 0.1, "φ̂ adapted: ‖φ̂‖ = {}", phi_hat.norm());
}
