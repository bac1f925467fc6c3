//! One sample of a campaign: its `[randomize]` draws applied to the scenario and to the compiled
//! plant model. The controller's URDF is never touched.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use crate::mujoco::{Arm, Model};
use crate::scenario::{Disturbance, Quantity, Randomization, Scenario, ScenarioError};

/// The draws of one sample, by `[randomize]` key.
pub type SampleParameters = BTreeMap<String, Vec<f64>>;

/// Applies sample `k`'s draws that change the scenario itself (start offset, trajectory phase,
/// payloads, measurements, friction law), before anything is built from it.
pub fn perturb_scenario(
    scenario: &mut Scenario,
    randomization: &Randomization,
    k: usize,
    n: usize,
    drawn: &mut SampleParameters,
) -> Result<(), ScenarioError> {
    let key = |q: Quantity| format!("randomize.{}", q.key());
    let mut draw = |q: Quantity, count: usize| {
        let values = randomization.draws(k, q, count);
        if !values.is_empty() {
            drawn.insert(q.key().to_string(), values.clone());
        }
        values
    };
    let missing = |scenario: &Scenario, q: Quantity, what: &str| {
        scenario.error_at(
            &key(q),
            format!("perturbs {what}, which the scenario does not have"),
        )
    };

    for q in [
        Quantity::InitialOffsetScale,
        Quantity::InitialOffsetDirection,
    ] {
        let values = draw(q, 1);
        if values.is_empty() {
            continue;
        }
        let Some(offset) = scenario.initial.offset.as_mut() else {
            return Err(missing(scenario, q, "[initial] offset_position"));
        };
        offset.position = match q {
            Quantity::InitialOffsetScale => offset.position * values[0],
            _ => Vector3::new(values[0], values[1], values[2]) * offset.position.norm(),
        };
    }
    if let Some(&phase) = draw(Quantity::TrajectoryPhase, 1).first() {
        scenario.trajectory = scenario.trajectory.clone().with_phase(phase);
    }

    let payloads = scenario
        .disturbances
        .iter()
        .filter(|d| matches!(d, Disturbance::Payload { .. }))
        .count();
    let masses = draw(Quantity::PayloadMass, payloads);
    let offsets = draw(Quantity::PayloadComOffset, 3 * payloads);
    let asks = |q: Quantity| randomization.of(q).is_some();
    if payloads == 0 {
        for q in [Quantity::PayloadMass, Quantity::PayloadComOffset] {
            if asks(q) {
                return Err(missing(scenario, q, "a payload disturbance"));
            }
        }
    }
    let has_measurement = scenario
        .disturbances
        .iter()
        .any(|d| matches!(d, Disturbance::Measurement { .. }));
    let noise = draw(Quantity::MeasurementNoiseQ, 1);
    let bias = draw(Quantity::MeasurementBiasQ, n);
    if !has_measurement {
        for q in [Quantity::MeasurementNoiseQ, Quantity::MeasurementBiasQ] {
            if asks(q) {
                return Err(missing(scenario, q, "a measurement disturbance"));
            }
        }
    }
    let mut payload = 0;
    for d in &mut scenario.disturbances {
        match d {
            Disturbance::Payload { mass, com, .. } => {
                if let Some(&m) = masses.get(payload) {
                    *mass = m;
                }
                if offsets.len() >= 3 * (payload + 1) {
                    *com += Vector3::from_row_slice(&offsets[3 * payload..3 * payload + 3]);
                }
                payload += 1;
            }
            Disturbance::Measurement {
                noise_q, bias_q, ..
            } => {
                if let Some(&x) = noise.first() {
                    *noise_q = x;
                }
                if !bias.is_empty() {
                    *bias_q = Some(bias.clone());
                }
            }
            Disturbance::ForcePulse { .. } => {}
        }
    }

    let scale = draw(Quantity::FrictionScale, 1);
    let levels = draw(Quantity::FrictionCoefficientScale, n);
    if !(scale.is_empty() && levels.is_empty()) {
        let Some(law) = scenario.plant.friction.as_mut() else {
            let q = if scale.is_empty() {
                Quantity::FrictionCoefficientScale
            } else {
                Quantity::FrictionScale
            };
            return Err(missing(scenario, q, "a [plant.friction] law"));
        };
        if let Some(&s) = scale.first() {
            *law = law.scaled(s);
        }
        if !levels.is_empty() {
            *law = law.with_level_factors(&levels);
        }
    }
    Ok(())
}

/// Applies sample `k`'s draws to the compiled plant: every body the arm carries (with mass) and
/// the arm's joints. Returns whether body inertias changed (MuJoCo's derived constants must then
/// be recomputed).
pub fn perturb_model(
    model: &mut Model,
    arm: &Arm,
    randomization: &Randomization,
    k: usize,
    drawn: &mut SampleParameters,
) -> bool {
    let bodies: Vec<usize> = (1..model.nbody())
        .filter(|&b| model.body_mass()[b] > 0.0 && arm.joint_moving(model, b).is_some())
        .collect();
    let mut draw = |q: Quantity, count: usize| {
        let values = randomization.draws(k, q, count);
        if !values.is_empty() {
            drawn.insert(q.key().to_string(), values.clone());
        }
        values
    };
    let mass = draw(Quantity::LinkMassScale, bodies.len());
    let com = draw(Quantity::LinkComOffset, 3 * bodies.len());
    let inertia = draw(Quantity::LinkInertiaScale, bodies.len());
    for (i, &b) in bodies.iter().enumerate() {
        // Mass and inertia scale together (same shape, denser); the inertia scale alone changes
        // the shape. Positive factors keep a physically valid body.
        let factor = mass.get(i).copied().unwrap_or(1.0) * inertia.get(i).copied().unwrap_or(1.0);
        if let Some(&s) = mass.get(i) {
            model.body_mass_mut()[b] *= s;
        }
        if factor != 1.0 {
            for x in &mut model.body_inertia_mut()[3 * b..3 * b + 3] {
                *x *= factor;
            }
        }
        if com.len() >= 3 * (i + 1) {
            for (x, d) in model.body_ipos_mut()[3 * b..3 * b + 3]
                .iter_mut()
                .zip(&com[3 * i..3 * i + 3])
            {
                *x += d;
            }
        }
    }
    let n = arm.dof();
    for (q, array) in [
        (Quantity::ArmatureScale, 0),
        (Quantity::DampingScale, 1),
        (Quantity::FrictionlossScale, 2),
    ] {
        let factors = draw(q, n);
        if factors.is_empty() {
            continue;
        }
        let values = match array {
            0 => model.dof_armature_mut(),
            1 => model.dof_damping_mut(),
            _ => model.dof_frictionloss_mut(),
        };
        for (&dof, f) in arm.dofs.iter().zip(&factors) {
            values[dof] *= f;
        }
    }
    !(mass.is_empty() && com.is_empty() && inertia.is_empty())
}
