//! Checking `[plant.friction]`, the friction law applied to the plant only, and `[plant]
//! torque_limits`.

use super::*;

impl Checker<'_> {
    pub(super) fn torque_limits(
        &mut self,
        raw: &Spanned<RawTorqueLimits>,
    ) -> Result<TorqueLimitSource, ScenarioError> {
        const KEY: &str = "plant.torque_limits";
        self.remember(KEY, raw);
        let values = match raw.get_ref() {
            RawTorqueLimits::Named(name) if name == "urdf" => return Ok(TorqueLimitSource::Urdf),
            RawTorqueLimits::Named(name) => {
                return Err(self.error(
                    raw.span(),
                    KEY,
                    format!(
                        "{name:?} is not a source of limits: \"urdf\" (the URDF's efforts) or N·m, \
                         one value or one per joint"
                    ),
                ));
            }
            RawTorqueLimits::Values(ScalarOrList::Scalar(x)) => vec![*x],
            RawTorqueLimits::Values(ScalarOrList::List(v)) => v.clone(),
        };
        if values.is_empty() || values.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(self.error(raw.span(), KEY, "needs positive, finite N·m values"));
        }
        Ok(TorqueLimitSource::Values(values))
    }

    pub(super) fn friction(&mut self, raw: &RawFriction) -> Result<FrictionLaw, ScenarioError> {
        self.remember("plant.friction", &raw.law);
        let scale = match &raw.scale {
            Some(s) => self.non_negative("plant.friction.scale", s)?,
            None => 1.0,
        };
        let law = *raw.law.get_ref();
        let not_for = |key: &str, span: Option<Range<usize>>| match span {
            Some(span) => Err(self.error(span, key, format!("does not apply to law = {law:?}"))),
            None => Ok(()),
        };
        match law {
            RawFrictionLaw::Gaz => {
                for (key, value) in [
                    (
                        "plant.friction.coulomb",
                        raw.coulomb.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.stiction",
                        raw.stiction.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.viscous",
                        raw.viscous.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.stribeck_velocity",
                        raw.stribeck_velocity.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.regularisation",
                        raw.regularisation.as_ref().map(Spanned::span),
                    ),
                ] {
                    not_for(key, value)?;
                }
                let coefficients = match (&raw.phi1, &raw.phi2, &raw.phi3) {
                    (None, None, None) => None,
                    (Some(a), Some(b), Some(c)) => {
                        let (a, b, c) = (a.get_ref(), b.get_ref(), c.get_ref());
                        if a.len() != b.len()
                            || a.len() != c.len()
                            || a.iter().chain(b).chain(c).any(|x| !x.is_finite())
                        {
                            return Err(self.error(
                                raw.law.span(),
                                "plant.friction",
                                "phi1, phi2 and phi3 need one finite number per joint each",
                            ));
                        }
                        Some(
                            a.iter()
                                .zip(b)
                                .zip(c)
                                .map(|((&x, &y), &z)| [x, y, z])
                                .collect(),
                        )
                    }
                    _ => {
                        return Err(self.error(
                            raw.law.span(),
                            "plant.friction",
                            "give all of phi1, phi2, phi3 or none (the Panda's)",
                        ));
                    }
                };
                Ok(FrictionLaw::Gaz {
                    coefficients: coefficients.unwrap_or_else(|| PANDA_GAZ.to_vec()),
                    scale,
                })
            }
            RawFrictionLaw::Stribeck => {
                not_for("plant.friction.phi1", raw.phi1.as_ref().map(Spanned::span))?;
                not_for("plant.friction.phi2", raw.phi2.as_ref().map(Spanned::span))?;
                not_for("plant.friction.phi3", raw.phi3.as_ref().map(Spanned::span))?;
                let Some(coulomb) = self.per_joint("plant.friction.coulomb", &raw.coulomb)? else {
                    return Err(self.error(
                        raw.law.span(),
                        "plant.friction.coulomb",
                        "is required for law = \"stribeck\"",
                    ));
                };
                let stiction = self
                    .per_joint("plant.friction.stiction", &raw.stiction)?
                    .unwrap_or_else(|| coulomb.clone());
                let viscous = self
                    .per_joint("plant.friction.viscous", &raw.viscous)?
                    .unwrap_or_else(|| vec![0.0]);
                let stribeck_velocity = match &raw.stribeck_velocity {
                    Some(v) => self.positive("plant.friction.stribeck_velocity", v)?,
                    None => 0.05,
                };
                let regularisation = match &raw.regularisation {
                    Some(v) => self.positive("plant.friction.regularisation", v)?,
                    None => 0.01,
                };
                Ok(FrictionLaw::Stribeck {
                    coulomb,
                    stiction,
                    stribeck_velocity,
                    viscous,
                    regularisation,
                    scale,
                })
            }
        }
    }
}
