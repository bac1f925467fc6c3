//! Building a run from a scenario: the plant with its overrides, the controller the scenario
//! names, the start pose, and the truth the harness keeps for its probes.

use nalgebra::{DVector, Vector3, Vector6};

use super::initial::solve_pose;
use super::measurement::Measurement;
use super::model_check::{arm_deviation, random_configurations};
use super::run::{Run, SetupError};
use super::sample::{SampleParameters, perturb_model, perturb_scenario};
use super::truth::true_parameters;
use crate::control::{
    AutoGains, ComputedTorqueController, Controller, Gains, NullSpaceInput, Objective,
    OperationalSpaceController, PdGravityController, PoseErrorTracker, SubTask, TaskSpaceGains,
    TrackingController, derive_auto_gains,
};
use crate::models::{ModelSource, PANDA_URDF};
use crate::mujoco::{Arm, EndEffector, EndEffectorName, MujocoPlant, PlantOptions};
use crate::robot::{Chain, RobotModelError};
use crate::scenario::{
    AdaptiveGainChoice, AdaptiveGains, AdaptiveSpec, BaselineSpec, ControlLaw, Disturbance,
    InitialParameters, OSC_START_POSTURE_STIFFNESS, Scenario, ScenarioError, SubTaskKind,
    TorqueLimitSource, TrajectoryOrigin,
};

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
        let auto_gains = resolve_auto_gains(&mut scenario, &chain, &q0)?;
        let controller = build_controller(&scenario, chain, &q0)?;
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

/// `values` for every joint: one value for all, or one per joint.
fn per_joint(
    scenario: &Scenario,
    n: usize,
    key: &str,
    values: &[f64],
) -> Result<Vec<f64>, ScenarioError> {
    match values.len() {
        1 => Ok(vec![values[0]; n]),
        len if len == n => Ok(values.to_vec()),
        len => Err(scenario.error_at(key, format!("has {len} entries; the arm has {n} joints"))),
    }
}

/// The scenario's `[sub_task]` on the controller's chain.
fn sub_task_of(scenario: &Scenario, chain: &Chain) -> Result<Option<SubTask>, ScenarioError> {
    let n = chain.dof();
    Ok(match &scenario.sub_task {
        None => None,
        Some(spec) => Some(SubTask {
            objective: match &spec.kind {
                SubTaskKind::Manipulability => Objective::Manipulability,
                SubTaskKind::JointLimits => Objective::JointLimits,
                SubTaskKind::ImpactForce { direction } => Objective::ImpactForce {
                    direction: *direction,
                    nominal: chain.nominal_parameters(),
                },
                SubTaskKind::PotentialEnergy { p_max } => Objective::PotentialEnergy {
                    p_max: *p_max,
                    nominal: chain.nominal_parameters(),
                },
                SubTaskKind::Posture { target } => {
                    if target.len() != n {
                        return Err(scenario.error_at(
                            "sub_task.target",
                            format!("has {} angles; the arm has {n} joints", target.len()),
                        ));
                    }
                    Objective::Posture {
                        target: target.clone(),
                    }
                }
            },
            alpha: spec.alpha,
            gain: spec.gain,
            delta_bar: spec.delta_bar,
            delta_2: spec.delta_2,
            active: spec.active,
        }),
    })
}

/// The controller `[controller] kind` names, on the URDF chain, with the sub-task if any;
/// `start` is the configuration the run starts from (osc's default posture).
pub fn build_controller(
    scenario: &Scenario,
    chain: Chain,
    start: &[f64],
) -> Result<Box<dyn Controller>, ScenarioError> {
    let n = chain.dof();
    let chain = with_nominal_armature(scenario, chain)?;
    let sub_task = sub_task_of(scenario, &chain)?;
    let baseline = |spec: &BaselineSpec, sub_task: Option<SubTask>, hold_start: bool| {
        let gains = TaskSpaceGains {
            kp: Vector6::from_row_slice(&spec.kp),
            kd: Vector6::from_row_slice(&spec.kd),
        };
        let null_space = match (sub_task, &spec.posture) {
            (Some(task), _) => NullSpaceInput::SubTask {
                task,
                damping: spec.null_damping,
            },
            (None, Some(posture)) => {
                if posture.target.len() != n {
                    return Err(scenario.error_at(
                        "controller.gains.posture",
                        format!(
                            "has {} angles; the arm has {n} joints",
                            posture.target.len()
                        ),
                    ));
                }
                NullSpaceInput::Posture {
                    target: posture.target.clone(),
                    stiffness: posture.stiffness,
                    damping: spec.null_damping,
                }
            }
            (None, None) if hold_start => NullSpaceInput::Posture {
                target: start.to_vec(),
                stiffness: OSC_START_POSTURE_STIFFNESS,
                damping: spec.null_damping,
            },
            (None, None) => NullSpaceInput::Damping {
                gain: spec.null_damping,
            },
        };
        Ok((gains, null_space))
    };
    Ok(match &scenario.controller.law {
        ControlLaw::Adaptive(spec) => {
            let gains = adaptive_gains(scenario, spec, &chain, start)?;
            Box::new(adaptive(scenario, spec, &gains, chain, sub_task)?)
        }
        ControlLaw::Osc(spec) => {
            let (gains, null_space) = baseline(spec, sub_task, true)?;
            Box::new(OperationalSpaceController::new(chain, gains, null_space))
        }
        ControlLaw::ComputedTorque(spec) => {
            let (gains, null_space) = baseline(spec, sub_task, false)?;
            Box::new(ComputedTorqueController::new(chain, gains, null_space))
        }
        ControlLaw::PdGravity(spec) => {
            let (gains, null_space) = baseline(spec, sub_task, false)?;
            Box::new(PdGravityController::new(chain, gains, null_space))
        }
    })
}

