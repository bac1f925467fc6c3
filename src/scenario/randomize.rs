//! `[randomize]`: a campaign over plausible plants. Each perturbed quantity has a distribution;
//! sample k's draws depend only on (seed, k, quantity), never on the order samples run in, on
//! `--jobs` or on sharding. Everything perturbed is the plant's (or the run's): the controller
//! still sees only its URDF.

use rand::{Rng, SeedableRng, rngs::StdRng};

/// A distribution of one perturbed quantity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "distribution", rename_all = "kebab-case")]
pub enum Distribution {
    Uniform {
        low: f64,
        high: f64,
    },
    /// Optionally truncated to [low, high] (by rejection).
    Normal {
        mean: f64,
        std: f64,
        truncate: Option<[f64; 2]>,
    },
    /// exp(uniform(ln low, ln high)), for positive scales spanning decades.
    LogUniform {
        low: f64,
        high: f64,
    },
    /// A direction uniform on the unit sphere (for `initial_offset_direction` only).
    Sphere,
}

/// What a campaign may perturb.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Multiplies each arm-carried body's mass and its rotational inertia (a denser body of the
    /// same shape), one draw per body.
    LinkMassScale,
    /// Added to each body's centre of mass, m, one draw per component.
    LinkComOffset,
    /// Multiplies each body's rotational inertia about its centre of mass.
    LinkInertiaScale,
    /// Multiply each arm joint's rotor inertia, viscous damping and Coulomb friction loss.
    ArmatureScale,
    DampingScale,
    FrictionlossScale,
    /// Multiplies `[plant.friction]`'s scale.
    FrictionScale,
    /// Multiplies each joint's friction-law level (Gaz φ₁, or the Stribeck Coulomb and stiction
    /// levels), one draw per joint.
    FrictionCoefficientScale,
    /// Each payload disturbance's mass, kg.
    PayloadMass,
    /// Added to each payload's centre of mass (end-effector frame), m, per component.
    PayloadComOffset,
    /// The measurement disturbance's joint-angle noise (rad) and bias (rad, per joint).
    MeasurementNoiseQ,
    MeasurementBiasQ,
    /// Multiplies the length of `[initial] offset_position`.
    InitialOffsetScale,
    /// Turns `[initial] offset_position` to a random direction, keeping its length.
    InitialOffsetDirection,
    /// Shifts the trajectory in time by this many seconds (its phase).
    TrajectoryPhase,
}

impl Quantity {
    pub const ALL: [Self; 15] = [
        Self::LinkMassScale,
        Self::LinkComOffset,
        Self::LinkInertiaScale,
        Self::ArmatureScale,
        Self::DampingScale,
        Self::FrictionlossScale,
        Self::FrictionScale,
        Self::FrictionCoefficientScale,
        Self::PayloadMass,
        Self::PayloadComOffset,
        Self::MeasurementNoiseQ,
        Self::MeasurementBiasQ,
        Self::InitialOffsetScale,
        Self::InitialOffsetDirection,
        Self::TrajectoryPhase,
    ];

    /// The key in `[randomize]`.
    pub fn key(self) -> &'static str {
        match self {
            Self::LinkMassScale => "link_mass_scale",
            Self::LinkComOffset => "link_com_offset",
            Self::LinkInertiaScale => "link_inertia_scale",
            Self::ArmatureScale => "armature_scale",
            Self::DampingScale => "damping_scale",
            Self::FrictionlossScale => "frictionloss_scale",
            Self::FrictionScale => "friction_scale",
            Self::FrictionCoefficientScale => "friction_coefficient_scale",
            Self::PayloadMass => "payload_mass",
            Self::PayloadComOffset => "payload_com_offset",
            Self::MeasurementNoiseQ => "measurement_noise_q",
            Self::MeasurementBiasQ => "measurement_bias_q",
            Self::InitialOffsetScale => "initial_offset_scale",
            Self::InitialOffsetDirection => "initial_offset_direction",
            Self::TrajectoryPhase => "trajectory_phase",
        }
    }

    /// Whether the quantity is a factor, which must stay positive.
    pub fn is_scale(self) -> bool {
        matches!(
            self,
            Self::LinkMassScale
                | Self::LinkInertiaScale
                | Self::ArmatureScale
                | Self::DampingScale
                | Self::FrictionlossScale
                | Self::FrictionScale
                | Self::FrictionCoefficientScale
                | Self::InitialOffsetScale
        )
    }
}

