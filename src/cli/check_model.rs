//! `mjharness check-model --mjcf F.xml --urdf F.urdf [--site NAME] [--tip LINK]`

use std::process::ExitCode;
use std::sync::Arc;

use super::CommandResult;
use crate::models::BUILTIN_PANDA;
use crate::mujoco::ObjectKind;
use crate::sim::model_check::check_model;

#[derive(clap::Args)]
pub(super) struct Args {
    /// The plant: an MJCF file, or `builtin:panda`.
    #[arg(long, default_value = BUILTIN_PANDA)]
    mjcf: String,
    /// The controller's model: a URDF file, or `builtin:panda`.
    #[arg(long, default_value = BUILTIN_PANDA)]
    urdf: String,
    /// The MJCF site at the end effector (default: the model's only site).
    #[arg(long)]
    site: Option<String>,
    /// The URDF tip link (default: the single leaf).
    #[arg(long)]
    tip: Option<String>,
    /// Random configurations to compare.
    #[arg(long, default_value_t = 1000)]
    samples: usize,
}

/// Most configurations `--samples` may ask for (about a minute of work).
const MAX_SAMPLES: usize = 10_000_000;

/// Exit 0 when the two descriptions match, 1 when they differ, 2 on bad input.
pub(super) fn run(args: &Args) -> CommandResult {
    if args.samples > MAX_SAMPLES {
        return Err(format!(
            "--samples {} is more than {MAX_SAMPLES} configurations; the comparison needs far fewer",
            args.samples
        )
        .into());
    }
    let model = Arc::new(super::load_model(&args.mjcf)?);
    let chain = super::load_chain(&args.urdf, args.tip.as_deref())?;
    let site = match &args.site {
        Some(site) => site.clone(),
        None if model.nsite() == 1 => model.name(ObjectKind::Site, 0),
        None => {
            return Err(format!(
                "{} has {} sites; name the end-effector site with --site",
                model.source_name(),
                model.nsite()
            )
            .into());
        }
    };
    let report = check_model(model, &site, &chain, args.samples.max(1), 0x5eed)?;
    say_part!("{report}");
    Ok(if report.passes() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
