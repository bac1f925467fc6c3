//! `kind = "pd-gravity"`: a task-space PD through Jᵀ plus nominal gravity compensation
//! ([`crate::control::pd_gravity`]). Its gains are N/m, N·m/rad and N·s/m, N·m·s/rad: it has no
//! unit-mass task dynamics, so it takes `kd`, not a damping ratio.

use std::any::Any;
use std::sync::Arc;

use super::baseline::{self, BaselineDefaults, BaselineSpec};
use super::{ControllerConfig, ControllerContext, ControllerKind};
use crate::config::{KindTable, ScenarioError};
use crate::control::{Controller, PdGravityController};

const DEFAULTS: BaselineDefaults = BaselineDefaults {
    kp: [3000.0, 3000.0, 3000.0, 150.0, 150.0, 150.0],
    damping_ratio: None,
    kd: [100.0, 100.0, 100.0, 8.0, 8.0, 8.0],
    null_damping: 2.0,
    takes_posture: false,
};

/// The kind.
pub struct PdGravity;

/// Its checked gains.
#[derive(Debug, Clone, PartialEq)]
pub struct PdGravitySpec(pub BaselineSpec);

impl ControllerKind for PdGravity {
    fn name(&self) -> &str {
        "pd-gravity"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn ControllerConfig>, ScenarioError> {
        Ok(Arc::new(PdGravitySpec(baseline::check(table, &DEFAULTS)?)))
    }
}

impl ControllerConfig for PdGravitySpec {
    fn kind(&self) -> &str {
        "pd-gravity"
    }

    fn build(
        &self,
        mut context: ControllerContext<'_>,
    ) -> Result<Box<dyn Controller>, ScenarioError> {
        let (gains, null_space) = self.0.parts(&mut context, None)?;
        Ok(Box::new(PdGravityController::new(
            context.chain,
            gains,
            null_space,
        )))
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
