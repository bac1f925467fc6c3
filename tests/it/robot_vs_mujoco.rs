//! The controller's URDF model against MuJoCo's own computations on the same arm.

use std::sync::Arc;

use crate::common::{
    Lcg, max_abs_diff, panda_chain, panda_model, panda_model_edited, random_configuration,
    true_parameters,
};
use mjharness::mujoco::{Data, Model, ObjectKind};
use mjharness::robot::Chain;
use mjharness::robot::smallest_singular_value;
use nalgebra::DMatrix;

/// Tip pose and Jacobian of the chain and of MuJoCo's `flange` site agree on random
/// configurations.
fn assert_kinematics_match(chain: &Chain, model: Arc<Model>, samples: usize, seed: u64) {
    let site = model.id(ObjectKind::Site, "flange").expect("flange site");
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = Lcg::new(seed);
    let n = chain.dof();
    let mut worst = [0.0f64; 3];
    for _ in 0..samples {
        let q = random_configuration(&model, &mut rng);
        data.qpos_mut().copy_from_slice(&q);
        data.kinematics().expect("kinematics");
        let kin = chain.kinematics(&q);
        let p = data.site_position(site).expect("site");
        let r = data.site_rotation(site).expect("site");
        let (jacp, jacr) = data.site_jacobian(site).expect("jacobian");
        let ours_r: Vec<f64> = (0..9).map(|k| kin.tip_rotation[(k / 3, k % 3)]).collect();
        let ours_j: Vec<f64> = (0..6 * n).map(|k| kin.jacobian[(k / n, k % n)]).collect();
        let theirs_j: Vec<f64> = jacp.iter().chain(&jacr).copied().collect();
        worst[0] = worst[0].max(max_abs_diff(kin.tip_position.as_slice(), &p));
        worst[1] = worst[1].max(max_abs_diff(&ours_r, &r));
        worst[2] = worst[2].max(max_abs_diff(&ours_j, &theirs_j));
    }
    assert!(
        worst.iter().all(|&w| w <= 1e-10),
        "position, rotation, Jacobian deviations {worst:?}"
    );
}

#[test]
fn forward_kinematics_and_jacobian_match_mj_jac_site() {
    assert_kinematics_match(&panda_chain(), panda_model(), 1000, 1);
}

