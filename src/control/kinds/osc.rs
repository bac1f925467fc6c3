//! `kind = "osc"`: operational-space control with a null-space posture (robosuite's `OSC_POSE`,
//! [`crate::control::osc`]). Without a posture or a sub-task it holds the start configuration.

use std::any::Any;
use std::sync::Arc;

use super::baseline::{self, BaselineDefaults, BaselineSpec};
use super::{ControllerConfig, ControllerContext, ControllerKind};
use crate::config::{KindTable, ScenarioError};
use crate::control::{Controller, OperationalSpaceController};

/// The stiffness of osc's posture toward the start configuration, when the scenario gives neither
/// a posture nor a sub-task (robosuite's kp_null).
pub const OSC_START_POSTURE_STIFFNESS: f64 = 10.0;

/// robosuite's `OSC_POSE` defaults: K_p = 150, critically damped; its null-space posture has
/// kp_null = 10 and kd_null = 2√10.
const DEFAULTS: BaselineDefaults = BaselineDefaults {
    kp: [150.0; 6],
    damping_ratio: Some(1.0),
    kd: [0.0; 6],
    null_damping: 6.324_555_320_336_759,
    takes_posture: true,
};

/// The kind.
pub struct Osc;

/// Its checked gains.
#[derive(Debug, Clone, PartialEq)]
pub struct OscSpec(pub BaselineSpec);

impl ControllerKind for Osc {
    fn name(&self) -> &str {
        "osc"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn ControllerConfig>, ScenarioError> {
        Ok(Arc::new(OscSpec(baseline::check(table, &DEFAULTS)?)))
    }
}

impl ControllerConfig for OscSpec {
    fn kind(&self) -> &str {
        "osc"
    }

    fn build(
        &self,
        mut context: ControllerContext<'_>,
    ) -> Result<Box<dyn Controller>, ScenarioError> {
        let (gains, null_space) = self
            .0
            .parts(&mut context, Some(OSC_START_POSTURE_STIFFNESS))?;
        Ok(Box::new(OperationalSpaceController::new(
            context.chain,
            gains,
            null_space,
        )))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