/// `gains = "auto"` replaced by the gains derived for `chain` at `start` (with the scenario's
/// nominal armature), which are returned; `None` for gains given or another law.
pub fn resolve_auto_gains(
    scenario: &mut Scenario,
    chain: &Chain,
    start: &[f64],
) -> Result<Option<AutoGains>, ScenarioError> {
    let ControlLaw::Adaptive(spec) = &scenario.controller.law else {
        return Ok(None);
    };
    if spec.gains != AdaptiveGainChoice::Auto {
        return Ok(None);
    }
    let (gains, derived) = derived_gains(scenario, chain, start)?;
    if let ControlLaw::Adaptive(spec) = &mut scenario.controller.law {
        spec.gains = AdaptiveGainChoice::Given(gains);
    }
    Ok(Some(derived))
}

/// The gains `gains = "auto"` derives for `chain` at `start`, as the law takes them and with the
/// figures they were placed by.
fn derived_gains(
    scenario: &Scenario,
    chain: &Chain,
    start: &[f64],
) -> Result<(AdaptiveGains, AutoGains), ScenarioError> {
    let chain = with_nominal_armature(scenario, chain.clone())?;
    let derived = derive_auto_gains(
        &chain,
        start,
        1.0 / scenario.controller.rate,
        &scenario.trajectory,
        scenario.duration,
    )
    .map_err(|e| scenario.error_at("controller.gains", format!("\"auto\": {e}")))?;
    let gains = AdaptiveGains {
        k1: Vector3::repeat(derived.k),
        k2: Vector3::repeat(derived.k),
        kr: derived.kr.clone(),
        gamma: derived.gamma,
    };
    Ok((gains, derived))
}

/// The adaptive law's gains: as given, or derived at `start` (see [`resolve_auto_gains`]).
fn adaptive_gains(
    scenario: &Scenario,
    spec: &AdaptiveSpec,
    chain: &Chain,
    start: &[f64],
) -> Result<AdaptiveGains, ScenarioError> {
    match &spec.gains {
        AdaptiveGainChoice::Given(gains) => Ok(gains.clone()),
        AdaptiveGainChoice::Auto => Ok(derived_gains(scenario, chain, start)?.0),
    }
}

/// The adaptive law of a scenario with `kind = "adaptive"`, on `chain`, as a concrete type (for
/// tests that need the law's own methods); derived gains are derived at `start`.
pub fn adaptive_controller(
    scenario: &Scenario,
    chain: Chain,
    start: &[f64],
) -> Result<TrackingController, ScenarioError> {
    let ControlLaw::Adaptive(spec) = &scenario.controller.law else {
        return Err(scenario.error_at(
            "controller.kind",
            format!(
                "is \"{}\", not \"adaptive\"",
                scenario.controller.law.kind()
            ),
        ));
    };
    let gains = adaptive_gains(scenario, spec, &chain, start)?;
    let chain = with_nominal_armature(scenario, chain)?;
    let sub_task = sub_task_of(scenario, &chain)?;
    adaptive(scenario, spec, &gains, chain, sub_task)
}

/// The chain with `[controller] nominal_armature` in its nominal model, which every law uses.
fn with_nominal_armature(scenario: &Scenario, mut chain: Chain) -> Result<Chain, ScenarioError> {
    if let Some(armature) = &scenario.controller.nominal_armature {
        let n = chain.dof();
        chain.set_nominal_armature(&per_joint(
            scenario,
            n,
            "controller.nominal_armature",
            armature,
        )?);
    }
    Ok(chain)
}

/// The adaptive law with φ̂(0), K₁, K₂, K_r and Γ from the scenario.
fn adaptive(
    scenario: &Scenario,
    spec: &AdaptiveSpec,
    given: &AdaptiveGains,
    chain: Chain,
    sub_task: Option<SubTask>,
) -> Result<TrackingController, ScenarioError> {
    let n = chain.dof();
    let kr = per_joint(scenario, n, "controller.gains.kr", &given.kr)?;
    let phi0 = match spec.initial_parameters {
        InitialParameters::Zero => DVector::zeros(chain.parameter_count()),
        InitialParameters::Nominal { scale } => chain.nominal_parameters() * scale,
    };
    let gains = Gains {
        k1: given.k1,
        k2: given.k2,
        kr: DVector::from_vec(kr),
        gamma: given.gamma.per_parameter(n),
    };
    let controller =
        TrackingController::new(chain, gains, spec.lambda, spec.ud_dot, spec.adapt, phi0);
    Ok(match sub_task {
        Some(task) => controller.with_sub_task(task),
        None => controller,
    })
}
