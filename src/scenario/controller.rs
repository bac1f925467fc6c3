//! The checked `[controller]` table: the model every law shares, and the kind's own checked
//! config ([`crate::control::kinds`]).

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

pub use crate::control::GammaByKind;
use crate::control::kinds::ControllerConfig;

#[derive(Debug, Clone)]
pub struct ControllerSpec {
    pub urdf: crate::models::ModelSource,
    pub tip: Option<String>,
    /// URDF joints off the chain (fingers, other branches) locked at these values instead of
    /// their defaults.
    pub lock: crate::robot::JointLocks,
    pub rate: f64,
    /// Rotor inertia per joint added to the URDF's nominal model (every law uses it).
    pub nominal_armature: Option<Vec<f64>>,
    /// `[controller] base`: the URDF root's pose in the plant's world (rotation, translation);
    /// `None`: they coincide.
    pub base: Option<(Matrix3<f64>, Vector3<f64>)>,
    /// `[controller] kind` with its own keys, checked by the kind.
    pub law: Arc<dyn ControllerConfig>,
}

impl ControllerSpec {
    /// The kind, as the scenario names it.
    pub fn kind(&self) -> &str {
        self.law.kind()
    }

    /// The kind's checked config as its own type (`None` for another kind).
    pub fn config<T: 'static>(&self) -> Option<&T> {
        self.law.as_any().downcast_ref::<T>()
    }
}

/// The context `scenario`'s controller is built in: `chain` with `[controller]
/// nominal_armature` in its nominal model and the `[sub_task]` on it; `start` is the
/// configuration the run starts from.
impl<'a> crate::control::kinds::ControllerContext<'a> {
    pub fn for_scenario(
        scenario: &'a super::Scenario,
        mut chain: crate::robot::Chain,
        start: &'a [f64],
    ) -> Result<Self, crate::config::ScenarioError> {
        if let Some(armature) = &scenario.controller.nominal_armature {
            let armature = crate::control::kinds::per_joint(
                scenario,
                chain.dof(),
                "controller.nominal_armature",
                armature,
            )?;
            chain.set_nominal_armature(&armature);
        }
        let sub_task = match &scenario.sub_task {
            None => None,
            Some(spec) => Some(crate::control::SubTask {
                objective: spec.kind.objective(&chain, scenario)?,
                alpha: spec.alpha,
                gain: spec.gain,
                delta_bar: spec.delta_bar,
                delta_2: spec.delta_2,
                active: spec.active,
            }),
        };
        Ok(Self {
            chain,
            sub_task,
            rate: scenario.controller.rate,
            start,
            trajectory: &scenario.trajectory,
            duration: scenario.duration,
            errors: scenario,
        })
    }
}
