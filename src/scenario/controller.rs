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
