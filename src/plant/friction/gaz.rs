//! `law = "gaz"`: Gaz et al. (2019)'s smooth identified friction of the Panda,
//! τ_f = φ1/(1 + e^{−φ2(θ̇ + φ3)}) − φ1/(1 + e^{−φ2φ3}) per joint, times `scale`; the
//! coefficients default to the identified Panda's.

use std::sync::Arc;

use serde::Deserialize;
use toml::Spanned;

use super::{FrictionKind, FrictionModel};
use crate::config::{KindTable, ScenarioError};

/// Gaz et al. (2019)'s identified Panda friction, per joint: φ1, φ2, φ3.
pub const PANDA_GAZ: [[f64; 3]; 7] = [
    [0.54615, 5.1181, 0.039533],
    [0.87224, 9.0657, 0.025882],
    [0.64068, 10.136, -0.04607],
    [1.2794, 5.5903, 0.036194],
    [0.83904, 8.3469, 0.026226],
    [0.30301, 17.133, -0.021047],
    [0.56489, 10.336, 0.0035526],
];

/// The law: coefficients per joint, times `scale`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaz {
    pub coefficients: Vec<[f64; 3]>,
    pub scale: f64,
}

/// The kind, for registering.
pub struct GazKind;

/// The law's keys: per-joint φ1, φ2, φ3, all or none.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGaz {
    phi1: Option<Spanned<Vec<f64>>>,
    phi2: Option<Spanned<Vec<f64>>>,
    phi3: Option<Spanned<Vec<f64>>>,
}

impl FrictionKind for GazKind {
    fn name(&self) -> &str {
        "gaz"
    }

    fn check(
        &self,
        table: &mut KindTable<'_>,
        scale: f64,
    ) -> Result<Arc<dyn FrictionModel>, ScenarioError> {
        let raw: RawGaz = table.parse()?;
        let coefficients = match (&raw.phi1, &raw.phi2, &raw.phi3) {
            (None, None, None) => PANDA_GAZ.to_vec(),
            (Some(a), Some(b), Some(c)) => {
                let (a, b, c) = (a.get_ref(), b.get_ref(), c.get_ref());
                if a.len() != b.len()
                    || a.len() != c.len()
                    || a.iter().chain(b).chain(c).any(|x| !x.is_finite())
                {
                    return Err(table.error(
                        table.selector_span(),
                        "plant.friction",
                        "phi1, phi2 and phi3 need one finite number per joint each",
                    ));
                }
                a.iter()
                    .zip(b)
                    .zip(c)
                    .map(|((&x, &y), &z)| [x, y, z])
                    .collect()
            }
            _ => {
                return Err(table.error(
                    table.selector_span(),
                    "plant.friction",
                    "give all of phi1, phi2, phi3 or none (the Panda's)",
                ));
            }
        };
        Ok(Arc::new(Gaz {
            coefficients,
            scale,
        }))
    }
}

impl FrictionModel for Gaz {
    fn torque(&self, j: usize, v: f64) -> f64 {
        let [p1, p2, p3] = self.coefficients[j];
        let logistic = |x: f64| 1.0 / (1.0 + (-x).exp());
        self.scale * p1 * (logistic(p2 * (v + p3)) - logistic(p2 * p3))
    }

    fn scaled(&self, factor: f64) -> Arc<dyn FrictionModel> {
        Arc::new(Self {
            scale: self.scale * factor,
            ..self.clone()
        })
    }

    /// φ₁ of joint j times `factors[j]`.
    fn with_level_factors(&self, factors: &[f64]) -> Arc<dyn FrictionModel> {
        let mut out = self.clone();
        for (c, f) in out.coefficients.iter_mut().zip(factors) {
            c[0] *= f;
        }
        Arc::new(out)
    }

    fn check_size(&self, n: usize) -> Result<(), String> {
        if self.coefficients.len() == n {
            Ok(())
        } else {
            Err(format!(
                "has {} joints' coefficients (the identified Panda values when omitted); the arm \
                 has {n} joints",
                self.coefficients.len()
            ))
        }
    }
}
