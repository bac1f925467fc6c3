//! `mjharness info MODEL.xml`

use std::process::ExitCode;

use super::CommandResult;
use crate::mujoco::ModelSummary;

#[derive(clap::Args)]
pub(super) struct Args {
    /// MJCF file, or `builtin:panda` for the embedded plant.
    model: String,
}

pub(super) fn run(args: &Args) -> CommandResult {
    let model = super::load_model(&args.model)?;
    say_part!("{}", ModelSummary::of(&model));
    Ok(ExitCode::SUCCESS)
}
