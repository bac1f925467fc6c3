//! Loading models: the plant files, and bad input that must come back as a clear error.

use std::process::Command;

use crate::common::{crate_path, panda_model};
use mjharness::models::{BUILTIN_PANDA, PANDA_MJCF};
use mjharness::mujoco::{Model, MujocoError, MujocoPlant};
use mjharness::plant::Plant;

/// Sum of the link masses 0..7 in panda-facts.md (Gaz et al. 2019).
const PANDA_TOTAL_MASS: f64 =
    0.629769 + 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522;

#[test]
fn file_and_embedded_panda_load_with_the_published_masses() {
    let from_file = panda_model();
    let embedded = Model::from_xml_str(BUILTIN_PANDA, PANDA_MJCF).expect("embedded panda loads");
    for model in [&*from_file, &embedded] {
        assert_eq!((model.nq(), model.nv(), model.nu()), (7, 7, 7));
        let total: f64 = model.body_mass().iter().sum();
        assert!(
            (total - PANDA_TOTAL_MASS).abs() < 1e-9,
            "{}: total mass {total} != {PANDA_TOTAL_MASS}",
            model.source_name()
        );
        assert_eq!(model.timestep(), 0.001);
        assert!(model.dof_armature().iter().all(|&a| a == 0.1));
    }
    let plant = MujocoPlant::new(from_file).expect("the panda is a valid plant");
    assert_eq!(
        plant.torque_limits(),
        &[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
}

fn load_error(path: &std::path::Path) -> (String, String) {
    match Model::from_file(path) {
        Err(MujocoError::Load {
            source_name,
            message,
        }) => (source_name, message),
        Err(other) => panic!("expected a load error, got {other}"),
        Ok(_) => panic!("{} should not load", path.display()),
    }
}

#[test]
fn bad_files_return_errors_naming_the_file_and_mujocos_message() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cases = [
        (
            "malformed.xml",
            "<mujoco><worldbody><body></worldbody></mujoco>",
            "XML",
        ),
        (
            "bad-attribute.xml",
            r#"<mujoco><worldbody><body><joint type="hinge" stiffnes="3"/><geom size="0.1"/></body></worldbody></mujoco>"#,
            "stiffnes",
        ),
        (
            "bad-mass.xml",
            r#"<mujoco><worldbody><body><inertial pos="0 0 0" mass="-1" diaginertia="1 1 1"/><joint/></body></worldbody></mujoco>"#,
            "mass",
        ),
    ];
    for (name, text, expected) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).expect("write model");
        let (source, message) = load_error(&path);
        assert!(source.ends_with(name), "error names {source}, not {name}");
        assert!(
            message.to_lowercase().contains(&expected.to_lowercase()),
            "{name}: MuJoCo's message {message:?} should mention {expected:?}"
        );
        let shown = Model::from_file(&path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(shown.contains(name) && shown.contains(&message));
    }
    let missing = dir.path().join("missing.xml");
    let (source, message) = load_error(&missing);
    assert!(source.ends_with("missing.xml") && message.contains("no such file"));
}

#[test]
fn the_cli_reports_bad_models_with_exit_code_2_and_never_waits_on_stdin() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("broken.xml");
    std::fs::write(&path, "<mujoco><worldbody>").expect("write model");
    let out = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args(["info", path.to_str().expect("utf-8 path")])
        .stdin(std::process::Stdio::piped()) // an open, never-written stdin: a wait would hang
        .output()
        .expect("run mjharness");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("broken.xml"), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
}

#[test]
fn the_cli_summarises_a_model() {
    let out = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "info",
            crate_path("models/panda.xml").to_str().expect("utf-8 path"),
        ])
        .output()
        .expect("run mjharness");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for expected in [
        "joint4",
        "[-3.0718, -0.0698]",
        "total mass 16.691901 kg",
        "motor7",
        "Euler",
    ] {
        assert!(
            text.contains(expected),
            "info output lacks {expected:?}:\n{text}"
        );
    }
}

