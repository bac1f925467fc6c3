//! What the controller measures when a scenario disturbs it: θ + bias + noise and θ̇ + noise,
//! optionally some control ticks old. Deterministic for a given seed.

use std::collections::VecDeque;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

pub struct Measurement {
    noise_q: f64,
    noise_qd: f64,
    bias: Vec<f64>,
    delay_ticks: usize,
    rng: StdRng,
    history: VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Measurement {
    pub fn new(noise_q: f64, noise_qd: f64, bias: Vec<f64>, delay_ticks: usize, seed: u64) -> Self {
        Self {
            noise_q,
            noise_qd,
            bias,
            delay_ticks,
            rng: StdRng::seed_from_u64(seed),
            history: VecDeque::with_capacity(delay_ticks + 1),
        }
    }

    /// A standard normal sample (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1: f64 = self.rng.random_range(f64::MIN_POSITIVE..1.0);
        let u2: f64 = self.rng.random();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// The state the controller sees this tick, given the true one. Until `delay_ticks` samples
    /// exist, the oldest available is used.
    pub fn observe(&mut self, q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut q_seen: Vec<f64> = q.iter().zip(&self.bias).map(|(x, b)| x + b).collect();
        for x in &mut q_seen {
            *x += self.noise_q * self.normal();
        }
        let mut qd_seen = qd.to_vec();
        for v in &mut qd_seen {
            *v += self.noise_qd * self.normal();
        }
        self.history.push_back((q_seen, qd_seen));
        while self.history.len() > self.delay_ticks + 1 {
            self.history.pop_front();
        }
        self.history.front().cloned().expect("just pushed")
    }
}
