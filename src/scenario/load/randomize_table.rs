//! Checking `[randomize]`: the campaign's size, seed and distributions.

use super::*;
use crate::scenario::{Distribution, Disturbance, InitialState, Quantity, Randomization};
use crate::trajectory::Trajectory;

/// Most samples a campaign may ask for (a [matrix] multiplies it, and `--max-runs` bounds that).
pub const MAX_SAMPLES: i64 = 1_000_000;

/// Each quantity with its entry of the raw table.
fn entries(raw: &RawRandomize) -> [(Quantity, &Option<Spanned<RawDistribution>>); 15] {
    [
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
    ]
}

/// The 95 % interval's lower end when all of `samples` pass: (α/2)^(1/n).
fn best_lower_bound(samples: usize) -> f64 {
    (0.5 * (1.0 - crate::campaign::CONFIDENCE)).powf(1.0 / samples as f64)
}

/// The parts of the scenario a campaign perturbs or is judged by, for the checks made once the
/// whole scenario is read.
pub(super) struct CampaignContext<'a> {
    pub duration: f64,
    pub trajectory: &'a Trajectory,
    pub allow_jumps: bool,
    pub initial: &'a InitialState,
    pub disturbances: &'a [Disturbance],
    pub friction: bool,
    pub min_pass_rate: Option<(f64, &'a Spanned<f64>)>,
}

