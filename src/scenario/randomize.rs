//! `[randomize]`: a campaign over plausible plants. Each perturbed quantity has a distribution;
//! sample k's draws depend only on (seed, k, the quantity's key), never on the order samples run
//! in, on `--jobs`, on sharding, on the other quantities or on the `rand` crate's version. Everything perturbed is the plant's (or the run's): the controller
//! still sees only its URDF.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;
use sha2::{Digest, Sha256};

/// A distribution of one perturbed quantity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "distribution", rename_all = "kebab-case")]
pub enum Distribution {
    Uniform {
        low: f64,
        high: f64,
    },
    /// Optionally truncated to [low, high] (sampled exactly, see [`truncated_standard_normal`]).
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

/// The random stream of one quantity in one sample: ChaCha20 (whose output is fixed by its
/// specification, not by a crate's version) seeded with SHA-256 of the campaign's seed, the
/// sample's index and the quantity's `[randomize]` key. Adding, removing or reordering other
/// quantities leaves this stream as it was.
pub struct Stream(ChaCha20Rng);

impl Stream {
    /// A uniform number in [0, 1): the top 53 bits of the next 64-bit word.
    pub fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform number in (0, 1].
    fn unit_open_below(&mut self) -> f64 {
        1.0 - self.unit()
    }

    /// A standard normal draw (Box–Muller's cosine branch).
    fn standard_normal(&mut self) -> f64 {
        let (u, v) = (self.unit_open_below(), self.unit());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// An exponential draw of rate 1.
    fn exponential(&mut self) -> f64 {
        -self.unit_open_below().ln()
    }
}

/// The random stream of quantity `quantity` in sample `sample` of a campaign seeded `seed`.
pub fn stream(seed: u64, sample: usize, quantity: Quantity) -> Stream {
    let mut hash = Sha256::new();
    hash.update(b"mjharness randomize stream 2\0");
    hash.update(seed.to_le_bytes());
    hash.update((sample as u64).to_le_bytes());
    hash.update(quantity.key().as_bytes());
    Stream(ChaCha20Rng::from_seed(hash.finalize().into()))
}

/// A standard normal draw conditioned on [a, b] (a ≤ b, both finite), exactly: rejection from
/// the normal itself, from a uniform, or from an exponential in a tail (Robert 1995, "Simulation
/// of truncated normal variables"), chosen so that every proposal is accepted with probability
/// above about 4 %. No fallback value: whatever the interval's mass, the draw has its law.
pub fn truncated_standard_normal(a: f64, b: f64, rng: &mut Stream) -> f64 {
    if a >= b {
        return a;
    }
    if a >= 0.0 {
        return upper_tail(a, b, rng);
    }
    if b <= 0.0 {
        return -upper_tail(-b, -a, rng);
    }
    // 0 inside: a wide interval holds at least 49 % of the mass; a narrow one is nearly flat.
    if b - a >= (std::f64::consts::TAU).sqrt() {
        loop {
            let z = rng.standard_normal();
            if (a..=b).contains(&z) {
                return z;
            }
        }
    }
    loop {
        let z = a + (b - a) * rng.unit();
        if rng.unit() <= (-0.5 * z * z).exp() {
            return z;
        }
    }
}

/// [`truncated_standard_normal`] on [a, b] with 0 ≤ a < b.
fn upper_tail(a: f64, b: f64, rng: &mut Stream) -> f64 {
    if (b - a) * a.max(1.0) <= 1.0 {
        // Narrow: uniform proposals, accepted with e^{(a² − z²)/2} ≥ e^{−1.5} (a ≥ 1) or e^{−2}.
        loop {
            let z = a + (b - a) * rng.unit();
            if rng.unit() <= (0.5 * (a - z) * (a + z)).exp() {
                return z;
            }
        }
    }
    // Wide: a + Exp(λ) with Robert's optimal λ, accepted with e^{−(z − λ)²/2}, and z ≤ b.
    let lambda = 0.5 * (a + (a * a + 4.0).sqrt());
    loop {
        let z = a + rng.exponential() / lambda;
        if z <= b && rng.unit() <= (-0.5 * (z - lambda) * (z - lambda)).exp() {
            return z;
        }
    }
}

impl Distribution {
    /// One draw (for `Sphere`, use [`Distribution::direction`]).
    pub fn draw(&self, rng: &mut Stream) -> f64 {
        match *self {
            Self::Uniform { low, high } => low + (high - low) * rng.unit(),
            Self::LogUniform { low, high } => {
                (low.ln() + (high.ln() - low.ln()) * rng.unit()).exp()
            }
            Self::Normal {
                mean,
                std,
                truncate: None,
            } => mean + std * rng.standard_normal(),
            Self::Normal {
                mean,
                std,
                truncate: Some([lo, hi]),
            } => {
                if std == 0.0 {
                    return mean;
                }
                let z = truncated_standard_normal((lo - mean) / std, (hi - mean) / std, rng);
                // Rounding in the rescaling may step an ulp outside.
                (mean + std * z).clamp(lo, hi)
            }
            Self::Sphere => 0.0,
        }
    }

    /// A unit vector uniform on the sphere (Marsaglia's method via normal coordinates).
    pub fn direction(rng: &mut Stream) -> [f64; 3] {
        loop {
            let v: [f64; 3] = [0, 1, 2].map(|_| 2.0 * rng.unit() - 1.0);
            let r2 = v.iter().map(|x| x * x).sum::<f64>();
            if r2 > 1e-12 && r2 <= 1.0 {
                let r = r2.sqrt();
                return v.map(|x| x / r);
            }
        }
    }

    /// The smallest and the largest value a draw can take (±∞ when unbounded).
    pub fn range(&self) -> [f64; 2] {
        match *self {
            Self::Uniform { low, high } | Self::LogUniform { low, high } => [low, high],
            Self::Normal {
                truncate: Some(interval),
                ..
            } => interval,
            Self::Normal { truncate: None, .. } => [f64::NEG_INFINITY, f64::INFINITY],
            Self::Sphere => [0.0, 0.0],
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