/// The plant with no constraint rows (no frictionloss, no joint limits), so that MuJoCo's inverse
/// dynamics is the rigid-body one plus damping.
fn unconstrained_panda() -> Arc<Model> {
    let mut model =
        panda_model_edited(|xml| xml.replace(r#" limited="true""#, r#" limited="false""#));
    model.dof_frictionloss_mut().fill(0.0);
    Arc::new(model)
}

#[test]
fn mass_matrix_with_the_true_parameters_matches_mj_full_m() {
    let model = panda_model();
    let chain = panda_chain();
    let phi = true_parameters(&model);
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = Lcg::new(2);
    for _ in 0..200 {
        let q = random_configuration(&model, &mut rng);
        data.qpos_mut().copy_from_slice(&q);
        data.forward().expect("forward");
        let theirs = DMatrix::from_row_slice(7, 7, &data.full_mass_matrix());
        let ours = chain.mass_matrix(&q, &phi);
        let rel = (&ours - &theirs).norm() / theirs.norm();
        assert!(rel <= 1e-9, "relative mass-matrix deviation {rel}");
        assert!(
            (&ours - ours.transpose()).norm() <= 1e-12 * ours.norm(),
            "M symmetric"
        );
        assert!(ours.clone().cholesky().is_some(), "M positive definite");
    }
}

#[test]
fn regressor_with_the_true_parameters_matches_mj_inverse() {
    let model = unconstrained_panda();
    let chain = panda_chain();
    let phi = true_parameters(&model);
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = Lcg::new(3);
    for _ in 0..200 {
        let q = random_configuration(&model, &mut rng);
        let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let qdd: Vec<f64> = (0..7).map(|_| rng.uniform(-5.0, 5.0)).collect();
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(&qd);
        data.qacc_mut().copy_from_slice(&qdd);
        data.inverse().expect("inverse");
        let theirs = data.qfrc_inverse().to_vec();
        let ours = chain.regressor(&q, &qd, &qd, &qdd) * &phi;
        let scale = theirs.iter().map(|x| x.abs()).fold(1.0, f64::max);
        let rel = max_abs_diff(ours.as_slice(), &theirs) / scale;
        assert!(rel <= 1e-9, "Y(θ, θ̇, θ̇, θ̈)φ vs mj_inverse: relative {rel}");
        // The direct Newton–Euler evaluation with φ agrees as well.
        let direct = chain.inverse_dynamics(&q, &qd, &qd, &qdd, &phi);
        assert!(max_abs_diff(direct.as_slice(), &theirs) / scale <= 1e-9);
    }
}

/// models/panda.urdf's nominal inertias are the identified values models/panda.xml was written
/// from, up to MuJoCo's diagonalisation of `fullinertia` (its eigen-solver reproduces the tensor
/// to about 1e-7 relative).
#[test]
fn the_urdf_nominal_inertias_are_the_plants() {
    let nominal = panda_chain().nominal_parameters();
    let truth = true_parameters(&panda_model());
    for i in 0..7 {
        let block = |phi: &nalgebra::DVector<f64>| phi.as_slice()[12 * i..12 * i + 10].to_vec();
        let scale = block(&truth).iter().map(|x| x.abs()).fold(0.0, f64::max);
        let rel = max_abs_diff(&block(&nominal), &block(&truth)) / scale;
        assert!(rel <= 1e-6, "link {}: relative deviation {rel}", i + 1);
    }
}

#[test]
fn coriolis_and_gravity_terms_match_mj_rne() {
    let model = unconstrained_panda();
    let chain = panda_chain();
    let phi = true_parameters(&model);
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = Lcg::new(4);
    for _ in 0..200 {
        let q = random_configuration(&model, &mut rng);
        let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().fill(0.0);
        data.forward().expect("forward");
        let gravity = data.rne(false).expect("rne");
        data.qvel_mut().copy_from_slice(&qd);
        data.forward().expect("forward");
        let bias = data.rne(false).expect("rne");
        let coriolis: Vec<f64> = bias.iter().zip(&gravity).map(|(b, g)| b - g).collect();

        let ours_g = chain.gravity_torque(&q, &phi);
        let ours_c =
            chain.coriolis_matrix(&q, &qd, &phi) * nalgebra::DVector::from_column_slice(&qd);
        let scale_g = gravity.iter().map(|x| x.abs()).fold(1.0, f64::max);
        let scale_c = coriolis.iter().map(|x| x.abs()).fold(1e-3, f64::max);
        assert!(
            max_abs_diff(ours_g.as_slice(), &gravity) / scale_g <= 1e-9,
            "G"
        );
        assert!(
            max_abs_diff(ours_c.as_slice(), &coriolis) / scale_c <= 1e-9,
            "V_m(θ, θ̇)θ̇ vs RNEA Coriolis: {:?} vs {coriolis:?}",
            ours_c.as_slice()
        );
    }
}

/// The Panda with joint 7 frozen: a 6-DOF, non-redundant arm, built from the same two files.
#[test]
fn a_six_joint_arm_matches_mujoco_and_has_no_null_space() {
    let urdf =
        std::fs::read_to_string(crate::common::crate_path("models/panda.urdf")).expect("urdf");
    let frozen = urdf.replace(
        r#"<joint name="joint7" type="revolute">"#,
        r#"<joint name="joint7" type="fixed">"#,
    );
    let chain =
        mjharness::robot::chain_from_urdf_str("panda6.urdf", &frozen, None).expect("6-DOF chain");
    assert_eq!(chain.dof(), 6);
    let model = Arc::new(panda_model_edited(|xml| {
        xml.replace(
            r#"<joint name="joint7" range="-2.8973 2.8973" frictionloss="0.2824"/>"#,
            "",
        )
        .replace(
            r#"<motor name="motor7" joint="joint7" ctrlrange="-12 12"/>"#,
            "",
        )
    }));
    assert_eq!(model.nv(), 6);
    assert_kinematics_match(&chain, model.clone(), 300, 5);

    // Link 7's inertia is folded into link 6: the mass matrix still matches MuJoCo's, whose
    // frozen body 7 rides on body 6. The comparison uses the URDF's nominal inertias, which are
    // the numbers the MJCF was written from; MuJoCo's compiler diagonalises each `fullinertia`
    // (body_inertia, body_iquat), which reproduces them only to ~1e-7 relative per link.
    let phi = chain.nominal_parameters();
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = Lcg::new(6);
    let q = random_configuration(&model, &mut rng);
    data.qpos_mut().copy_from_slice(&q);
    data.forward().expect("forward");
    let theirs = DMatrix::from_row_slice(6, 6, &data.full_mass_matrix());
    let mut with_armature = chain.clone();
    with_armature.set_nominal_armature(&[0.1; 6]);
    let ours = with_armature.mass_matrix(&q, &with_armature.nominal_parameters());
    let rel = (&ours - &theirs).norm() / theirs.norm();
    assert!(rel <= 1e-6, "relative deviation {rel}\n{ours}\n{theirs}");
    assert_eq!(phi.len(), 72);

    // A square J has no null space wherever it is regular: N = I − J⁺J = 0. The check is made
    // where J⁺ is accurate to 1e-10 (σ_min(J) ≥ 1e-2, inside Remark 1's regime), not at the
    // near-singular draw above (σ_min ≈ 6e-4).
    let q = std::iter::repeat_with(|| random_configuration(&model, &mut rng))
        .find(|q| smallest_singular_value(&chain.kinematics(q).jacobian) >= 1e-2)
        .expect("a regular configuration");
    let kin = chain.kinematics(&q);
    let pinv = mjharness::robot::pseudo_inverse(&kin.jacobian).expect("regular");
    let projector = mjharness::robot::null_space_projector(&kin.jacobian, &pinv);
    assert!(
        projector.norm() <= 1e-10,
        "‖N‖ = {} for a square J",
        projector.norm()
    );
}

/// On 4.x an actuator carries its own rotor inertia and damping (`armature`, `damping`), which
/// MuJoCo reflects into the joint through the gear squared. The plant's truth includes them: M
/// from the true φ is `mj_fullM` and the viscous term is MuJoCo's passive force, for the model's
/// own geared motor and for a geared position servo converted to a torque motor (which keeps
/// what it adds to the arm).
#[test]
fn on_4_x_the_true_parameters_include_the_actuators_own_armature_and_damping() {
    if !crate::common::on_engine(4, "actuator armature and damping") {
        return;
    }
    use mjharness::mujoco::{ActuatorMode, EndEffectorName, MujocoPlant, PlantOptions};
    let chain = panda_chain();
    let cases = [
        (
            r#"<motor name="motor1" joint="joint1" ctrlrange="-43.5 43.5" gear="2" armature="0.3" damping="2"/>"#,
            ActuatorMode::AsModelled,
        ),
        (
            r#"<position name="motor1" joint="joint1" kp="100" gear="2" ctrlrange="-2.8 2.8" forcerange="-43.5 43.5" armature="0.3" damping="2"/>"#,
            ActuatorMode::Torque,
        ),
    ];
    for (actuator, actuators) in cases {
        let model = panda_model_edited(|xml| {
            xml.replace(
                r#"<motor name="motor1" joint="joint1" ctrlrange="-87 87"/>"#,
                actuator,
            )
        });
        let options = PlantOptions {
            end_effector: EndEffectorName::Site("flange".into()),
            actuators,
            torque_limits: None,
        };
        let mut plant = MujocoPlant::with_options(model, &options).expect("plant");
        let phi = mjharness::mujoco::true_parameters(&mut plant, &chain).expect("truth");
        assert!(
            (phi[11] - (0.1 + 4.0 * 0.3)).abs() < 1e-12,
            "joint1's armature {}",
            phi[11]
        );
        let model = plant.model().clone();
        let mut data = Data::new(model.clone()).expect("data");
        let mut rng = Lcg::new(7);
        for _ in 0..50 {
            let q = random_configuration(&model, &mut rng);
            data.qpos_mut().copy_from_slice(&q);
            data.qvel_mut().fill(0.0);
            data.qvel_mut()[0] = 1.5;
            data.forward().expect("forward");
            let theirs = DMatrix::from_row_slice(7, 7, &data.full_mass_matrix());
            let ours = chain.mass_matrix(&q, &phi);
            let rel = (&ours - &theirs).norm() / theirs.norm();
            assert!(
                rel <= 1e-9,
                "{actuator}: relative mass-matrix deviation {rel}"
            );
            // Viscous alone at joint 1 (no frictionloss constraint rows in qfrc_passive).
            assert!(
                (data.qfrc_passive()[0] + phi[10] * 1.5).abs() < 1e-9,
                "{actuator}: passive {} vs −F_d θ̇ = {}",
                data.qfrc_passive()[0],
                -phi[10] * 1.5
            );
        }
    }
}
