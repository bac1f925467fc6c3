//! Joint friction applied to the plant only, as generalised forces (`qfrc_applied`) from the
//! plant's true joint velocity. The controller keeps its viscous-only model, so everything here
//! beyond viscous friction is *unmodelled*. (MuJoCo's own `damping` and `frictionloss` are set
//! through the plant overrides instead.)

use serde::Serialize;

/// Gaz et al. (2019)'s identified Panda friction, per joint: φ1, φ2, φ3 of
/// τ_f = φ1/(1 + e^{−φ2(θ̇ + φ3)}) − φ1/(1 + e^{−φ2φ3}).
pub const PANDA_GAZ: [[f64; 3]; 7] = [
    [0.54615, 5.1181, 0.039533],
    [0.87224, 9.0657, 0.025882],
    [0.64068, 10.136, -0.04607],
    [1.2794, 5.5903, 0.036194],
    [0.83904, 8.3469, 0.026226],
    [0.30301, 17.133, -0.021047],
    [0.56489, 10.336, 0.0035526],
];

/// Entry `j` of a per-joint list, or its only entry (one value for every joint).
fn per_joint(values: &[f64], j: usize) -> f64 {
    if values.len() == 1 {
        values[0]
    } else {
        values[j]
    }
}

/// A friction law τ_f(θ̇) per joint, opposing the motion: the plant feels −τ_f(θ̇). Lists hold one
/// value per joint, or one value for every joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "law", rename_all = "kebab-case")]
pub enum FrictionLaw {
    /// Gaz et al.'s smooth identified law, coefficients per joint, times `scale`.
    Gaz {
        coefficients: Vec<[f64; 3]>,
        scale: f64,
    },
    /// Coulomb + viscous + Stribeck with regularised stiction, per joint, times `scale`:
    /// τ_f = (F_c + (F_s − F_c)e^{−(θ̇/v_s)²}) tanh(θ̇/ε) + F_v θ̇.
    Stribeck {
        coulomb: Vec<f64>,
        stiction: Vec<f64>,
        stribeck_velocity: f64,
        viscous: Vec<f64>,
        /// ε: the velocity over which friction builds up from zero (explicit integration needs
        /// it well above F_s·Δt / inertia).
        regularisation: f64,
        scale: f64,
    },
}

impl FrictionLaw {
    /// The law with its overall scale multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let mut out = self.clone();
        match &mut out {
            Self::Gaz { scale, .. } | Self::Stribeck { scale, .. } => *scale *= factor,
        }
        out
    }

    /// The law with joint j's friction level multiplied by `factors[j]`: Gaz's φ₁, or the
    /// Stribeck Coulomb and stiction levels (lists of one value become one per joint).
    pub fn with_level_factors(&self, factors: &[f64]) -> Self {
        let mut out = self.clone();
        let per_joint = |values: &mut Vec<f64>| {
            let base = values.clone();
            *values = factors
                .iter()
                .enumerate()
                .map(|(j, f)| per_joint(&base, j) * f)
                .collect();
        };
        match &mut out {
            Self::Gaz { coefficients, .. } => {
                for (c, f) in coefficients.iter_mut().zip(factors) {
                    c[0] *= f;
                }
            }
            Self::Stribeck {
                coulomb, stiction, ..
            } => {
                per_joint(coulomb);
                per_joint(stiction);
            }
        }
        out
    }

    /// τ_f of joint `j` at velocity `v`.
    pub fn torque(&self, j: usize, v: f64) -> f64 {
        match self {
            Self::Gaz {
                coefficients,
                scale,
            } => {
                let [p1, p2, p3] = coefficients[j];
                let logistic = |x: f64| 1.0 / (1.0 + (-x).exp());
                scale * p1 * (logistic(p2 * (v + p3)) - logistic(p2 * p3))
            }
            Self::Stribeck {
                coulomb,
                stiction,
                stribeck_velocity,
                viscous,
                regularisation,
                scale,
            } => {
                let (fc, fs) = (per_joint(coulomb, j), per_joint(stiction, j));
                let level = fc + (fs - fc) * (-(v / stribeck_velocity).powi(2)).exp();
                scale * (level * (v / regularisation).tanh() + per_joint(viscous, j) * v)
            }
        }
    }

    /// Whether the law's lists fit an arm of `n` joints; else which list does not.
    pub fn check_size(&self, n: usize) -> Result<(), String> {
        let fits = |len: usize| len == 1 || len == n;
        match self {
            Self::Gaz { coefficients, .. } if coefficients.len() != n => Err(format!(
                "has {} joints' coefficients (the identified Panda values when omitted); the arm has {n} joints",
                coefficients.len()
            )),
            Self::Stribeck {
                coulomb,
                stiction,
                viscous,
                ..
            } if !(fits(coulomb.len()) && fits(stiction.len()) && fits(viscous.len())) => Err(
                format!("coulomb, stiction and viscous need one value or one per joint ({n})"),
            ),
            _ => Ok(()),
        }
    }

    /// The generalised forces −τ_f(θ̇) for all joints, into `out`.
    pub fn applied(&self, velocities: &[f64], out: &mut [f64]) {
        for (j, (o, &v)) in out.iter_mut().zip(velocities).enumerate() {
            *o = -self.torque(j, v);
        }
    }
}
