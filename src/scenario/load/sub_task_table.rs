//! Checking `[sub_task]`: the measure, its constants and Theorem 2's window.

use super::*;

impl Checker<'_> {
    pub(super) fn sub_task(&mut self, raw: &RawSubTask) -> Result<SubTaskSpec, ScenarioError> {
        let kind_span = raw.kind.span();
        let needs = |what: &str| {
            self.error(
                kind_span.clone(),
                &format!("sub_task.{what}"),
                format!("is required for kind = {:?}", raw.kind.get_ref()),
            )
        };
        let kind = match raw.kind.get_ref() {
            RawSubTaskKind::Manipulability => SubTaskKind::Manipulability,
            RawSubTaskKind::JointLimits => SubTaskKind::JointLimits,
            RawSubTaskKind::ImpactForce => {
                let d = raw.direction.as_ref().ok_or_else(|| needs("direction"))?;
                let v = self.vector3("sub_task.direction", d)?;
                if v.norm() < 1e-9 {
                    return Err(self.error(d.span(), "sub_task.direction", "must be non-zero"));
                }
                SubTaskKind::ImpactForce {
                    direction: v.normalize(),
                }
            }
            RawSubTaskKind::PotentialEnergy => {
                let p = raw.p_max.as_ref().ok_or_else(|| needs("p_max"))?;
                let value = *p.get_ref();
                if !value.is_finite() {
                    return Err(self.error(p.span(), "sub_task.p_max", "must be finite"));
                }
                SubTaskKind::PotentialEnergy { p_max: value }
            }
            RawSubTaskKind::Posture => {
                let t = raw.target.as_ref().ok_or_else(|| needs("target"))?;
                self.remember("sub_task.target", t);
                if t.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(self.error(
                        t.span(),
                        "sub_task.target",
                        "needs finite joint angles",
                    ));
                }
                SubTaskKind::Posture {
                    target: t.get_ref().clone(),
                }
            }
        };
        for (key, value, applies) in [
            (
                "sub_task.direction",
                raw.direction.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::ImpactForce { .. }),
            ),
            (
                "sub_task.p_max",
                raw.p_max.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::PotentialEnergy { .. }),
            ),
            (
                "sub_task.target",
                raw.target.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::Posture { .. }),
            ),
        ] {
            if let (Some(span), false) = (value, applies) {
                return Err(self.error(
                    span,
                    key,
                    format!("does not apply to kind = {:?}", raw.kind.get_ref()),
                ));
            }
        }
        let gain = self.positive("sub_task.gain", &raw.gain)?;
        let delta_bar = self
            .optional_positive("sub_task.delta_bar", &raw.delta_bar)?
            .unwrap_or(1e-6);
        let theorem2_window = match &raw.theorem2_window {
            None => None,
            Some(w) => match w.get_ref().as_slice() {
                &[t0, t1] if t0.is_finite() && t1.is_finite() && 0.0 <= t0 && t0 < t1 => {
                    self.remember("sub_task.theorem2_window", w);
                    Some([t0, t1])
                }
                _ => {
                    return Err(self.error(
                        w.span(),
                        "sub_task.theorem2_window",
                        "must be [t0, t1] with 0 ≤ t0 < t1 (s)",
                    ));
                }
            },
        };
        Ok(SubTaskSpec {
            kind,
            active: raw.active,
            alpha: self.positive("sub_task.alpha", &raw.alpha)?,
            gain,
            delta_bar,
            delta_2: self
                .optional_positive("sub_task.delta_2", &raw.delta_2)?
                .unwrap_or_else(|| optimal_delta_2(gain, delta_bar)),
            theorem2_window,
        })
    }
}
