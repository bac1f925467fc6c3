//! `kind = "adaptive"` (the default): the adaptive law of Tatlicioglu et al. (2005), (19)–(36),
//! with its options, its `[controller.gains]` K₁, K₂ (32), K_r (29) and Γ (30), or
//! `gains = "auto"` ([`crate::control::derive_auto_gains`]).

use std::any::Any;
use std::sync::Arc;

use nalgebra::{DVector, Vector3};
use serde::Deserialize;
use toml::Spanned;

use super::{ControllerConfig, ControllerContext, ControllerKind, GainSetting};
use crate::config::{KindTable, ScalarOrList, ScenarioError};
use crate::control::{
    Controller, Gains, GammaByKind, LambdaConvention, TrackingController, UdDotMethod,
    derive_auto_gains,
};

/// The kind.
pub struct Adaptive;

/// The adaptive law's options and gains.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveSpec {
    pub lambda: LambdaConvention,
    pub ud_dot: UdDotMethod,
    pub adapt: bool,
    pub initial_parameters: InitialParameters,
    pub gains: AdaptiveGainChoice,
}

/// `[controller.gains]` of the adaptive law, or `gains = "auto"`.
#[derive(Debug, Clone, PartialEq)]
pub enum AdaptiveGainChoice {
    Given(AdaptiveGains),
    /// Derived at the start ([`derive_auto_gains`]).
    Auto,
}

/// K₁, K₂ (32), K_r (29) and Γ (30).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveGains {
    pub k1: Vector3<f64>,
    pub k2: Vector3<f64>,
    pub kr: Vec<f64>,
    pub gamma: GammaByKind,
}

/// φ̂(0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialParameters {
    Zero,
    /// The URDF's nominal φ times a factor.
    Nominal {
        scale: f64,
    },
}

