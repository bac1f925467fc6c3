//! `measurement_noise_q`: the measurement disturbance's joint-angle noise, rad (one draw).

use crate::scenario::Disturbance;
use crate::scenario::{CampaignContext, DrawRule, Draws, RandomizedQuantity, Scenario};

pub struct MeasurementNoiseQ;

impl RandomizedQuantity for MeasurementNoiseQ {
    fn key(&self) -> &'static str {
        "measurement_noise_q"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::NonNegative
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.has_measurement())
            .then_some("a measurement disturbance ([[disturbance]] kind = \"measurement\")")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, _: usize, draws: &mut Draws<'_>) {
        let noise = draws.take(1);
        for d in &mut scenario.disturbances {
            if let (Disturbance::Measurement { noise_q, .. }, Some(&x)) = (d, noise.first()) {
                *noise_q = x;
            }
        }
    }
}