impl Checker<'_> {
    /// The campaign's quantities must exist in the scenario, a random phase must keep the run on
    /// the trajectory without a jump, and `min_pass_rate` must be a gate the samples can pass and
    /// fail.
    pub(super) fn campaign_fits(
        &self,
        raw: &RawRandomize,
        randomization: &Randomization,
        c: &CampaignContext<'_>,
    ) -> Result<(), ScenarioError> {
        let has_payload = c
            .disturbances
            .iter()
            .any(|d| matches!(d, Disturbance::Payload { .. }));
        let has_measurement = c
            .disturbances
            .iter()
            .any(|d| matches!(d, Disturbance::Measurement { .. }));
        for (quantity, entry) in entries(raw) {
            let Some(entry) = entry else { continue };
            let key = format!("randomize.{}", quantity.key());
            let lacking = match quantity {
                Quantity::PayloadMass | Quantity::PayloadComOffset if !has_payload => {
                    Some("a payload disturbance ([[disturbance]] kind = \"payload\")")
                }
                Quantity::MeasurementNoiseQ | Quantity::MeasurementBiasQ if !has_measurement => {
                    Some("a measurement disturbance ([[disturbance]] kind = \"measurement\")")
                }
                Quantity::FrictionScale | Quantity::FrictionCoefficientScale if !c.friction => {
                    Some("a [plant.friction] law")
                }
                Quantity::InitialOffsetScale | Quantity::InitialOffsetDirection
                    if c.initial.offset.is_none() =>
                {
                    Some("an [initial] offset_position")
                }
                _ => None,
            };
            if let Some(what) = lacking {
                return Err(self.error(
                    entry.span(),
                    &key,
                    format!("perturbs {what}, which the scenario does not have"),
                ));
            }
            if quantity == Quantity::TrajectoryPhase
                && let Some(d) = randomization.of(quantity)
            {
                self.phase_fits(&key, entry, d, c)?;
            }
        }
        if let Some((rate, span)) = c.min_pass_rate {
            let n = randomization.samples;
            if rate == 0.0 {
                return Err(self.error(
                    span.span(),
                    "criteria.min_pass_rate",
                    "is 0: a gate that no campaign can fail (leave it out to require every sample \
                     to pass, or give the least pass rate you accept)",
                ));
            }
            if best_lower_bound(n) < rate {
                let needed = if rate >= 1.0 {
                    None
                } else {
                    let alpha = 0.5 * (1.0 - crate::campaign::CONFIDENCE);
                    Some((alpha.ln() / rate.ln()).ceil() as u64)
                };
                return Err(self.error(
                    span.span(),
                    "criteria.min_pass_rate",
                    match needed {
                        None => format!(
                            "= 1 cannot be shown by any finite campaign: the 95 % interval's lower \
                             end stays below 1 even when every sample passes (it is {:.4} for the \
                             {n} samples); leave min_pass_rate out to require every sample to pass",
                            best_lower_bound(n)
                        ),
                        Some(needed) => format!(
                            "= {rate} cannot be met by {n} samples: even with every sample passing, \
                             the 95 % interval's lower end is {:.4}; it needs at least {needed} \
                             samples (randomize.samples)",
                            best_lower_bound(n)
                        ),
                    },
                ));
            }
        }
        Ok(())
    }

    /// Every phase the distribution can draw keeps the run within the trajectory's span (or the
    /// run's own length when the trajectory is shorter) and crosses no join the loader would
    /// refuse.
    fn phase_fits(
        &self,
        key: &str,
        entry: &Spanned<RawDistribution>,
        d: &Distribution,
        c: &CampaignContext<'_>,
    ) -> Result<(), ScenarioError> {
        let [lo, hi] = d.range();
        let span_end = c.trajectory.duration().max(c.duration);
        let latest = span_end - c.duration;
        if !(lo >= 0.0 && hi <= latest) {
            return Err(self.error(
                entry.span(),
                key,
                format!(
                    "draws phases in [{lo}, {hi}] s, but the trajectory lasts {:.4} s and the run \
                     {} s: only phases in [0, {latest:.4}] keep the run on the trajectory \
                     (lengthen the trajectory, or narrow the distribution)",
                    c.trajectory.duration(),
                    c.duration
                ),
            ));
        }
        if !c.allow_jumps
            && let Some(jump) = c
                .trajectory
                .jumps(f64::INFINITY)
                .into_iter()
                .find(|j| j.time > lo && j.time < hi + c.duration - 1e-12)
        {
            return Err(self.error(
                entry.span(),
                key,
                format!(
                    "draws phases up to {hi} s, which move the trajectory's {} jump of {:.3e} at \
                     t = {:.4} s into the run (set allow_jumps = true to run it anyway)",
                    jump.quantity, jump.size, jump.time
                ),
            ));
        }
        Ok(())
    }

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
        let mut quantities = Vec::new();
        for (quantity, raw) in entries(raw) {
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
                if !(high - low).is_finite() {
                    return Err(err(format!(
                        "[{low}, {high}] is wider than the largest finite number: its draws \
                         would overflow"
                    )));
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
                match d.truncate {
                    Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo <= hi) => {
                        return Err(err(format!("truncate = [{lo}, {hi}] is not an interval")));
                    }
                    Some([lo, hi]) if std == 0.0 && !(lo..=hi).contains(&mean) => {
                        return Err(err(format!(
                            "std = 0 puts every draw at the mean {mean}, outside truncate = \
                             [{lo}, {hi}]"
                        )));
                    }
                    Some([lo, hi])
                        if std > 0.0
                            && !(((lo - mean) / std).is_finite()
                                && ((hi - mean) / std).is_finite()
                                && (hi - lo).is_finite()) =>
                    {
                        return Err(err(format!(
                            "truncate = [{lo}, {hi}] lies beyond the finite numbers' range in \
                             units of std = {std}"
                        )));
                    }
                    // Box–Muller's largest |z| from 53-bit uniforms is 8.6.
                    None if !(mean.abs() + 9.0 * std).is_finite() => {
                        return Err(err(format!(
                            "mean = {mean}, std = {std}: its draws would leave the finite numbers"
                        )));
                    }
                    _ => {}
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
        if quantity.is_scale() && distribution.range()[0] <= 0.0 {
            return Err(err(
                "is a factor: its draws must stay positive (a uniform or log-uniform with low > 0, \
                 or a normal truncated above 0)"
                    .into(),
            ));
        }
        if matches!(
            quantity,
            Quantity::PayloadMass | Quantity::MeasurementNoiseQ
        ) && distribution.range()[0] < 0.0
        {
            return Err(err(
                "must not go negative (a uniform with low ≥ 0, or a truncated normal)".into(),
            ));
        }
        Ok(distribution)
    }
}
