//! Bringing your own robot: a model pair in the shape of the published ones (MuJoCo Menagerie's
//! `panda.xml`, franka_description's `panda.urdf`, in `fixtures/franka/`) loads, checks and runs
//! from a scenario file alone, and the reductions on both sides are checked against MuJoCo.

use std::path::{Path, PathBuf};

use mjharness::mujoco::{
    ActuatorMode, Data, EndEffectorName, Integrator, Model, MujocoPlant, PlantOptions,
};
use mjharness::plant::Plant;
use mjharness::robot::{JointLocks, chain_from_urdf_file_locked};
use nalgebra::DMatrix;

use crate::common::{crate_path, mjharness_in};

/// Gripper opening (each finger, m) the fixtures' keyframe and servo hold.
const OPEN: f64 = 0.04;

/// The arm's angles in the fixture's "home" keyframe, as Menagerie writes them (rounded π/2, π/4).
#[allow(clippy::approx_constant)]
const HOME: [f64; 7] = [0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853];

/// A binary STL of the axis-aligned box [lo, hi], outward-facing triangles.
fn box_stl(lo: [f32; 3], hi: [f32; 3]) -> Vec<u8> {
    let (vertices, faces) = box_mesh(lo, hi);
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for face in faces {
        out.extend_from_slice(&[0u8; 12]); // normal: MuJoCo computes its own
        for &v in &face {
            for x in vertices[v] {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0u8; 2]);
    }
    out
}

