//! The plant's dynamics against MuJoCo's own inverse dynamics and against energy conservation.

use std::sync::Arc;

use crate::common::{Lcg, panda_model, panda_model_edited, random_configuration};
use mjharness::mujoco::{Integrator, MujocoPlant};
use mjharness::plant::Plant;

#[test]
fn mj_inverse_recovers_the_applied_torques() {
    let mut rng = Lcg::new(7);
    let mut plant = MujocoPlant::new(panda_model()).expect("panda");
    for _ in 0..20 {
        let q = random_configuration(plant.model(), &mut rng);
        let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let tau: Vec<f64> = plant
            .torque_limits()
            .iter()
            .map(|&l| rng.uniform(-0.8 * l, 0.8 * l))
            .collect();
        plant.set_state(&q, &qd).expect("state");
        let saturated = plant.apply_torques(&tau).expect("torques");
        assert!(saturated.is_empty());
        let data = plant.data_mut();
        data.forward().expect("forward");
        data.inverse().expect("inverse");
        for (j, (&recovered, &applied)) in data.qfrc_inverse().iter().zip(&tau).enumerate() {
            let err = (recovered - applied).abs();
            assert!(
                err < 1e-6 * (1.0 + applied.abs()),
                "joint {j}: inverse {recovered} vs applied {applied}"
            );
        }
    }
}

#[test]
fn torques_beyond_the_limits_are_clamped_and_reported() {
    let mut plant = MujocoPlant::new(panda_model()).expect("panda");
    let tau = [100.0, -20.0, 0.0, 0.0, 12.5, -3.0, 0.0];
    let saturated = plant.apply_torques(&tau).expect("torques");
    assert_eq!(saturated.count(), 2);
    assert!(saturated.contains(0) && saturated.contains(4));
    plant.step().expect("step");
    let applied = plant.data().qfrc_actuator();
    assert_eq!(applied, &[87.0, -20.0, 0.0, 0.0, 12.0, -3.0, 0.0]);
}

#[test]
fn a_frictionless_rk4_free_swing_conserves_energy() {
    let mut model = panda_model_edited(|xml| {
        xml.replace(r#"damping="1""#, r#"damping="0""#)
            .replace(r#" limited="true""#, r#" limited="false""#)
    });
    for f in model.dof_frictionloss_mut() {
        *f = 0.0;
    }
    assert!(model.dof_damping().iter().all(|&d| d == 0.0));
    model.set_integrator(Integrator::Rk4).expect("RK4");
    model.set_energy_enabled(true);
    let mut plant = MujocoPlant::new(Arc::new(model)).expect("plant");
    plant
        .set_state(
            &[0.3, -0.4, 0.2, -1.9, 0.3, 1.2, 0.5],
            &[0.5, 0.0, -0.5, 0.0, 0.8, 0.0, 0.0],
        )
        .expect("state");
    plant.apply_torques(&[0.0; 7]).expect("zero torques");
    let energy = |plant: &mut MujocoPlant| {
        let (p, k) = plant.data_mut().energy().expect("energy");
        (p + k, k)
    };
    let (e0, _) = energy(&mut plant);
    let (mut worst, mut peak_kinetic) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        plant.step().expect("step");
        let (e, k) = energy(&mut plant);
        worst = worst.max((e - e0).abs());
        peak_kinetic = peak_kinetic.max(k);
    }
    assert!(
        peak_kinetic > 1.0,
        "the arm really swings (peak kinetic energy {peak_kinetic} J)"
    );
    // Relative to the total energy and, more strictly, to the energy that changed form.
    assert!(worst / e0.abs() < 1e-3, "drift {worst} J of {e0} J");
    assert!(
        worst / peak_kinetic < 1e-3,
        "drift {worst} J against a peak kinetic {peak_kinetic} J"
    );
}

/// The Lyapunov probe's ½rᵀMr from MuJoCo's own mass matrix (`Plant::kinetic_energy`, after
/// the first half of a step) equals the kinetic energy by the URDF chain with the plant's true
/// φ, armature included, on random states and after a payload is welded on. Before the step's
/// first half has run at a state, the plant offers none (its `qM` would be another state's).
#[test]
fn the_plants_kinetic_energy_from_its_own_mass_matrix_is_the_chains_with_the_true_parameters() {
    use mjharness::plant::Payload;
    use nalgebra::Vector3;
    let chain = crate::common::panda_chain();
    let mut plant = MujocoPlant::new(panda_model()).expect("panda");
    let mut rng = Lcg::new(41);
    let compare = |plant: &mut MujocoPlant, rng: &mut Lcg| {
        let q = random_configuration(plant.model(), rng);
        let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let x: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let phi = plant.true_parameters(&chain).expect("true φ");
        plant.set_state(&q, &qd).expect("state");
        assert_eq!(
            plant.kinetic_energy(&x),
            None,
            "qM is not yet of this state"
        );
        plant.end_effector_pose().expect("first half of the step");
        let ours = plant.kinetic_energy(&x).expect("qM of this state");
        let chains = chain.kinetic_energy(&q, &x, &phi);
        assert!(
            (ours - chains).abs() <= 1e-10 * chains.abs(),
            "MuJoCo's ½xᵀMx {ours} against the chain's {chains}"
        );
    };
    for _ in 0..100 {
        compare(&mut plant, &mut rng);
    }
    plant.end_effector_pose().expect("first half of the step");
    plant
        .attach_payload(&Payload {
            mass: 2.5,
            com: Vector3::new(0.01, -0.02, 0.05),
            inertia: Vector3::new(0.01, 0.02, 0.015),
        })
        .expect("payload");
    assert_eq!(plant.kinetic_energy(&[1.0; 7]), None, "the model changed");
    for _ in 0..100 {
        compare(&mut plant, &mut rng);
    }
}
