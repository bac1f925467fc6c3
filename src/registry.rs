//! The extensions a process knows: controller kinds and plant-side friction laws, by name. The built-in ones are registered
//! in [`Registry::builtin`], one line each, exactly as a user's crate registers its own before
//! handing the registry to [`crate::cli::main_with`]:
//!
//! ```ignore
//! fn main() -> std::process::ExitCode {
//!     mjharness::cli::main_with(Registry::builtin().with_controller(my_kind()))
//! }
//! ```
//!
//! Scenario loading reads the process's registry ([`Registry::current`]): the one installed by
//! [`Registry::install`], else the built-in one.

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use crate::control::kinds::{self, ControllerKind};
use crate::plant::friction::{self, FrictionKind};

/// Controller kinds and plant-side friction laws, by name.
#[derive(Clone)]
pub struct Registry {
    controllers: BTreeMap<String, Arc<dyn ControllerKind>>,
    frictions: BTreeMap<String, Arc<dyn FrictionKind>>,
}

static INSTALLED: OnceLock<Registry> = OnceLock::new();

/// The kind a `[controller]` table without `kind` names: the paper's law.
pub const DEFAULT_CONTROLLER_KIND: &str = "adaptive";

impl Registry {
    /// No kinds at all.
    pub fn empty() -> Self {
        Self {
            controllers: BTreeMap::new(),
            frictions: BTreeMap::new(),
        }
    }

    /// The kinds mjharness ships.
    pub fn builtin() -> Self {
        Self::empty()
            .with_controller(kinds::adaptive::Adaptive)
            .with_controller(kinds::osc::Osc)
            .with_controller(kinds::computed_torque::ComputedTorque)
            .with_controller(kinds::pd_gravity::PdGravity)
            .with_friction(friction::gaz::GazKind)
            .with_friction(friction::stribeck::StribeckKind)
    }

    /// This registry with `kind` added.
    ///
    /// # Panics
    /// When a kind of that name is registered already, or the name is not lower-case ASCII
    /// words joined by `-` (it appears in run names, file names and reports).
    pub fn with_controller(mut self, kind: impl ControllerKind + 'static) -> Self {
        let name = checked_name("controller kind", kind.name());
        let previous = self.controllers.insert(name.clone(), Arc::new(kind));
        assert!(
            previous.is_none(),
            "controller kind {name:?} is registered twice"
        );
        self
    }

    /// This registry with the friction law `law` added.
    ///
    /// # Panics
    /// As [`Registry::with_controller`].
    pub fn with_friction(mut self, law: impl FrictionKind + 'static) -> Self {
        let name = checked_name("friction law", law.name());
        let previous = self.frictions.insert(name.clone(), Arc::new(law));
        assert!(
            previous.is_none(),
            "friction law {name:?} is registered twice"
        );
        self
    }

    /// The friction law of this name.
    pub fn friction(&self, name: &str) -> Option<&dyn FrictionKind> {
        self.frictions.get(name).map(|k| k.as_ref())
    }

    /// Every friction law, by name.
    pub fn frictions(&self) -> impl Iterator<Item = &dyn FrictionKind> {
        self.frictions.values().map(|k| k.as_ref())
    }

    /// The controller kind of this name.
    pub fn controller(&self, name: &str) -> Option<&dyn ControllerKind> {
        self.controllers.get(name).map(|k| k.as_ref())
    }

    /// Every controller kind, by name.
    pub fn controllers(&self) -> impl Iterator<Item = &dyn ControllerKind> {
        self.controllers.values().map(|k| k.as_ref())
    }

    /// Makes this the process's registry. Fails (returning it) once a registry is in use: install
    /// before loading any scenario.
    pub fn install(self) -> Result<(), Self> {
        INSTALLED.set(self)
    }

    /// The process's registry: the installed one, else (from then on) the built-in one.
    pub fn current() -> &'static Registry {
        INSTALLED.get_or_init(Registry::builtin)
    }
}

/// `name`, which must be lower-case words joined by `-` (it appears in run names, file names and
/// reports).
fn checked_name(what: &str, name: &str) -> String {
    let well_formed = !name.is_empty()
        && name.split('-').all(|w| {
            !w.is_empty()
                && w.bytes()
                    .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit())
        });
    assert!(
        well_formed,
        "{what} {name:?}: a name is lower-case words joined by '-'"
    );
    name.to_string()
}
