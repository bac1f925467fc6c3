//! `mjharness info MODEL.xml`

use std::process::ExitCode;

use super::CommandResult;
use crate::mujoco::ModelSummary;

#[derive(clap::Args)]
pub(super) struct Args {
    /// MJCF file, or `builtin:panda` for the embedded plant.
    model: String,
    /// Load the file with this integrator instead of the one it names (Euler, RK4, implicit):
    /// for a model written for a newer MuJoCo (`implicitfast`). The file is not changed.
    #[arg(long)]
    integrator: Option<String>,
}

pub(super) fn run(args: &Args) -> CommandResult {
    let model = super::load_model(&args.model, args.integrator.as_deref())?;
    say_part!("{}", ModelSummary::of(&model));
    Ok(ExitCode::SUCCESS)
}
