//! What the three baseline kinds share: their `[controller.gains]` schema (K_p, K_d or a damping
//! ratio, the null-space damping, and osc's posture), its checks, and the null-space input they
//! build from it.

use nalgebra::Vector6;
use serde::Deserialize;
use toml::Spanned;

use super::{ControllerContext, GainSetting};
use crate::config::{KindTable, ScalarOrList, ScenarioError};
use crate::control::{NullSpaceInput, TaskSpaceGains};

/// A baseline's default gains (docs/scenarios.md documents them).
pub(super) struct BaselineDefaults {
    pub kp: [f64; 6],
    /// K_d = 2ζ√K_p with this ζ, when neither `kd` nor `damping_ratio` is given; `None`: `kd`
    /// (and `damping_ratio` is refused: the law has no unit-mass task dynamics).
    pub damping_ratio: Option<f64>,
    pub kd: [f64; 6],
    pub null_damping: f64,
    /// Whether the kind takes `posture` and `k_posture` (osc only).
    pub takes_posture: bool,
}

/// A baseline's task-space gains over [position; orientation] and its null-space term.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineSpec {
    pub kp: [f64; 6],
    pub kd: [f64; 6],
    /// Damping of the self-motion (or of its following the sub-task's h).
    pub null_damping: f64,
    /// osc only: a preferred configuration and its stiffness.
    pub posture: Option<PostureSpec>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PostureSpec {
    pub target: Vec<f64>,
    pub stiffness: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBaseline {
    gains: Option<Spanned<GainSetting<RawBaselineGains>>>,
}

/// One value or six ([position; orientation]).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBaselineGains {
    kp: Option<Spanned<ScalarOrList>>,
    kd: Option<Spanned<ScalarOrList>>,
    damping_ratio: Option<Spanned<f64>>,
    null_damping: Option<Spanned<f64>>,
    posture: Option<Spanned<Vec<f64>>>,
    k_posture: Option<Spanned<f64>>,
}

/// One gain or six, each positive.
fn gain6(
    table: &KindTable<'_>,
    key: &str,
    value: &Spanned<ScalarOrList>,
) -> Result<[f64; 6], ScenarioError> {
    let v = match value.get_ref() {
        ScalarOrList::Scalar(x) => [*x; 6],
        ScalarOrList::List(v) if v.len() == 6 => std::array::from_fn(|i| v[i]),
        ScalarOrList::List(v) => {
            return Err(table.error(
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
        Err(table.error(value.span(), key, "gains must be positive"))
    }
}

/// The kind's `[controller.gains]`, with `defaults` for what it leaves out.
pub(super) fn check(
    table: &mut KindTable<'_>,
    defaults: &BaselineDefaults,
) -> Result<BaselineSpec, ScenarioError> {
    let kind = table.kind().to_string();
    let raw: RawBaseline = table.parse()?;
    let g = match &raw.gains {
        Some(g) => {
            table.remember("controller.gains", g);
            match g.get_ref() {
                GainSetting::Table(g) => g,
                GainSetting::Auto => {
                    return Err(table.error(
                        g.span(),
                        "controller.gains",
                        format!(
                            "\"auto\" applies to kind = \"adaptive\" only; kind = \"{kind}\" has \
                             default gains (docs/scenarios.md) or takes a [controller.gains] table"
                        ),
                    ));
                }
            }
        }
        None => &RawBaselineGains::default(),
    };
    if !defaults.takes_posture {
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
                return Err(table.error(
                    span,
                    key,
                    format!(
                        "applies to kind = \"osc\" only; with kind = \"{kind}\" use [sub_task] \
                         kind = \"posture\""
                    ),
                ));
            }
        }
    }
    let kp = match &g.kp {
        Some(v) => gain6(table, "controller.gains.kp", v)?,
        None => defaults.kp,
    };
    let kd = match (&g.kd, &g.damping_ratio, defaults.damping_ratio) {
        (Some(_), Some(zeta), _) => {
            return Err(table.error(
                zeta.span(),
                "controller.gains.damping_ratio",
                "give either kd or damping_ratio, not both",
            ));
        }
        (Some(kd), None, _) => gain6(table, "controller.gains.kd", kd)?,
        (None, Some(zeta), Some(_)) => {
            let zeta = table.positive("controller.gains.damping_ratio", zeta)?;
            kp.map(|k| 2.0 * zeta * k.sqrt())
        }
        (None, Some(zeta), None) => {
            return Err(table.error(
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
            return Err(table.error(
                k.span(),
                "controller.gains.k_posture",
                "needs controller.gains.posture (the preferred configuration)",
            ));
        }
        (Some(target), k) => {
            if target.get_ref().iter().any(|x| !x.is_finite()) {
                return Err(table.error(
                    target.span(),
                    "controller.gains.posture",
                    "angles must be finite",
                ));
            }
            if table.has_sub_task() {
                return Err(table.error(
                    target.span(),
                    "controller.gains.posture",
                    "the null-space term is either the posture or the [sub_task], not both \
                     (a posture sub-task is [sub_task] kind = \"posture\")",
                ));
            }
            table.remember("controller.gains.posture", target);
            Some(PostureSpec {
                target: target.get_ref().clone(),
                stiffness: match k {
                    Some(k) => table.positive("controller.gains.k_posture", k)?,
                    None => 10.0,
                },
            })
        }
    };
    let null_damping = match &g.null_damping {
        Some(d) => table.positive("controller.gains.null_damping", d)?,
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

impl BaselineSpec {
    /// The task-space gains and the null-space input on `context`'s chain: the sub-task, else
    /// the posture, else `hold_start`'s posture, else damping of the self-motion.
    pub(super) fn parts(
        &self,
        context: &mut ControllerContext<'_>,
        hold_start: Option<f64>,
    ) -> Result<(TaskSpaceGains, NullSpaceInput), ScenarioError> {
        let n = context.chain.dof();
        let gains = TaskSpaceGains {
            kp: Vector6::from_row_slice(&self.kp),
            kd: Vector6::from_row_slice(&self.kd),
        };
        let null_space = match (context.sub_task.take(), &self.posture) {
            (Some(task), _) => NullSpaceInput::SubTask {
                task,
                damping: self.null_damping,
            },
            (None, Some(posture)) => {
                if posture.target.len() != n {
                    return Err(context.error(
                        "controller.gains.posture",
                        format!(
                            "has {} angles; the arm has {n} joints",
                            posture.target.len()
                        ),
                    ));
                }
                NullSpaceInput::Posture {
                    target: posture.target.clone(),
                    stiffness: posture.stiffness,
                    damping: self.null_damping,
                }
            }
            (None, None) => match hold_start {
                Some(stiffness) => NullSpaceInput::Posture {
                    target: context.start.to_vec(),
                    stiffness,
                    damping: self.null_damping,
                },
                None => NullSpaceInput::Damping {
                    gain: self.null_damping,
                },
            },
        };
        Ok((gains, null_space))
    }
}
