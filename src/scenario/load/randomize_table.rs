//! Checking `[randomize]`: the campaign's size, seed and distributions.

use super::*;
use crate::scenario::{Distribution, Quantity, Randomization};

/// Most samples a campaign may ask for (a [matrix] multiplies it, and `--max-runs` bounds that).
pub const MAX_SAMPLES: i64 = 1_000_000;

impl Checker<'_> {
    pub(super) fn randomize(&mut self, raw: &RawRandomize) -> Result<Randomization, ScenarioError> {
        let samples = *raw.samples.get_ref();
        if !(1..=MAX_SAMPLES).contains(&samples) {
            return Err(self.error(
                raw.samples.span(),
                "randomize.samples",
                format!("needs 1 to {MAX_SAMPLES} samples, got {samples}"),
            ));
        }
        let seed = match &raw.seed {
            None => 0,
            Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
            Some(s) => {
                return Err(self.error(s.span(), "randomize.seed", "must not be negative"));
            }
        };
        let worst = match &raw.worst {
            None => 3,
            Some(w) if (0..=samples).contains(w.get_ref()) => *w.get_ref() as usize,
            Some(w) => {
                return Err(self.error(
                    w.span(),
                    "randomize.worst",
                    format!("must be between 0 and the {samples} samples"),
                ));
            }
        };
        let entries = [
            (Quantity::LinkMassScale, &raw.link_mass_scale),
            (Quantity::LinkComOffset, &raw.link_com_offset),
            (Quantity::LinkInertiaScale, &raw.link_inertia_scale),
            (Quantity::ArmatureScale, &raw.armature_scale),
            (Quantity::DampingScale, &raw.damping_scale),
            (Quantity::FrictionlossScale, &raw.frictionloss_scale),
            (Quantity::FrictionScale, &raw.friction_scale),
            (
                Quantity::FrictionCoefficientScale,
                &raw.friction_coefficient_scale,
            ),
            (Quantity::PayloadMass, &raw.payload_mass),
            (Quantity::PayloadComOffset, &raw.payload_com_offset),
            (Quantity::MeasurementNoiseQ, &raw.measurement_noise_q),
            (Quantity::MeasurementBiasQ, &raw.measurement_bias_q),
            (Quantity::InitialOffsetScale, &raw.initial_offset_scale),
            (
                Quantity::InitialOffsetDirection,
                &raw.initial_offset_direction,
            ),
            (Quantity::TrajectoryPhase, &raw.trajectory_phase),
        ];
        let mut quantities = Vec::new();
        for (quantity, raw) in entries {
            let Some(raw) = raw else { continue };
            let key = format!("randomize.{}", quantity.key());
            self.remember(&key, raw);
            let distribution = self.distribution(&key, quantity, raw)?;
            quantities.push((quantity, distribution));
        }
        if quantities.is_empty() {
            return Err(self.error(
                raw.samples.span(),
                "randomize",
                "perturbs nothing: give at least one quantity's distribution",
            ));
        }
        Ok(Randomization {
            samples: samples as usize,
            seed,
            worst,
            quantities,
        })
    }

    fn distribution(
        &self,
        key: &str,
        quantity: Quantity,
        raw: &Spanned<RawDistribution>,
    ) -> Result<Distribution, ScenarioError> {
        let span = raw.span();
        let d = raw.get_ref();
        let err = |m: String| self.error(span.clone(), key, m);
        let finite = |name: &str, v: Option<f64>| -> Result<f64, ScenarioError> {
            match v {
                Some(x) if x.is_finite() => Ok(x),
                Some(x) => Err(err(format!("{name} = {x} must be finite"))),
                None => Err(err(format!("needs {name}"))),
            }
        };
        let unused = |names: &[(&str, bool)]| -> Result<(), ScenarioError> {
            match names.iter().find(|(_, given)| *given) {
                Some((name, _)) => Err(err(format!(
                    "{name} does not apply to distribution = {:?}",
                    d.distribution
                ))),
                None => Ok(()),
            }
        };
        let distribution = match d.distribution {
            RawDistributionKind::Uniform | RawDistributionKind::LogUniform => {
                unused(&[
                    ("mean", d.mean.is_some()),
                    ("std", d.std.is_some()),
                    ("truncate", d.truncate.is_some()),
                ])?;
                let (low, high) = (finite("low", d.low)?, finite("high", d.high)?);
                if low > high {
                    return Err(err(format!("low = {low} is above high = {high}")));
                }
                if d.distribution == RawDistributionKind::LogUniform {
                    if low <= 0.0 {
                        return Err(err("a log-uniform distribution needs low > 0".into()));
                    }
                    Distribution::LogUniform { low, high }
                } else {
                    Distribution::Uniform { low, high }
                }
            }
            RawDistributionKind::Normal => {
                unused(&[("low", d.low.is_some()), ("high", d.high.is_some())])?;
                let (mean, std) = (finite("mean", d.mean)?, finite("std", d.std)?);
                if std < 0.0 {
                    return Err(err(format!("std = {std} must not be negative")));
                }
                if let Some([lo, hi]) = d.truncate
                    && !(lo.is_finite() && hi.is_finite() && lo <= hi)
                {
                    return Err(err(format!("truncate = [{lo}, {hi}] is not an interval")));
                }
                Distribution::Normal {
                    mean,
                    std,
                    truncate: d.truncate,
                }
            }
            RawDistributionKind::Sphere => {
                unused(&[
                    ("low", d.low.is_some()),
                    ("high", d.high.is_some()),
                    ("mean", d.mean.is_some()),
                    ("std", d.std.is_some()),
                    ("truncate", d.truncate.is_some()),
                ])?;
                Distribution::Sphere
            }
        };
        let is_direction = quantity == Quantity::InitialOffsetDirection;
        if is_direction != (distribution == Distribution::Sphere) {
            return Err(err(if is_direction {
                "a direction is drawn from distribution = \"sphere\"".into()
            } else {
                "distribution = \"sphere\" draws a direction: only for initial_offset_direction"
                    .into()
            }));
        }
        if quantity.is_scale() && distribution.lowest() <= 0.0 {
            return Err(err(
                "is a factor: its draws must stay positive (a uniform or log-uniform with low > 0, \
                 or a normal truncated above 0)"
                    .into(),
            ));
        }
        if matches!(
            quantity,
            Quantity::PayloadMass | Quantity::MeasurementNoiseQ
        ) && distribution.lowest() < 0.0
        {
            return Err(err(
                "must not go negative (a uniform with low ≥ 0, or a truncated normal)".into(),
            ));
        }
        Ok(distribution)
    }
}