/// A Wavefront OBJ of the axis-aligned box [lo, hi].
fn box_obj(lo: [f32; 3], hi: [f32; 3]) -> String {
    let (vertices, faces) = box_mesh(lo, hi);
    let mut out = String::new();
    for v in vertices {
        out.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    for f in faces {
        out.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    out
}

/// The 8 corners and 12 counter-clockwise (seen from outside) triangles of a box.
fn box_mesh(lo: [f32; 3], hi: [f32; 3]) -> (Vec<[f32; 3]>, Vec<[usize; 3]>) {
    let corner = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let vertices = (0..8).map(corner).collect();
    let quads = [
        [0, 2, 3, 1], // z = lo
        [4, 5, 7, 6], // z = hi
        [0, 1, 5, 4], // y = lo
        [2, 6, 7, 3], // y = hi
        [0, 4, 6, 2], // x = lo
        [1, 3, 7, 5], // x = hi
    ];
    let faces = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (vertices, faces)
}

/// The fixtures copied into a fresh folder, with the meshes the MJCF reads written beside them.
pub fn franka_pair() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let fixtures = crate_path("tests/it/fixtures/franka");
    for entry in std::fs::read_dir(&fixtures).expect("fixtures") {
        let path = entry.expect("entry").path();
        let name = path.file_name().expect("file name");
        std::fs::copy(&path, dir.path().join(name)).expect("copy fixture");
    }
    let assets = dir.path().join("assets");
    std::fs::create_dir(&assets).expect("assets folder");
    std::fs::write(
        assets.join("hand.stl"),
        box_stl([-0.025, -0.1, 0.0], [0.025, 0.1, 0.066]),
    )
    .expect("hand.stl");
    std::fs::write(
        assets.join("finger.obj"),
        box_obj([-0.01, 0.0, 0.0], [0.01, 0.02, 0.05]),
    )
    .expect("finger.obj");
    dir
}

fn mjcf(dir: &Path) -> PathBuf {
    dir.join("panda.xml")
}

fn gripper_model(dir: &Path) -> Model {
    Model::from_file_with_integrator(&mjcf(dir), Integrator::Implicit).expect("fixture MJCF")
}

fn locks_open() -> JointLocks {
    [("panda_finger_joint1".to_string(), OPEN)]
        .into_iter()
        .collect()
}

#[test]
fn implicitfast_is_named_with_its_line_and_the_integrators_there_are() {
    if !crate::common::on_engine(2, "2.2.2 has no implicitfast; 4.x reads it") {
        return;
    }
    let dir = franka_pair();
    let err = Model::from_file(&mjcf(dir.path()))
        .err()
        .expect("2.2.2 cannot parse implicitfast")
        .to_string();
    let line = std::fs::read_to_string(mjcf(dir.path()))
        .expect("fixture")
        .lines()
        .position(|l| l.contains("<option"))
        .expect("the option line")
        + 1;
    for expected in [
        "panda.xml",
        &format!("line {line}:"),
        "integrator=\"implicitfast\"",
        "Euler, RK4 and implicit",
        "[plant] integrator",
    ] {
        assert!(err.contains(expected), "{err:?} lacks {expected:?}");
    }
    // With an integrator chosen, the file loads unchanged (meshes from beside it).
    let model = gripper_model(dir.path());
    assert_eq!(model.integrator(), Some(Integrator::Implicit));
    assert_eq!(model.nmesh(), 2);
    assert!(
        std::fs::read_to_string(mjcf(dir.path()))
            .expect("fixture")
            .contains("implicitfast")
    );
}

#[test]
fn the_arm_is_the_hinge_chain_to_the_end_effector_and_the_gripper_keeps_its_servo() {
    let dir = franka_pair();
    let options = |actuators| PlantOptions {
        end_effector: EndEffectorName::Body("hand".into()),
        actuators,
        torque_limits: None,
    };
    let refused = MujocoPlant::with_options(
        gripper_model(dir.path()),
        &options(ActuatorMode::AsModelled),
    )
    .err()
    .expect("position servos refused")
    .to_string();
    assert!(
        refused.contains("actuator1") && refused.contains("[plant] actuators = \"torque\""),
        "{refused}"
    );
    let mut plant =
        MujocoPlant::with_options(gripper_model(dir.path()), &options(ActuatorMode::Torque))
            .expect("torque plant");
    assert_eq!(plant.dof(), 7);
    assert_eq!(
        plant.torque_limits(),
        &[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
    plant.reset_to_keyframe("home").expect("home");
    assert_eq!(plant.positions(), &HOME);
    let model = plant.model().clone();
    let gripper = model
        .id(mjharness::mujoco::ObjectKind::Actuator, "actuator8")
        .expect("gripper actuator");
    assert_eq!(plant.data().ctrl()[gripper], 255.0);

    // The torque conversion is exact: the arm's generalised actuator forces are its controls.
    let torques = [10.0, -20.0, 30.5, -40.25, 5.0, -6.0, 11.999];
    plant.apply_torques(&torques).expect("torques");
    plant.data_mut().forward().expect("forward");
    for (j, &dof) in plant.arm().dofs.iter().enumerate() {
        assert_eq!(
            plant.data().qfrc_actuator()[dof],
            plant.data().ctrl()[plant.arm_actuators()[j]]
        );
        assert_eq!(plant.data().qfrc_actuator()[dof], torques[j]);
    }
    // The gripper's servo still drives the fingers through its tendon (the arm, unpowered, falls
    // meanwhile): after a second the fingers are still held open.
    for _ in 0..500 {
        plant.apply_torques(&[0.0; 7]).expect("torques");
        plant.step().expect("step");
    }
    let fingers = [7, 8].map(|adr| plant.data().qpos()[adr]);
    for f in fingers {
        assert!((f - OPEN).abs() < 2e-3, "finger at {f}");
    }
}

/// The URDF reduced (fingers locked open, hand and fingers merged into link 7) has the dynamics
/// MuJoCo computes for the same robot with the fingers welded open.
#[test]
fn the_locked_and_merged_urdf_matches_mujoco_on_the_welded_robot() {
    let dir = franka_pair();
    let text = std::fs::read_to_string(mjcf(dir.path())).expect("fixture");
    let welded = text
        .replace(r#"<joint name="finger_joint1" class="finger"/>"#, "")
        .replace(r#"<joint name="finger_joint2" class="finger"/>"#, "")
        .replace(
            r#"<body name="left_finger" pos="0 0 0.0584">"#,
            &format!(r#"<body name="left_finger" pos="0 {OPEN} 0.0584">"#),
        )
        .replace(
            r#"<body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">"#,
            &format!(r#"<body name="right_finger" pos="0 -{OPEN} 0.0584" quat="0 0 0 1">"#),
        );
    let cut = |s: String, from: &str, to: &str| {
        let a = s.find(from).expect(from);
        let b = s.find(to).expect(to) + to.len();
        format!("{}{}", &s[..a], &s[b..])
    };
    let welded = cut(welded, "<tendon>", "</equality>");
    let welded = cut(welded, "<actuator>", "</keyframe>").replace("implicitfast", "implicit");
    let path = dir.path().join("welded.xml");
    std::fs::write(&path, welded).expect("welded MJCF");
    let model = std::sync::Arc::new(Model::from_file(&path).expect("welded loads"));
    assert_eq!(model.nv(), 7);

    let mut chain = chain_from_urdf_file_locked(
        &dir.path().join("panda.urdf"),
        Some("panda_hand"),
        &locks_open(),
    )
    .expect("chain");
    chain.set_nominal_armature(&[0.1; 7]);
    let locked: Vec<(&str, f64)> = chain
        .locked_joints()
        .iter()
        .map(|j| (j.name.as_str(), j.value))
        .collect();
    assert_eq!(
        locked,
        [("panda_finger_joint1", OPEN), ("panda_finger_joint2", OPEN)]
    );
    let phi = chain.nominal_parameters();
    let mut data = Data::new(model.clone()).expect("data");
    let mut rng = crate::common::Lcg::new(10);
    let mut worst_m: f64 = 0.0;
    let mut worst_tau: f64 = 0.0;
    for _ in 0..20 {
        let q = crate::common::random_configuration(&model, &mut rng);
        let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let qdd: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        data.qpos_mut().copy_from_slice(&q);
        data.qvel_mut().copy_from_slice(&qd);
        data.forward().expect("forward");
        let m_mujoco = DMatrix::from_row_slice(7, 7, &data.full_mass_matrix());
        let m_chain = chain.mass_matrix(&q, &phi);
        worst_m = worst_m.max((m_mujoco - m_chain).amax());
        data.qacc_mut().copy_from_slice(&qdd);
        data.inverse().expect("inverse");
        let tau = chain.regressor(&q, &qd, &qd, &qdd) * &phi;
        worst_tau = worst_tau.max(crate::common::max_abs_diff(
            data.qfrc_inverse(),
            tau.as_slice(),
        ));
    }
    // The MJCF writes the hand's −45° as Menagerie does, quat 0.9238795 (35 nrad off), which
    // turns the hand's and fingers' inertia by as much: agreement is to that level.
    assert!(worst_m < 1e-7, "M differs by {worst_m:e}");
    assert!(
        worst_tau < 1e-6,
        "inverse dynamics differ by {worst_tau:e} N·m"
    );
    // Locked at the default (closed) the fingers sit 4 cm nearer the axis: the model differs.
    let closed = chain_from_urdf_file_locked(
        &dir.path().join("panda.urdf"),
        Some("panda_hand"),
        &JointLocks::new(),
    )
    .expect("chain");
    let q = [0.1, -0.3, 0.2, -2.0, 0.1, 1.7, 0.3];
    let gap = (closed.mass_matrix(&q, &closed.nominal_parameters())
        - chain.mass_matrix(&q, &chain.nominal_parameters()))
    .amax();
    assert!(gap > 1e-5, "closed fingers change M by only {gap:e}");
}

#[test]
fn check_model_accepts_the_pair_and_lists_what_it_locked_and_merged() {
    let dir = franka_pair();
    let args = [
        "check-model",
        "--mjcf",
        "panda.xml",
        "--integrator",
        "implicit",
        "--body",
        "hand",
        "--keyframe",
        "home",
        "--urdf",
        "panda.urdf",
        "--tip",
        "panda_hand",
        "--lock",
        "panda_finger_joint1=0.04",
    ];
    let out = mjharness_in(dir.path(), &args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for expected in [
        "panda_finger_joint1      prismatic  at    0.0400 m   (given)",
        "panda_finger_joint2      prismatic  at    0.0400 m   (mimics panda_finger_joint1)",
        "panda_hand               → panda_link7",
        "panda_leftfinger         → panda_link7",
        "(body hand)",
        "same kinematics",
    ] {
        assert!(text.contains(expected), "{text} lacks {expected:?}");
    }
    // With the fingers where the keyframe holds them, the merged link 7 is MuJoCo's link 7 with
    // hand and fingers: its inertia row shows a difference at rounding level only.
    let link7 = text
        .lines()
        .find(|l| l.trim_start().starts_with("panda_link7 "))
        .expect("link 7 inertia row");
    let difference: f64 = link7
        .split_whitespace()
        .last()
        .and_then(|x| x.parse().ok())
        .expect("number");
    assert!(difference < 1e-9, "{link7}");
    // Without the file's integrator replaced, 2.2.2 cannot read it, and says why (4.x reads it).
    if crate::common::on_engine(2, "check-model on the file's own implicitfast") {
        let out = mjharness_in(dir.path(), &args[..3]);
        assert_eq!(out.status.code(), Some(2));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--integrator")
                || String::from_utf8_lossy(&out.stderr).contains("[plant] integrator")
        );
    }
}

/// The default circle on the published-shape pair, from its scenario file alone: the arm's
/// servos become torque motors, the gripper keeps its servo and stays open, the controller sees
/// seven joints, and the recording draws the meshes (visual group only).
#[test]
fn the_default_circle_passes_on_the_published_shape_pair() {
    let dir = franka_pair();
    let out = mjharness_in(
        dir.path(),
        &["run", "circle.toml", "--out", "out", "--quiet"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).expect("summary"),
    )
    .expect("json");
    let report = &summary["report"];
    assert_eq!(report["passed"], true);
    assert_eq!(report["final_q"].as_array().map(Vec::len), Some(7));
    // The plant's truth (hand and fingers as MuJoCo holds them) is the URDF's reduction at the
    // fingers' lock: link 7's mass with hand and both fingers.
    let mass7 = report["true_phi"][12 * 6]
        .as_f64()
        .expect("true link-7 mass");
    assert!(
        (mass7 - (0.735522 + 0.73 + 2.0 * 0.015)).abs() < 1e-12,
        "{mass7}"
    );

    let rrd = mjharness::record::read_rrd(&dir.path().join("out/franka-circle.rrd")).expect("rrd");
    let components = |entity: &str| rrd.components.get(entity).cloned().unwrap_or_default();
    let hand = components("/world/arm/hand/geom12");
    for expected in [
        "Mesh3D:vertex_positions",
        "Mesh3D:triangle_indices",
        "Mesh3D:vertex_normals",
    ] {
        assert!(
            hand.contains(expected),
            "hand geom lacks {expected}: {hand:?}"
        );
    }
    assert!(components("/world/arm/left_finger/geom14").contains("Mesh3D:vertex_positions"));
    // The collision copies (group 3) are not drawn over the visual ones.
    assert!(
        !rrd.rows.contains_key("/world/arm/hand/geom13"),
        "{:?}",
        rrd.rows.keys()
    );
}

/// `actuators = "torque"` also converts an arm actuator with activation dynamics, and leaves the
/// activation of the actuators after it (MuJoCo 2.2.2 finds an activation slot by counting) in
/// place: a filtered servo on a side joint still integrates its own activation.
#[test]
fn the_torque_conversion_drops_activation_dynamics_and_leaves_other_activations_alone() {
    let xml = r#"<mujoco><compiler angle="radian" autolimits="true"/><option timestep="0.001"/>
        <worldbody>
        <body name="a"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j1" axis="0 0 1"/>
        <body name="b" pos="0 0 0.3"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j2" axis="0 1 0"/><site name="tip" pos="0 0 0.2"/></body></body>
        <body name="c" pos="1 0 0"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="side" type="slide" axis="1 0 0" damping="5"/></body></worldbody>
        <actuator>
          <motor name="m2" joint="j2" ctrlrange="-5 5"/>
          <general name="filtered" joint="j1" dyntype="filter" dynprm="0.05" gainprm="3" gear="2"
            forcerange="-4 4"/>
          <general name="side_servo" joint="side" dyntype="filter" dynprm="0.05" gainprm="10"
            biastype="affine" biasprm="0 -10 0"/>
        </actuator></mujoco>"#;
    let model = Model::from_xml_str("filtered.xml", xml).expect("loads");
    let options = PlantOptions {
        end_effector: EndEffectorName::Site("tip".into()),
        actuators: ActuatorMode::Torque,
        torque_limits: None,
    };
    let mut plant = MujocoPlant::with_options(model, &options).expect("plant");
    // Force range ±4 times gear 2: the converted motor's torque limit is 8 N·m.
    assert_eq!(plant.torque_limits(), &[8.0, 5.0]);
    plant
        .set_other_control("side_servo", 0.3)
        .expect("side ctrl");
    for step in 0..2000 {
        let torques = [7.5 * (step as f64 * 0.01).sin(), 0.5];
        plant.apply_torques(&torques).expect("torques");
        plant.data_mut().forward().expect("forward");
        let dof = plant.arm().dofs[0];
        assert_eq!(plant.data().qfrc_actuator()[dof], torques[0]);
        plant.step().expect("step");
    }
    let side = plant.data().qpos()[2];
    assert!(
        (side - 0.3).abs() < 0.02,
        "the side servo's activation drove it to {side}"
    );
}