/// Joints and actuators off the arm (a passive second chain here) are simulated as modelled; the
/// arm is the hinge chain to the end-effector frame.
#[test]
fn joints_off_the_arm_are_simulated_and_never_part_of_it() {
    let xml = r#"<mujoco><compiler angle="radian" autolimits="true"/><option timestep="0.001"/><worldbody>
        <body name="a"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <body name="b" pos="0 0 0.3"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j2" type="hinge" axis="0 1 0"/><site name="tip" pos="0 0 0.2"/></body></body>
        <body name="c" pos="1 0 0"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="swing" type="slide" axis="1 0 0" damping="5"/></body></worldbody>
        <actuator><motor name="m1" joint="j1" ctrlrange="-5 5"/><motor joint="j2" ctrlrange="-5 5"/>
        <position name="servo" joint="swing" kp="10"/></actuator></mujoco>"#;
    let model = Model::from_xml_str("side-chain.xml", xml).expect("loads");
    let options = mjharness::mujoco::PlantOptions {
        end_effector: mjharness::mujoco::EndEffectorName::Site("tip".into()),
        actuators: mjharness::mujoco::ActuatorMode::AsModelled,
        torque_limits: None,
    };
    let mut plant = MujocoPlant::with_options(model, &options).expect("an arm with a side chain");
    assert_eq!(plant.dof(), 2);
    assert_eq!(plant.arm().qpos, vec![0, 1]);
    plant.set_other_control("servo", 0.2).expect("servo ctrl");
    let refused = plant
        .set_other_control("m1", 1.0)
        .expect_err("the arm's own motor")
        .to_string();
    assert!(refused.contains("drives arm joint j1"), "{refused}");
    for _ in 0..3000 {
        plant.apply_torques(&[0.0, 0.0]).expect("torques");
        plant.step().expect("step");
    }
    // The servo drove the side chain towards its target; the arm's state excludes it.
    let swing = plant.data().qpos()[2];
    assert!((swing - 0.2).abs() < 0.05, "side chain at {swing}");
    assert_eq!(plant.positions().len(), 2);
}