/// A checked `[randomize]` table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Randomization {
    pub samples: usize,
    pub seed: u64,
    /// The k samples nearest to failing, re-run with recording.
    pub worst: usize,
    pub quantities: Vec<(Quantity, Distribution)>,
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash of `x`.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The random stream of quantity `quantity` in sample `sample` of a campaign seeded `seed`.
pub fn stream(seed: u64, sample: usize, quantity: Quantity) -> StdRng {
    let tag = Quantity::ALL
        .iter()
        .position(|q| *q == quantity)
        .unwrap_or(0) as u64;
    StdRng::seed_from_u64(mix(mix(mix(seed) ^ sample as u64) ^ tag))
}

impl Distribution {
    /// One draw (for `Sphere`, use [`Distribution::direction`]).
    pub fn draw(&self, rng: &mut StdRng) -> f64 {
        match *self {
            Self::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            Self::LogUniform { low, high } => {
                (low.ln() + (high.ln() - low.ln()) * rng.random::<f64>()).exp()
            }
            Self::Normal {
                mean,
                std,
                truncate,
            } => {
                let normal = |rng: &mut StdRng| {
                    // Box–Muller; 1 − u avoids ln 0.
                    let (u, v): (f64, f64) = (rng.random(), rng.random());
                    mean + std * (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
                };
                match truncate {
                    None => normal(rng),
                    Some([lo, hi]) => {
                        for _ in 0..10_000 {
                            let x = normal(rng);
                            if (lo..=hi).contains(&x) {
                                return x;
                            }
                        }
                        // The interval holds almost none of the mass: its nearer end.
                        mean.clamp(lo, hi)
                    }
                }
            }
            Self::Sphere => 0.0,
        }
    }

    /// A unit vector uniform on the sphere (Marsaglia's method via normal coordinates).
    pub fn direction(rng: &mut StdRng) -> [f64; 3] {
        loop {
            let v: [f64; 3] = [0, 1, 2].map(|_| 2.0 * rng.random::<f64>() - 1.0);
            let r2 = v.iter().map(|x| x * x).sum::<f64>();
            if r2 > 1e-12 && r2 <= 1.0 {
                let r = r2.sqrt();
                return v.map(|x| x / r);
            }
        }
    }

    /// The smallest value a draw can take (−∞ when unbounded).
    pub fn lowest(&self) -> f64 {
        match *self {
            Self::Uniform { low, .. } | Self::LogUniform { low, .. } => low,
            Self::Normal {
                truncate: Some([lo, _]),
                ..
            } => lo,
            Self::Normal { truncate: None, .. } => f64::NEG_INFINITY,
            Self::Sphere => 0.0,
        }
    }
}

impl Randomization {
    /// The distribution of `quantity`, if the campaign perturbs it.
    pub fn of(&self, quantity: Quantity) -> Option<&Distribution> {
        self.quantities
            .iter()
            .find(|(q, _)| *q == quantity)
            .map(|(_, d)| d)
    }

    /// `count` draws of `quantity` for sample `sample` (empty if it is not perturbed).
    pub fn draws(&self, sample: usize, quantity: Quantity, count: usize) -> Vec<f64> {
        let Some(distribution) = self.of(quantity) else {
            return Vec::new();
        };
        let mut rng = stream(self.seed, sample, quantity);
        match distribution {
            Distribution::Sphere => Distribution::direction(&mut rng).to_vec(),
            d => (0..count).map(|_| d.draw(&mut rng)).collect(),
        }
    }
}
