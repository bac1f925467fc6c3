//! `kind = "computed-torque"`: resolved-acceleration computed torque with the nominal model
//! ([`crate::control::computed_torque`]), critically damped at 10 rad/s by default.

use std::any::Any;
use std::sync::Arc;

use super::baseline::{self, BaselineDefaults, BaselineSpec};
use super::{ControllerConfig, ControllerContext, ControllerKind};
use crate::config::{KindTable, ScenarioError};
use crate::control::{ComputedTorqueController, Controller};

const DEFAULTS: BaselineDefaults = BaselineDefaults {
    kp: [100.0; 6],
    damping_ratio: Some(1.0),
    kd: [0.0; 6],
    null_damping: 10.0,
    takes_posture: false,
};

/// The kind.
pub struct ComputedTorque;

/// Its checked gains.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputedTorqueSpec(pub BaselineSpec);

impl ControllerKind for ComputedTorque {
    fn name(&self) -> &str {
        "computed-torque"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn ControllerConfig>, ScenarioError> {
        Ok(Arc::new(ComputedTorqueSpec(baseline::check(
            table, &DEFAULTS,
        )?)))
    }
}

impl ControllerConfig for ComputedTorqueSpec {
    fn kind(&self) -> &str {
        "computed-torque"
    }

    fn build(
        &self,
        mut context: ControllerContext<'_>,
    ) -> Result<Box<dyn Controller>, ScenarioError> {
        let (gains, null_space) = self.0.parts(&mut context, None)?;
        Ok(Box::new(ComputedTorqueController::new(
            context.chain,
            gains,
            null_space,
        )))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
