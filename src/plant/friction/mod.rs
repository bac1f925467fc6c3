//! Joint friction applied to the plant only, as generalised forces (`qfrc_applied`) from the
//! plant's true joint velocity. The controller keeps its viscous-only model, so everything here
//! beyond viscous friction is *unmodelled*. (MuJoCo's own `damping` and `frictionloss` are set
//! through the plant overrides instead.)
//!
//! A law is a [`FrictionKind`]: `[plant.friction] law = "…"` names it, and it checks its own keys
//! of the table into a [`FrictionModel`]. The built-in ones, one file each ([`gaz`],
//! [`stribeck`]), are registered in [`crate::registry::Registry::builtin`] as a user's would be.
//!
//! A law of your own implements [`FrictionModel`] (and a [`FrictionKind`] for its keys, to be
//! registered); the plant then feels −τ_f(θ̇) at each joint:
//!
//! ```
//! use std::sync::Arc;
//! use mjharness::plant::friction::{FrictionLaw, FrictionModel};
//!
//! /// Coulomb friction smoothed over `width` rad/s: τ_f = F_c tanh(v / width).
//! #[derive(Debug)]
//! struct SmoothCoulomb {
//!     level: Vec<f64>,
//!     width: f64,
//! }
//!
//! impl FrictionModel for SmoothCoulomb {
//!     fn torque(&self, j: usize, v: f64) -> f64 {
//!         self.level[j] * (v / self.width).tanh()
//!     }
//!     fn scaled(&self, factor: f64) -> Arc<dyn FrictionModel> {
//!         let level = self.level.iter().map(|f| f * factor).collect();
//!         Arc::new(SmoothCoulomb { level, width: self.width })
//!     }
//!     fn with_level_factors(&self, factors: &[f64]) -> Arc<dyn FrictionModel> {
//!         let level = self.level.iter().zip(factors).map(|(f, k)| f * k).collect();
//!         Arc::new(SmoothCoulomb { level, width: self.width })
//!     }
//!     fn check_size(&self, n: usize) -> Result<(), String> {
//!         match self.level.len() == n {
//!             true => Ok(()),
//!             false => Err(format!("level has {} entries for {n} joints", self.level.len())),
//!         }
//!     }
//! }
//!
//! let law = FrictionLaw::new(SmoothCoulomb { level: vec![0.5; 7], width: 0.01 });
//! assert!(law.check_size(7).is_ok());
//! // Opposes the motion, saturating at the level; twice as strong scaled by 2.
//! assert!((law.scaled(2.0).torque(0, 1.0) - 1.0).abs() < 1e-12);
//! ```

pub mod gaz;
pub mod stribeck;

use std::fmt;
use std::sync::Arc;

pub use gaz::{Gaz, PANDA_GAZ};
pub use stribeck::Stribeck;

use crate::config::{KindTable, ScenarioError};

/// A friction law as scenarios name it, with the check of its keys.
pub trait FrictionKind: Send + Sync {
    /// The name `[plant.friction] law` gives it.
    fn name(&self) -> &str;

    /// The law from its own keys of `[plant.friction]` (all but the shared `law` and `scale`),
    /// times `scale`.
    fn check(
        &self,
        table: &mut KindTable<'_>,
        scale: f64,
    ) -> Result<Arc<dyn FrictionModel>, ScenarioError>;
}

/// τ_f(θ̇) per joint, opposing the motion: the plant feels −τ_f(θ̇).
pub trait FrictionModel: fmt::Debug + Send + Sync {
    /// τ_f of joint `j` at velocity `v`.
    fn torque(&self, j: usize, v: f64) -> f64;

    /// The law with its overall scale multiplied by `factor` (a campaign's `friction_scale`).
    fn scaled(&self, factor: f64) -> Arc<dyn FrictionModel>;

    /// The law with joint j's friction level multiplied by `factors[j]` (a campaign's
    /// `friction_coefficient_scale`).
    fn with_level_factors(&self, factors: &[f64]) -> Arc<dyn FrictionModel>;

    /// Whether the law's lists fit an arm of `n` joints; else which list does not.
    fn check_size(&self, n: usize) -> Result<(), String>;
}

/// The plant-side friction of a scenario: one law.
#[derive(Debug, Clone)]
pub struct FrictionLaw(Arc<dyn FrictionModel>);

impl FrictionLaw {
    pub fn new(model: impl FrictionModel + 'static) -> Self {
        Self(Arc::new(model))
    }

    /// The law with its overall scale multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Self(self.0.scaled(factor))
    }

    /// The law with joint j's friction level multiplied by `factors[j]`.
    pub fn with_level_factors(&self, factors: &[f64]) -> Self {
        Self(self.0.with_level_factors(factors))
    }

    /// τ_f of joint `j` at velocity `v`.
    pub fn torque(&self, j: usize, v: f64) -> f64 {
        self.0.torque(j, v)
    }

    /// Whether the law's lists fit an arm of `n` joints; else which list does not.
    pub fn check_size(&self, n: usize) -> Result<(), String> {
        self.0.check_size(n)
    }

    /// The generalised forces −τ_f(θ̇) for all joints, into `out`.
    pub fn applied(&self, velocities: &[f64], out: &mut [f64]) {
        for (j, (o, &v)) in out.iter_mut().zip(velocities).enumerate() {
            *o = -self.torque(j, v);
        }
    }
}

impl From<Arc<dyn FrictionModel>> for FrictionLaw {
    fn from(model: Arc<dyn FrictionModel>) -> Self {
        Self(model)
    }
}

/// Entry `j` of a per-joint list, or its only entry (one value for every joint).
pub fn per_joint(values: &[f64], j: usize) -> f64 {
    if values.len() == 1 {
        values[0]
    } else {
        values[j]
    }
}

/// `values` with entry j multiplied by `factors[j]` (a list of one becomes one per joint).
pub fn times_per_joint(values: &[f64], factors: &[f64]) -> Vec<f64> {
    factors
        .iter()
        .enumerate()
        .map(|(j, f)| per_joint(values, j) * f)
        .collect()
}
