//! Building a run from a scenario: the plant with its overrides, the controller the scenario
//! names, the start pose, and the truth the harness keeps for its probes.

use super::initial::solve_pose;
use super::measurement::Measurement;
use super::model_check::{arm_deviation, random_configurations};
use super::run::{Run, SetupError};
use super::sample::{SampleParameters, perturb_model, perturb_scenario};
use super::truth::true_parameters;
use crate::control::kinds::{ControllerContext, per_joint};
use crate::control::{Controller, PoseErrorTracker};
use crate::models::{ModelSource, PANDA_URDF};
use crate::mujoco::{Arm, EndEffector, EndEffectorName, MujocoPlant, PlantOptions};
use crate::robot::{Chain, RobotModelError};
use crate::scenario::{Disturbance, Scenario, ScenarioError, TorqueLimitSource, TrajectoryOrigin};

impl Run {
    /// Loads the models, applies the plant overrides, places the arm and builds the controller.
    pub fn prepare(mut scenario: Scenario) -> Result<Self, SetupError> {
        // Loading errors name the scenario's key and line as well as the model file.
        let chain = scenario
            .controller
            .urdf
            .load_urdf(
                scenario.controller.tip.as_deref(),
                &scenario.controller.lock,
            )
            .map_err(|e| {
                let key = match e {
                    RobotModelError::Lock { .. } => "controller.lock",
                    _ => "controller.urdf",
                };
                scenario.error_at(key, e.to_string())
            })?;
        let mut chain = chain;
        if let Some((rotation, translation)) = &scenario.controller.base {
            chain.place_base(rotation, translation);
        }
        let n = chain.dof();
        // A campaign's sample: its draws, applied to the scenario now and to the model below.
        let mut sample_parameters = SampleParameters::new();
        let sample = scenario.randomize.clone().zip(scenario.sample);
        if let Some((randomization, k)) = &sample {
            perturb_scenario(&mut scenario, randomization, *k, n, &mut sample_parameters)?;
        }
        let scenario = scenario;
        let each_joint = |key: &str, values: &[f64]| per_joint(&scenario, n, key, values);

        let source = &scenario.plant.model;
        let mut model = match scenario.plant.integrator {
            None => source.load_mjcf(),
            Some(integrator) => source.load_mjcf_with_integrator(integrator),
        }
        .map_err(|e| scenario.error_at("plant.model", e.to_string()))?;
        let plant_notes: Vec<String> = model
            .notes()
            .iter()
            .map(|note| format!("plant {}: {note}", model.source_name()))
            .collect();
        let ee_key = match scenario.plant.end_effector {
            EndEffectorName::Body(_) => "plant.body",
            _ => "plant.site",
        };
        let arm = EndEffector::resolve(&model, &scenario.plant.end_effector)
            .and_then(|ee| Arm::of(&model, ee))
            .map_err(|why| scenario.error_at(ee_key, format!("{}: {why}", model.source_name())))?;
        if arm.dof() != n {
            return Err(scenario
                .error_at(
                    "plant.model",
                    format!(
                        "{} has {} arm joints from the world to its {}; the URDF chain has {n}",
                        model.source_name(),
                        arm.dof(),
                        arm.end_effector.describe(&model)
                    ),
                )
                .into());
        }
        if let Some(timestep) = scenario.plant.timestep {
            model.set_timestep(timestep);
        }
        let overrides = &scenario.plant.overrides;
        for (key, values, target) in [
            ("plant.damping", &overrides.damping, DofArray::Damping),
            (
                "plant.frictionloss",
                &overrides.frictionloss,
                DofArray::Frictionloss,
            ),
            ("plant.armature", &overrides.armature, DofArray::Armature),
        ] {
            if let Some(v) = values {
                let values = each_joint(key, v)?;
                let all = match target {
                    DofArray::Damping => model.dof_damping_mut(),
                    DofArray::Frictionloss => model.dof_frictionloss_mut(),
                    DofArray::Armature => model.dof_armature_mut(),
                };
                for (&dof, &x) in arm.dofs.iter().zip(&values) {
                    all[dof] = x;
                }
            }
        }
        let inertias_changed = match &sample {
            Some((randomization, k)) => {
                perturb_model(&mut model, &arm, randomization, *k, &mut sample_parameters)
            }
            None => false,
        };
        let friction = scenario.plant.friction.clone();
        if let Some(law) = &friction {
            law.check_size(n)
                .map_err(|why| scenario.error_at("plant.friction", why))?;
        }
        // At most one measurement disturbance (the scenario loader checks); its bias per joint.
        let measurement = scenario
            .disturbances
            .iter()
            .enumerate()
            .find_map(|(i, d)| match d {
                Disturbance::Measurement {
                    noise_q,
                    noise_qd,
                    bias_q,
                    delay_ticks,
                    seed,
                } => Some((i, *noise_q, *noise_qd, bias_q, *delay_ticks, *seed)),
                _ => None,
            })
            .map(|(i, noise_q, noise_qd, bias, delay_ticks, seed)| {
                let bias = match bias {
                    Some(b) => each_joint(&format!("disturbance[{i}]"), b)?,
                    None => vec![0.0; n],
                };
                Ok::<_, ScenarioError>(Measurement::new(noise_q, noise_qd, bias, delay_ticks, seed))
            })
            .transpose()?;
        let timestep = model.timestep();
        let torque_limits = match &scenario.plant.torque_limits {
            None => None,
            Some(TorqueLimitSource::Urdf) => {
                let efforts: Vec<f64> = chain.joints().iter().map(|j| j.effort_limit).collect();
                if let Some(j) = efforts.iter().position(|e| !e.is_finite()) {
                    return Err(scenario
                        .error_at(
                            "plant.torque_limits",
                            format!(
                                "the URDF gives joint {} no effort limit; give the limits in N·m",
                                chain.joints()[j].name
                            ),
                        )
                        .into());
                }
                Some(efforts)
            }
            Some(TorqueLimitSource::Values(values)) => {
                Some(each_joint("plant.torque_limits", values)?)
            }
        };
        let options = PlantOptions {
            end_effector: scenario.plant.end_effector.clone(),
            actuators: scenario.plant.actuators,
            torque_limits,
        };
        let mut plant = MujocoPlant::with_options(model, &options)?;
        if inertias_changed {
            plant.data_mut().recompute_constants()?;
        }
        let end_effector = plant.arm().end_effector;
        if let Some(key) = &scenario.initial.keyframe {
            plant
                .reset_to_keyframe(key)
                .map_err(|e| scenario.error_at("initial.keyframe", e.to_string()))?;
        }
        for (actuator, &value) in &scenario.plant.ctrl {
            plant
                .set_other_control(actuator, value)
                .map_err(|e| scenario.error_at("plant.ctrl", e.to_string()))?;
        }

        let ratio = 1.0 / (scenario.controller.rate * timestep);
        let steps_per_tick = ratio.round() as usize;
        if steps_per_tick == 0 || (ratio - ratio.round()).abs() > 1e-6 {
            return Err(scenario
                .error_at(
                    "controller.rate",
                    format!(
                        "the control period {:.6} s must be a whole number of physics steps (the \
                         plant's timestep is {timestep} s): set [plant] timestep to a divisor of \
                         it (e.g. {:.6}), or another rate",
                        1.0 / scenario.controller.rate,
                        1.0 / scenario.controller.rate
                    ),
                )
                .into());
        }

        // Place the arm: from initial.q, else from the keyframe's arm angles.
        let initial = &scenario.initial;
        let (seed, seed_key) = match (&initial.q, &initial.keyframe) {
            (Some(q), _) => (q.clone(), "initial.q"),
            (None, Some(key)) => (
                plant.keyframe_arm_positions(key).unwrap_or_default(),
                "initial.keyframe",
            ),
            (None, None) => return Err(scenario.error_at("initial.q", "is required").into()),
        };
        if seed.len() != n {
            return Err(scenario
                .error_at(
                    seed_key,
                    format!("has {} angles; the arm has {n} joints", seed.len()),
                )
                .into());
        }
        let qd0 = initial.qd.clone().unwrap_or_else(|| vec![0.0; n]);
        if qd0.len() != n {
            return Err(scenario
                .error_at(
                    "initial.qd",
                    format!("has {} velocities; the arm has {n} joints", qd0.len()),
                )
                .into());
        }
        // A trajectory written from the start pose is anchored at the start configuration's
        // end-effector pose, before anything samples it.
        let trajectory = match scenario.trajectory_origin {
            TrajectoryOrigin::World => scenario.trajectory.clone(),
            TrajectoryOrigin::Start => {
                let at_start = chain.kinematics(&seed);
                scenario
                    .trajectory
                    .clone()
                    .from_origin(at_start.tip_position, at_start.tip_rotation)
            }
        };
        let start = trajectory.sample(0.0);
        let q0 = match &initial.offset {
            None => seed.clone(),
            Some(offset) => {
                let target_p = start.position + offset.position;
                let target_r = offset.rotation * start.rotation;
                let (q, ep, er) = solve_pose(&chain, &seed, &target_p, &target_r);
                if !(ep <= 1e-6 && er <= 1e-6) {
                    return Err(scenario
                        .error_at("initial.offset_position", format!("the offset start pose is out of reach from {seed_key} (IK left {ep:.2e} m, {er:.2e} rad)"))
                        .into());
                }
                q
            }
        };
        for (j, (&q, joint)) in q0.iter().zip(chain.joints()).enumerate() {
            if q < joint.lower || q > joint.upper {
                return Err(scenario
                    .error_at(
                        seed_key,
                        format!(
                            "joint {} starts at {q:.4} rad, outside [{}, {}]",
                            j + 1,
                            joint.lower,
                            joint.upper
                        ),
                    )
                    .into());
            }
        }
        let kin = chain.kinematics(&q0);
        let initial_position_error = (start.position - kin.tip_position).norm();
        let initial_orientation_error = nalgebra::Rotation3::from_matrix_unchecked(
            start.rotation.transpose() * kin.tip_rotation,
        )
        .angle();

        check_pair(&scenario, &mut plant, &chain, &q0)?;
        let true_phi = true_parameters(&mut plant, &chain)?;
        plant.set_state(&q0, &qd0)?;
        let velocity_limits = chain.joints().iter().map(|j| j.velocity_limit).collect();
        let mut scenario = scenario;
        scenario.trajectory = trajectory;
        let controller = build_controller(&scenario, chain, &q0)?;
        let auto_gains = controller.derived_gains().cloned();
        let period = steps_per_tick as f64 * timestep;
        let sampled_data = controller.sampled_data(&q0, period);
        let mut warnings = plant_notes;
        if same_urdf(&scenario.plant.model, &scenario.controller.urdf) {
            warnings.push(
                "the plant is compiled from the controller's own URDF: it differs from the \
                 controller's model only by what the scenario adds (armature, friction, \
                 disturbances), so a PASS says the law works on its nominal arm, not on the robot"
                    .to_string(),
            );
        }
        if let Some(check) = sampled_data.as_ref().filter(|c| !c.passes()) {
            let text = check.describe(scenario.controller.rate);
            if !scenario.force {
                return Err(scenario
                    .error_at(
                        "controller.rate",
                        format!("the gains do not suit the rate: {text} (--force runs it anyway)"),
                    )
                    .into());
            }
            warnings.push(format!("--force: {text}"));
        }
        Ok(Self {
            scenario,
            plant,
            controller,
            true_phi,
            end_effector,
            friction,
            friction_torque: vec![0.0; n],
            sample_parameters,
            truth: PoseErrorTracker::default(),
            measurement,
            steps_per_tick,
            velocity_limits,
            initial_position_error,
            initial_orientation_error,
            sampled_data,
            auto_gains,
            warnings,
        })
    }
}

