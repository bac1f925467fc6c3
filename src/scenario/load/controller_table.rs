//! Checking `[controller]`: the shared model keys, then the law's own gains and options. A key
//! that belongs to another law is refused, naming the law it belongs to.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use toml::Spanned;

use super::super::raw::{
    RawBase, RawController, RawControllerKind, RawGainSetting, RawGains, RawInitialParameters,
    RawLambda, RawUdDot, ScalarOrList,
};
use super::Checker;
use crate::control::{LambdaConvention, UdDotMethod};
use crate::scenario::{
    AdaptiveGainChoice, AdaptiveGains, AdaptiveSpec, BaselineSpec, ControlLaw, ControllerSpec,
    GammaByKind, InitialParameters, PostureSpec, ScenarioError,
};

/// Default gains of the baselines (the README documents them).
struct BaselineDefaults {
    kp: [f64; 6],
    /// K_d = 2ζ√K_p with this ζ, when neither `kd` nor `damping_ratio` is given; `None`: `kd`.
    damping_ratio: Option<f64>,
    kd: [f64; 6],
    null_damping: f64,
}

/// robosuite's `OSC_POSE` defaults: K_p = 150, critically damped; its null-space posture has
/// kp_null = 10 (`OSC_START_POSTURE_STIFFNESS`) and kd_null = 2√10.
const OSC: BaselineDefaults = BaselineDefaults {
    kp: [150.0; 6],
    damping_ratio: Some(1.0),
    kd: [0.0; 6],
    null_damping: 6.324_555_320_336_759,
};

/// Critically damped at 10 rad/s.
const COMPUTED_TORQUE: BaselineDefaults = BaselineDefaults {
    kp: [100.0; 6],
    damping_ratio: Some(1.0),
    kd: [0.0; 6],
    null_damping: 10.0,
};

/// N/m, N·m/rad and N·s/m, N·m·s/rad.
const PD_GRAVITY: BaselineDefaults = BaselineDefaults {
    kp: [3000.0, 3000.0, 3000.0, 150.0, 150.0, 150.0],
    damping_ratio: None,
    kd: [100.0, 100.0, 100.0, 8.0, 8.0, 8.0],
    null_damping: 2.0,
};

