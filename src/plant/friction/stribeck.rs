//! `law = "stribeck"`: Coulomb + viscous + Stribeck with regularised stiction, per joint, times
//! `scale`: τ_f = (F_c + (F_s − F_c)e^{−(θ̇/v_s)²}) tanh(θ̇/ε) + F_v θ̇.

use std::sync::Arc;

use serde::Deserialize;
use toml::Spanned;

use super::{FrictionKind, FrictionModel, per_joint, times_per_joint};
use crate::config::{KindTable, ScalarOrList, ScenarioError};

/// The law; lists hold one value per joint, or one value for every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Stribeck {
    pub coulomb: Vec<f64>,
    pub stiction: Vec<f64>,
    pub stribeck_velocity: f64,
    pub viscous: Vec<f64>,
    /// ε: the velocity over which friction builds up from zero (explicit integration needs it
    /// well above F_s·Δt / inertia).
    pub regularisation: f64,
    pub scale: f64,
}

/// The kind, for registering.
pub struct StribeckKind;

/// The law's keys: Coulomb level F_c (required), static level F_s (N·m; default F_c), Stribeck
/// velocity v_s (rad/s; 0.05), viscous F_v (N·m·s/rad; 0), regularisation ε (rad/s; 0.01).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStribeck {
    coulomb: Option<Spanned<ScalarOrList>>,
    stiction: Option<Spanned<ScalarOrList>>,
    stribeck_velocity: Option<Spanned<f64>>,
    viscous: Option<Spanned<ScalarOrList>>,
    regularisation: Option<Spanned<f64>>,
}

impl FrictionKind for StribeckKind {
    fn name(&self) -> &str {
        "stribeck"
    }

    fn check(
        &self,
        table: &mut KindTable<'_>,
        scale: f64,
    ) -> Result<Arc<dyn FrictionModel>, ScenarioError> {
        let raw: RawStribeck = table.parse()?;
        let Some(coulomb) = table.per_joint("plant.friction.coulomb", &raw.coulomb)? else {
            return Err(table.error(
                table.selector_span(),
                "plant.friction.coulomb",
                "is required for law = \"stribeck\"",
            ));
        };
        let stiction = table
            .per_joint("plant.friction.stiction", &raw.stiction)?
            .unwrap_or_else(|| coulomb.clone());
        let viscous = table
            .per_joint("plant.friction.viscous", &raw.viscous)?
            .unwrap_or_else(|| vec![0.0]);
        let stribeck_velocity = match &raw.stribeck_velocity {
            Some(v) => table.positive("plant.friction.stribeck_velocity", v)?,
            None => 0.05,
        };
        let regularisation = match &raw.regularisation {
            Some(v) => table.positive("plant.friction.regularisation", v)?,
            None => 0.01,
        };
        Ok(Arc::new(Stribeck {
            coulomb,
            stiction,
            stribeck_velocity,
            viscous,
            regularisation,
            scale,
        }))
    }
}

impl FrictionModel for Stribeck {
    fn torque(&self, j: usize, v: f64) -> f64 {
        let (fc, fs) = (per_joint(&self.coulomb, j), per_joint(&self.stiction, j));
        let level = fc + (fs - fc) * (-(v / self.stribeck_velocity).powi(2)).exp();
        self.scale * (level * (v / self.regularisation).tanh() + per_joint(&self.viscous, j) * v)
    }

    fn scaled(&self, factor: f64) -> Arc<dyn FrictionModel> {
        Arc::new(Self {
            scale: self.scale * factor,
            ..self.clone()
        })
    }

    /// The Coulomb and stiction levels of joint j times `factors[j]`.
    fn with_level_factors(&self, factors: &[f64]) -> Arc<dyn FrictionModel> {
        Arc::new(Self {
            coulomb: times_per_joint(&self.coulomb, factors),
            stiction: times_per_joint(&self.stiction, factors),
            ..self.clone()
        })
    }

    fn check_size(&self, n: usize) -> Result<(), String> {
        let fits = |len: usize| len == 1 || len == n;
        if fits(self.coulomb.len()) && fits(self.stiction.len()) && fits(self.viscous.len()) {
            Ok(())
        } else {
            Err(format!(
                "coulomb, stiction and viscous need one value or one per joint ({n})"
            ))
        }
    }
}