/// Models MuJoCo accepts but a torque-controlled serial arm is not.
#[test]
fn the_plant_refuses_models_that_are_not_torque_driven_serial_arms() {
    let arm = |joint: &str, actuator: &str, extra: &str| {
        format!(
            r#"<mujoco><compiler angle="radian"/><option timestep="0.001"/><worldbody>
               <body name="a"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>{joint}
               <body name="b" pos="0 0 0.3"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
               <joint name="j2" type="hinge" axis="0 1 0"/></body></body>{extra}</worldbody>
               <actuator>{actuator}<motor joint="j2" ctrlrange="-5 5" ctrllimited="true"/></actuator></mujoco>"#
        )
    };
    let hinge = r#"<joint name="j1" type="hinge" axis="0 0 1"/>"#;
    let motor = r#"<motor joint="j1" ctrlrange="-5 5" ctrllimited="true"/>"#;
    let second_chain = r#"<body name="c"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j3" type="hinge"/></body>"#;
    let cases = [
        (
            "free joint",
            arm(r#"<freejoint name="j1"/>"#, "", ""),
            "hinge",
        ),
        (
            "slide joint",
            arm(r#"<joint name="j1" type="slide"/>"#, motor, ""),
            "slide",
        ),
        (
            "no actuators",
            arm(hinge, "", "").replace(
                r#"<motor joint="j2" ctrlrange="-5 5" ctrllimited="true"/>"#,
                "",
            ),
            "has no actuator",
        ),
        (
            "position servo",
            arm(
                hinge,
                r#"<position joint="j1" kp="10" ctrlrange="-1 1" ctrllimited="true"/>"#,
                "",
            ),
            "servo",
        ),
        (
            "unlimited motor",
            arm(hinge, r#"<motor joint="j1"/>"#, ""),
            "torque limit",
        ),
        (
            "two chains",
            arm(
                hinge,
                &format!("{motor}<motor joint=\"j3\" ctrlrange=\"-5 5\" ctrllimited=\"true\"/>"),
                second_chain,
            ),
            "chain",
        ),
        (
            "second motor on an arm joint",
            arm(
                hinge,
                &format!(
                    "{motor}<motor name=\"extra\" joint=\"j2\" ctrlrange=\"-1 1\" ctrllimited=\"true\"/>"
                ),
                "",
            ),
            "driven by two actuators",
        ),
        (
            "tendon actuator on the arm",
            arm(hinge, motor, "").replace(
                "<actuator>",
                r#"<tendon><fixed name="t"><joint joint="j1" coef="1"/></fixed></tendon>
                   <actuator><motor name="pull" tendon="t" ctrlrange="-1 1" ctrllimited="true"/>"#,
            ),
            "actuator pull moves arm joint j1",
        ),
        (
            "joint equality on the arm",
            arm(hinge, motor, "").replace(
                "<actuator>",
                r#"<equality><joint joint1="j1" joint2="j2"/></equality><actuator>"#,
            ),
            "couples arm joint",
        ),
        (
            "negative timestep",
            arm(hinge, motor, "").replace(r#"timestep="0.001""#, r#"timestep="-0.001""#),
            "timestep",
        ),
    ];
    for (what, xml, expected) in cases {
        let model = Model::from_xml_str(&format!("{what}.xml"), &xml)
            .unwrap_or_else(|e| panic!("{what}: MuJoCo itself should accept this model: {e}"));
        match MujocoPlant::new(std::sync::Arc::new(model)) {
            Err(MujocoError::Unsupported {
                source_name,
                reason,
            }) => {
                assert!(source_name.contains(what));
                assert!(
                    reason.contains(expected),
                    "{what}: reason {reason:?} lacks {expected:?}"
                );
            }
            Err(other) => panic!("{what}: wrong error {other}"),
            Ok(_) => panic!("{what}: accepted as a plant"),
        }
    }
}

/// A geared motor: MuJoCo clamps its force to `forcerange` before the gear, so the joint gets at
/// most forcerange × gear. The plant's limit, its saturation and check-model must all say what
/// MuJoCo delivers.
#[test]
fn a_geared_motors_torque_limit_is_its_force_range_times_its_gear() {
    let xml = PANDA_MJCF.replace(
        r#"<motor name="motor4" joint="joint4" ctrlrange="-87 87"/>"#,
        r#"<motor name="motor4" joint="joint4" gear="0.5" ctrllimited="false" forcelimited="true" forcerange="-87 87"/>"#,
    );
    assert_ne!(xml, PANDA_MJCF, "the edit applies");
    let model = Model::from_xml_str("geared.xml", &xml).expect("loads");
    let mut plant = MujocoPlant::new(std::sync::Arc::new(model)).expect("a plant");
    assert_eq!(
        plant.torque_limits()[3],
        43.5,
        "{:?}",
        plant.torque_limits()
    );
    // What MuJoCo applies to a command far beyond it: the limit, reported as saturated.
    let mut torque = vec![0.0; 7];
    torque[3] = 80.0;
    let saturated = plant.apply_torques(&torque).expect("finite");
    assert!(saturated.contains(3));
    plant.data_mut().forward().expect("forward");
    let delivered = plant.data().qfrc_actuator()[3];
    assert!(
        (delivered - 43.5).abs() < 1e-9,
        "MuJoCo delivers {delivered}"
    );
    // check-model reads the same limit from the file.
    let dir = tempfile::tempdir().expect("temp dir");
    let mjcf = dir.path().join("geared.xml");
    std::fs::write(&mjcf, &xml).expect("write");
    let out = crate::common::mjharness(&[
        "check-model",
        "--mjcf",
        mjcf.to_str().expect("utf-8"),
        "--urdf",
        crate_path("models/panda.urdf").to_str().expect("utf-8"),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    let row = text
        .lines()
        .find(|l| l.contains("joint4") && l.contains("motor4"))
        .unwrap_or_else(|| panic!("joint4's row in\n{text}"));
    assert!(row.contains("43.5"), "{row}");
}

/// Welding a payload mid-run (which recomputes MuJoCo's constants at the reference pose) keeps
/// the whole state: the joints off the arm, their velocities, the actuators' activations and
/// the clock, not only the arm's angles.
#[test]
fn a_payload_leaves_every_joint_where_it_was() {
    let xml = r#"<mujoco><compiler angle="radian" autolimits="true"/><option timestep="0.001"/><worldbody>
        <body name="a"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j1" type="hinge" axis="0 0 1"/>
        <body name="b" pos="0 0 0.3"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="j2" type="hinge" axis="0 1 0"/><site name="tip" pos="0 0 0.2"/></body></body>
        <body name="c" pos="1 0 0"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
        <joint name="swing" type="slide" axis="1 0 0" damping="5"/></body></worldbody>
        <actuator><motor name="m1" joint="j1" ctrlrange="-5 5"/><motor joint="j2" ctrlrange="-5 5"/>
        <general name="servo" joint="swing" dyntype="filter" dynprm="0.05" gainprm="10" biastype="affine" biasprm="0 -10 0"/></actuator></mujoco>"#;
    let model = Model::from_xml_str("side-chain.xml", xml).expect("loads");
    let options = mjharness::mujoco::PlantOptions {
        end_effector: mjharness::mujoco::EndEffectorName::Site("tip".into()),
        actuators: mjharness::mujoco::ActuatorMode::AsModelled,
        torque_limits: None,
    };
    let mut plant = MujocoPlant::with_options(model, &options).expect("an arm with a side chain");
    plant.set_other_control("servo", 0.2).expect("servo ctrl");
    for _ in 0..300 {
        plant.apply_torques(&[0.5, -0.3]).expect("torques");
        plant.step().expect("step");
    }
    let data = plant.data();
    let before = (
        data.qpos().to_vec(),
        data.qvel().to_vec(),
        data.act().to_vec(),
        data.time(),
    );
    assert!(before.0[2].abs() > 1e-3 && before.1[2].abs() > 1e-3 && before.2[0].abs() > 1e-3);
    let payload = mjharness::plant::Payload {
        mass: 0.5,
        com: nalgebra::Vector3::new(0.0, 0.0, 0.05),
        inertia: nalgebra::Vector3::repeat(1e-3),
    };
    plant.attach_payload(&payload).expect("welded");
    let data = plant.data();
    assert_eq!(
        (
            data.qpos().to_vec(),
            data.qvel().to_vec(),
            data.act().to_vec(),
            data.time()
        ),
        before
    );
}

/// The saturated joints are a 64-bit set: an arm of 65 joints is refused with a reason, not
/// left to shift past the set's width.
#[test]
fn an_arm_of_more_joints_than_the_harness_handles_is_refused() {
    let n = 65;
    let mut bodies = String::new();
    for k in 0..n {
        bodies.push_str(&format!(
            r#"<body name="b{k}" pos="0 0 0.01"><inertial pos="0 0 0" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/><joint name="j{k}" type="hinge" axis="0 0 1"/>"#
        ));
    }
    bodies.push_str(r#"<site name="tip"/>"#);
    bodies.push_str(&"</body>".repeat(n));
    let motors: String = (0..n)
        .map(|k| format!(r#"<motor joint="j{k}" ctrlrange="-1 1"/>"#))
        .collect();
    let xml = format!(
        "<mujoco><compiler autolimits=\"true\"/><worldbody>{bodies}</worldbody><actuator>{motors}</actuator></mujoco>"
    );
    let model = Model::from_xml_str("long.xml", &xml).expect("MuJoCo takes it");
    let refused = MujocoPlant::new(std::sync::Arc::new(model))
        .map(|_| ())
        .expect_err("65 joints")
        .to_string();
    assert!(
        refused.contains("has 65 joints") && refused.contains("at most 64"),
        "{refused}"
    );
}

/// A libmujoco of another version than the headers the build was compiled against lays its
/// structs out otherwise: refused before any model is read, naming both versions, exit 2 and no
/// output. The other library is stood in for by a preloaded `mj_version` that answers
/// 1.0.0's number (the rest of the engine is the real one, so nothing else changes).
#[test]
fn a_linked_library_of_another_version_is_refused_naming_both() {
    let dir = tempfile::tempdir().expect("temp dir");
    let source = dir.path().join("old_version.c");
    std::fs::write(&source, "int mj_version(void) { return 100; }\n").expect("write");
    let library = dir.path().join("libold_version.so");
    let built = Command::new("cc")
        .args(["-shared", "-fPIC", "-o"])
        .arg(&library)
        .arg(&source)
        .status()
        .expect("cc runs");
    assert!(built.success(), "the stand-in library builds");
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args(["run", "--no-record", "--quiet", "--out"])
        .arg(&out)
        .env("LD_PRELOAD", &library)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("(mj_version() = 100), but this build was compiled against the headers of mjVERSION_HEADER = ")
            && stderr.contains("refuses to use it"),
        "{stderr}"
    );
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|entries| entries.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(
        written.iter().all(|name| name == ".mjharness.lock"),
        "a refused run writes nothing but its folder's lock: {written:?}"
    );
}