/// The kind's keys as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAdaptive {
    lambda: Option<RawLambda>,
    ud_dot: Option<RawUdDot>,
    adapt: Option<bool>,
    initial_parameters: Option<RawInitialParameters>,
    /// Multiplies the nominal φ when `initial_parameters = "nominal"`.
    initial_parameters_scale: Option<Spanned<f64>>,
    /// `[controller.gains]`, or `gains = "auto"`.
    gains: Option<Spanned<GainSetting<RawGains>>>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum RawLambda {
    Corrected,
    AsPrinted,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum RawUdDot {
    Exact,
    BackwardDifference,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum RawInitialParameters {
    Zero,
    Nominal,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGains {
    k1: Option<Spanned<ScalarOrList>>,
    k2: Option<Spanned<ScalarOrList>>,
    kr: Option<Spanned<ScalarOrList>>,
    gamma: Option<Spanned<RawGamma>>,
}

/// Γ by kind of parameter (each joint's block of φ shares them).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGamma {
    mass: Spanned<f64>,
    first_moment: Spanned<f64>,
    inertia: Spanned<f64>,
    viscous: Spanned<f64>,
    armature: Spanned<f64>,
}

impl ControllerKind for Adaptive {
    fn name(&self) -> &str {
        "adaptive"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn ControllerConfig>, ScenarioError> {
        let raw: RawAdaptive = table.parse()?;
        let gains = match &raw.gains {
            Some(setting) => {
                table.remember("controller.gains", setting);
                match setting.get_ref() {
                    GainSetting::Auto => AdaptiveGainChoice::Auto,
                    GainSetting::Table(gains) => {
                        AdaptiveGainChoice::Given(check_gains(table, gains)?)
                    }
                }
            }
            None => AdaptiveGainChoice::Given(check_gains(table, &RawGains::default())?),
        };
        let initial_parameters = match (raw.initial_parameters, &raw.initial_parameters_scale) {
            (None | Some(RawInitialParameters::Zero), None) => InitialParameters::Zero,
            (None | Some(RawInitialParameters::Zero), Some(scale)) => {
                return Err(table.error(
                    scale.span(),
                    "controller.initial_parameters_scale",
                    "only applies with initial_parameters = \"nominal\"",
                ));
            }
            (Some(RawInitialParameters::Nominal), scale) => InitialParameters::Nominal {
                scale: match scale {
                    Some(s) => table.non_negative("controller.initial_parameters_scale", s)?,
                    None => 1.0,
                },
            },
        };
        Ok(Arc::new(AdaptiveSpec {
            lambda: match raw.lambda {
                None | Some(RawLambda::Corrected) => LambdaConvention::Corrected,
                Some(RawLambda::AsPrinted) => LambdaConvention::AsPrinted,
            },
            ud_dot: match raw.ud_dot {
                None | Some(RawUdDot::Exact) => UdDotMethod::Exact,
                Some(RawUdDot::BackwardDifference) => UdDotMethod::BackwardDifference,
            },
            adapt: raw.adapt.unwrap_or(true),
            initial_parameters,
            gains,
        }))
    }
}

/// K₁, K₂, K_r and Γ, each required.
fn check_gains(table: &mut KindTable<'_>, g: &RawGains) -> Result<AdaptiveGains, ScenarioError> {
    fn required<'r, T>(
        table: &KindTable<'_>,
        key: &str,
        value: &'r Option<Spanned<T>>,
    ) -> Result<&'r Spanned<T>, ScenarioError> {
        value.as_ref().ok_or_else(|| {
            table.error(
                table.key_span("gains"),
                key,
                "is required for kind = \"adaptive\" (the [controller.gains] table), unless \
                 gains = \"auto\"",
            )
        })
    }
    let kr_raw = required(table, "controller.gains.kr", &g.kr)?;
    let kr = table
        .per_joint("controller.gains.kr", &Some(kr_raw.clone()))?
        .unwrap_or_default();
    if kr.iter().any(|&k| k <= 0.0) {
        return Err(table.error(
            kr_raw.span(),
            "controller.gains.kr",
            "gains must be positive",
        ));
    }
    let gamma = required(table, "controller.gains.gamma", &g.gamma)?.get_ref();
    let gamma = GammaByKind {
        mass: table.positive("controller.gains.gamma.mass", &gamma.mass)?,
        first_moment: table.positive("controller.gains.gamma.first_moment", &gamma.first_moment)?,
        inertia: table.positive("controller.gains.gamma.inertia", &gamma.inertia)?,
        viscous: table.positive("controller.gains.gamma.viscous", &gamma.viscous)?,
        armature: table.positive("controller.gains.gamma.armature", &gamma.armature)?,
    };
    Ok(AdaptiveGains {
        k1: table.gain3(
            "controller.gains.k1",
            required(table, "controller.gains.k1", &g.k1)?,
        )?,
        k2: table.gain3(
            "controller.gains.k2",
            required(table, "controller.gains.k2", &g.k2)?,
        )?,
        kr,
        gamma,
    })
}

impl ControllerConfig for AdaptiveSpec {
    fn kind(&self) -> &str {
        "adaptive"
    }

    fn build(&self, context: ControllerContext<'_>) -> Result<Box<dyn Controller>, ScenarioError> {
        Ok(Box::new(self.controller(context)?))
    }

    fn has_lyapunov_function(&self) -> bool {
        true
    }

    fn deriving_gains(&self) -> Option<Arc<dyn ControllerConfig>> {
        Some(Arc::new(Self {
            gains: AdaptiveGainChoice::Auto,
            ..self.clone()
        }))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

impl AdaptiveSpec {
    /// The law with φ̂(0), K₁, K₂, K_r and Γ from the scenario (derived at `context.start` for
    /// `gains = "auto"`), as a concrete type.
    pub fn controller(
        &self,
        context: ControllerContext<'_>,
    ) -> Result<TrackingController, ScenarioError> {
        let (given, derived) = match &self.gains {
            AdaptiveGainChoice::Given(gains) => (gains.clone(), None),
            AdaptiveGainChoice::Auto => {
                let derived = derive_auto_gains(
                    &context.chain,
                    context.start,
                    1.0 / context.rate,
                    context.trajectory,
                    context.duration,
                )
                .map_err(|e| context.error("controller.gains", format!("\"auto\": {e}")))?;
                let gains = AdaptiveGains {
                    k1: Vector3::repeat(derived.k),
                    k2: Vector3::repeat(derived.k),
                    kr: derived.kr.clone(),
                    gamma: derived.gamma,
                };
                (gains, Some(derived))
            }
        };
        let kr = context.per_joint("controller.gains.kr", &given.kr)?;
        let chain = context.chain;
        let n = chain.dof();
        let phi0 = match self.initial_parameters {
            InitialParameters::Zero => DVector::zeros(chain.parameter_count()),
            InitialParameters::Nominal { scale } => chain.nominal_parameters() * scale,
        };
        let gains = Gains {
            k1: given.k1,
            k2: given.k2,
            kr: DVector::from_vec(kr),
            gamma: given.gamma.per_parameter(n),
        };
        let mut controller =
            TrackingController::new(chain, gains, self.lambda, self.ud_dot, self.adapt, phi0);
        if let Some(derived) = derived {
            controller = controller.with_derived_gains(derived);
        }
        Ok(match context.sub_task {
            Some(task) => controller.with_sub_task(task),
            None => controller,
        })
    }
}