impl Checker<'_> {
    pub(super) fn controller(
        &mut self,
        raw: &RawController,
    ) -> Result<ControllerSpec, ScenarioError> {
        self.remember("controller.urdf", &raw.urdf);
        let rate = self.positive("controller.rate", &raw.rate)?;
        self.remember("controller.rate", &raw.rate);
        let kind = raw
            .kind
            .as_ref()
            .map_or(RawControllerKind::Adaptive, |k| *k.get_ref());
        let law = match kind {
            RawControllerKind::Adaptive => ControlLaw::Adaptive(self.adaptive(raw)?),
            RawControllerKind::Osc => ControlLaw::Osc(self.baseline(raw, "osc", &OSC)?),
            RawControllerKind::ComputedTorque => ControlLaw::ComputedTorque(self.baseline(
                raw,
                "computed-torque",
                &COMPUTED_TORQUE,
            )?),
            RawControllerKind::PdGravity => {
                ControlLaw::PdGravity(self.baseline(raw, "pd-gravity", &PD_GRAVITY)?)
            }
        };
        Ok(ControllerSpec {
            urdf: self.model_source("controller.urdf", &raw.urdf)?,
            tip: raw.tip.clone(),
            lock: match &raw.lock {
                None => Default::default(),
                Some(lock) => {
                    self.remember("controller.lock", lock);
                    if let Some((name, _)) = lock.get_ref().iter().find(|(_, v)| !v.is_finite()) {
                        return Err(self.error(
                            lock.span(),
                            "controller.lock",
                            format!("{name} needs a finite value"),
                        ));
                    }
                    lock.get_ref().clone()
                }
            },
            rate,
            nominal_armature: self
                .per_joint("controller.nominal_armature", &raw.nominal_armature)?,
            base: raw.base.as_ref().map(|b| self.base(b)).transpose()?,
            law,
        })
    }

    /// `[controller] base`: xyz (m, default 0) and one of rpy (rad, URDF's fixed-axis roll,
    /// pitch, yaw) or quat_wxyz (default: no rotation).
    fn base(
        &mut self,
        raw: &Spanned<RawBase>,
    ) -> Result<(Matrix3<f64>, Vector3<f64>), ScenarioError> {
        self.remember("controller.base", raw);
        let span = raw.span();
        let b = raw.get_ref();
        let translation = match &b.xyz {
            Some(v) => self.vector3_at("controller.base.xyz", v, span.clone())?,
            None => Vector3::zeros(),
        };
        let rotation = match (&b.rpy, &b.quat_wxyz) {
            (Some(_), Some(_)) => {
                return Err(self.error(
                    span,
                    "controller.base",
                    "give the rotation as rpy or as quat_wxyz, not both",
                ));
            }
            (Some(rpy), None) => {
                let r = self.vector3_at("controller.base.rpy", rpy, span)?;
                Rotation3::from_euler_angles(r.x, r.y, r.z).into_inner()
            }
            (None, Some(q)) => {
                let unit = q.len() == 4
                    && q.iter().all(|x| x.is_finite())
                    && (q.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() <= 1e-3;
                if !unit {
                    return Err(self.error(
                        span,
                        "controller.base.quat_wxyz",
                        "needs a unit quaternion as 4 finite numbers (w, x, y, z)",
                    ));
                }
                UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
                    .to_rotation_matrix()
                    .into_inner()
            }
            (None, None) => Matrix3::identity(),
        };
        Ok((rotation, translation))
    }

    /// An error at `span` for `key`, which does not apply to `kind`.
    fn foreign(
        &self,
        span: std::ops::Range<usize>,
        key: &str,
        kind: &str,
        owner: &str,
    ) -> ScenarioError {
        self.error(
            span,
            key,
            format!("applies to kind = \"{owner}\", not to kind = \"{kind}\""),
        )
    }

    fn required<'r, T>(
        &self,
        raw: &RawController,
        key: &str,
        value: &'r Option<Spanned<T>>,
    ) -> Result<&'r Spanned<T>, ScenarioError> {
        value.as_ref().ok_or_else(|| {
            self.error(
                raw.urdf.span(),
                key,
                "is required for kind = \"adaptive\" (the [controller.gains] table), unless \
                 gains = \"auto\"",
            )
        })
    }

    /// `[controller.gains]` as given (empty when absent), or `None` for `gains = "auto"`.
    fn gain_table<'r>(&mut self, raw: &'r RawController) -> Option<&'r RawGains> {
        static NO_TABLE: RawGains = RawGains::EMPTY;
        match &raw.gains {
            None => Some(&NO_TABLE),
            Some(setting) => {
                self.remember("controller.gains", setting);
                match setting.get_ref() {
                    RawGainSetting::Table(table) => Some(table.as_ref()),
                    RawGainSetting::Auto => None,
                }
            }
        }
    }

    fn adaptive(&mut self, raw: &RawController) -> Result<AdaptiveSpec, ScenarioError> {
        let gains = match self.gain_table(raw) {
            None => AdaptiveGainChoice::Auto,
            Some(g) => AdaptiveGainChoice::Given(self.adaptive_gains(raw, g)?),
        };
        let initial_parameters = match (
            raw.initial_parameters.as_ref().map(|v| *v.get_ref()),
            &raw.initial_parameters_scale,
        ) {
            (None | Some(RawInitialParameters::Zero), None) => InitialParameters::Zero,
            (None | Some(RawInitialParameters::Zero), Some(scale)) => {
                return Err(self.error(
                    scale.span(),
                    "controller.initial_parameters_scale",
                    "only applies with initial_parameters = \"nominal\"",
                ));
            }
            (Some(RawInitialParameters::Nominal), scale) => InitialParameters::Nominal {
                scale: match scale {
                    Some(s) => self.non_negative("controller.initial_parameters_scale", s)?,
                    None => 1.0,
                },
            },
        };
        Ok(AdaptiveSpec {
            lambda: match raw.lambda.as_ref().map(|v| *v.get_ref()) {
                None | Some(RawLambda::Corrected) => LambdaConvention::Corrected,
                Some(RawLambda::AsPrinted) => LambdaConvention::AsPrinted,
            },
            ud_dot: match raw.ud_dot.as_ref().map(|v| *v.get_ref()) {
                None | Some(RawUdDot::Exact) => UdDotMethod::Exact,
                Some(RawUdDot::BackwardDifference) => UdDotMethod::BackwardDifference,
            },
            adapt: raw.adapt.as_ref().is_none_or(|v| *v.get_ref()),
            initial_parameters,
            gains,
        })
    }

    /// The adaptive law's `[controller.gains]`: K₁, K₂, K_r and Γ, each required.
    fn adaptive_gains(
        &mut self,
        raw: &RawController,
        g: &RawGains,
    ) -> Result<AdaptiveGains, ScenarioError> {
        let foreign = [
            ("kp", g.kp.as_ref().map(Spanned::span)),
            ("kd", g.kd.as_ref().map(Spanned::span)),
            ("damping_ratio", g.damping_ratio.as_ref().map(Spanned::span)),
            ("null_damping", g.null_damping.as_ref().map(Spanned::span)),
            ("posture", g.posture.as_ref().map(Spanned::span)),
            ("k_posture", g.k_posture.as_ref().map(Spanned::span)),
        ];
        if let Some((key, Some(span))) = foreign.into_iter().find(|(_, s)| s.is_some()) {
            return Err(self.foreign(
                span,
                &format!("controller.gains.{key}"),
                "adaptive",
                "osc\", \"computed-torque\" or \"pd-gravity",
            ));
        }
        let kr_raw = self.required(raw, "controller.gains.kr", &g.kr)?;
        let kr = self
            .per_joint("controller.gains.kr", &Some(kr_raw.clone()))?
            .unwrap_or_default();
        if kr.iter().any(|&k| k <= 0.0) {
            return Err(self.error(
                kr_raw.span(),
                "controller.gains.kr",
                "gains must be positive",
            ));
        }
        let gamma = self
            .required(raw, "controller.gains.gamma", &g.gamma)?
            .get_ref();
        let gamma = GammaByKind {
            mass: self.positive("controller.gains.gamma.mass", &gamma.mass)?,
            first_moment: self
                .positive("controller.gains.gamma.first_moment", &gamma.first_moment)?,
            inertia: self.positive("controller.gains.gamma.inertia", &gamma.inertia)?,
            viscous: self.positive("controller.gains.gamma.viscous", &gamma.viscous)?,
            armature: self.positive("controller.gains.gamma.armature", &gamma.armature)?,
        };
        Ok(AdaptiveGains {
            k1: self.gain3(
                "controller.gains.k1",
                self.required(raw, "controller.gains.k1", &g.k1)?,
            )?,
            k2: self.gain3(
                "controller.gains.k2",
                self.required(raw, "controller.gains.k2", &g.k2)?,
            )?,
            kr,
            gamma,
        })
    }

    /// One gain or six, each positive.
    fn gain6(&self, key: &str, value: &Spanned<ScalarOrList>) -> Result<[f64; 6], ScenarioError> {
        let v = match value.get_ref() {
            ScalarOrList::Scalar(x) => [*x; 6],
            ScalarOrList::List(v) if v.len() == 6 => std::array::from_fn(|i| v[i]),
            ScalarOrList::List(v) => {
                return Err(self.error(
                    value.span(),
                    key,
                    format!(
                        "needs 1 gain or 6 ([position; orientation]), got {}",
                        v.len()
                    ),
                ));
            }
        };
        if v.iter().all(|x| x.is_finite() && *x > 0.0) {
            Ok(v)
        } else {
            Err(self.error(value.span(), key, "gains must be positive"))
        }
    }

    fn baseline(
        &mut self,
        raw: &RawController,
        kind: &str,
        defaults: &BaselineDefaults,
    ) -> Result<BaselineSpec, ScenarioError> {
        let Some(g) = self.gain_table(raw) else {
            return Err(self.error(
                raw.gains.as_ref().map_or(0..0, Spanned::span),
                "controller.gains",
                format!(
                    "\"auto\" applies to kind = \"adaptive\" only; kind = \"{kind}\" has \
                     default gains (README) or takes a [controller.gains] table"
                ),
            ));
        };
        let adaptive_only = [
            ("controller.gains.k1", g.k1.as_ref().map(Spanned::span)),
            ("controller.gains.k2", g.k2.as_ref().map(Spanned::span)),
            ("controller.gains.kr", g.kr.as_ref().map(Spanned::span)),
            (
                "controller.gains.gamma",
                g.gamma.as_ref().map(Spanned::span),
            ),
            ("controller.lambda", raw.lambda.as_ref().map(Spanned::span)),
            ("controller.ud_dot", raw.ud_dot.as_ref().map(Spanned::span)),
            ("controller.adapt", raw.adapt.as_ref().map(Spanned::span)),
            (
                "controller.initial_parameters",
                raw.initial_parameters.as_ref().map(Spanned::span),
            ),
            (
                "controller.initial_parameters_scale",
                raw.initial_parameters_scale.as_ref().map(Spanned::span),
            ),
        ];
        if let Some((key, Some(span))) = adaptive_only.into_iter().find(|(_, s)| s.is_some()) {
            return Err(self.foreign(span, key, kind, "adaptive"));
        }
        if kind != "osc" {
            for (key, span) in [
                (
                    "controller.gains.posture",
                    g.posture.as_ref().map(Spanned::span),
                ),
                (
                    "controller.gains.k_posture",
                    g.k_posture.as_ref().map(Spanned::span),
                ),
            ] {
                if let Some(span) = span {
                    return Err(self.error(
                        span,
                        key,
                        format!("applies to kind = \"osc\" only; with kind = \"{kind}\" use [sub_task] kind = \"posture\""),
                    ));
                }
            }
        }
        let kp = match &g.kp {
            Some(v) => self.gain6("controller.gains.kp", v)?,
            None => defaults.kp,
        };
        let kd = match (&g.kd, &g.damping_ratio, defaults.damping_ratio) {
            (Some(_), Some(zeta), _) => {
                return Err(self.error(
                    zeta.span(),
                    "controller.gains.damping_ratio",
                    "give either kd or damping_ratio, not both",
                ));
            }
            (Some(kd), None, _) => self.gain6("controller.gains.kd", kd)?,
            (None, Some(zeta), Some(_)) => {
                let zeta = self.positive("controller.gains.damping_ratio", zeta)?;
                kp.map(|k| 2.0 * zeta * k.sqrt())
            }
            (None, Some(zeta), None) => {
                return Err(self.error(
                    zeta.span(),
                    "controller.gains.damping_ratio",
                    format!("kind = \"{kind}\" has no unit-mass task dynamics; give kd"),
                ));
            }
            (None, None, Some(zeta)) => kp.map(|k| 2.0 * zeta * k.sqrt()),
            (None, None, None) => defaults.kd,
        };
        let posture = match (&g.posture, &g.k_posture) {
            (None, None) => None,
            (None, Some(k)) => {
                return Err(self.error(
                    k.span(),
                    "controller.gains.k_posture",
                    "needs controller.gains.posture (the preferred configuration)",
                ));
            }
            (Some(target), k) => {
                if target.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(self.error(
                        target.span(),
                        "controller.gains.posture",
                        "angles must be finite",
                    ));
                }
                self.remember("controller.gains.posture", target);
                Some(PostureSpec {
                    target: target.get_ref().clone(),
                    stiffness: match k {
                        Some(k) => self.positive("controller.gains.k_posture", k)?,
                        None => 10.0,
                    },
                })
            }
        };
        let null_damping = match &g.null_damping {
            Some(d) => self.positive("controller.gains.null_damping", d)?,
            None => posture
                .as_ref()
                .map_or(defaults.null_damping, |p| 2.0 * p.stiffness.sqrt()),
        };
        Ok(BaselineSpec {
            kp,
            kd,
            null_damping,
            posture,
        })
    }
}
