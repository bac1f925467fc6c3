//! `measurement_bias_q`: the measurement disturbance's joint-angle bias, rad, one draw per joint.

use crate::scenario::Disturbance;
use crate::scenario::{CampaignContext, Draws, RandomizedQuantity, Scenario};

pub struct MeasurementBiasQ;

impl RandomizedQuantity for MeasurementBiasQ {
    fn key(&self) -> &'static str {
        "measurement_bias_q"
    }

    fn lacking(&self, scenario: &CampaignContext<'_>) -> Option<&'static str> {
        (!scenario.has_measurement())
            .then_some("a measurement disturbance ([[disturbance]] kind = \"measurement\")")
    }

    fn perturb_scenario(&self, scenario: &mut Scenario, n: usize, draws: &mut Draws<'_>) {
        let bias = draws.take(n);
        for d in &mut scenario.disturbances {
            if let Disturbance::Measurement { bias_q, .. } = d {
                *bias_q = Some(bias.clone());
            }
        }
    }
}