/// Whether the plant is compiled from the URDF the controller reads (the same text, whether as a
/// file or built in).
fn same_urdf(plant: &ModelSource, controller: &ModelSource) -> bool {
    let ModelSource::File(path) = plant else {
        return false;
    };
    if !plant.is_urdf() {
        return false;
    }
    let controller_text = match controller {
        ModelSource::Builtin => Some(PANDA_URDF.to_string()),
        ModelSource::File(c) => std::fs::read_to_string(c).ok(),
    };
    matches!((std::fs::read_to_string(path).ok(), controller_text), (Some(a), Some(b)) if a == b)
}

/// Configurations besides the start at which the pair is compared before a run.
const PAIR_CHECK_SAMPLES: usize = 8;

/// The URDF chain and the plant's arm must describe one arm: their tip poses and joint axes are
/// compared at the start configuration and a few more within the limits, and a run whose pair
/// differs by more than `[criteria] max_model_mismatch` is refused, naming where and by how much.
/// Leaves the arm displaced: the caller sets the state.
fn check_pair(
    scenario: &Scenario,
    plant: &mut MujocoPlant,
    chain: &Chain,
    q0: &[f64],
) -> Result<(), SetupError> {
    let mut configurations = vec![q0.to_vec()];
    configurations.extend(random_configurations(chain, PAIR_CHECK_SAMPLES, 0x9a1c));
    let arm = plant.arm().clone();
    let deviation = arm_deviation(plant.data_mut(), &arm, chain, &configurations)?;
    let limit = scenario.criteria.max_model_mismatch;
    if !deviation.exceeds(limit.position, limit.orientation) {
        return Ok(());
    }
    let model = plant.model();
    Err(scenario
        .error_at(
            "controller.urdf",
            format!(
                "{} and the plant {} ({}) do not describe one arm: {}, above \
                 [criteria] max_model_mismatch ({} m, {} rad). Compare them with `mjharness \
                 check-model` (it also says when a [controller] base placement explains the \
                 difference)",
                chain.source(),
                model.source_name(),
                arm.end_effector.describe(model),
                deviation.describe(limit.position, limit.orientation),
                limit.position,
                limit.orientation
            ),
        )
        .into())
}

/// The per-dof arrays of the model a scenario may override.
enum DofArray {
    Damping,
    Frictionloss,
    Armature,
}

/// The controller `[controller] kind` names, built by its kind on the URDF chain (with the
/// scenario's nominal armature and sub-task); `start` is the configuration the run starts from.
pub fn build_controller(
    scenario: &Scenario,
    chain: Chain,
    start: &[f64],
) -> Result<Box<dyn Controller>, ScenarioError> {
    let context = ControllerContext::for_scenario(scenario, chain, start)?;
    scenario.controller.law.build(context)
}
