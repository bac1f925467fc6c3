//! `mjharness rrd-info FILE.rrd`: reads a recording back with Rerun's decoder and lists its
//! entities and row counts (a quick check that a file is complete and readable).

use std::path::PathBuf;
use std::process::ExitCode;

use super::CommandResult;
use crate::record::read_rrd;

#[derive(clap::Args)]
pub(super) struct Args {
    /// The recording to read.
    file: PathBuf,
}

pub(super) fn run(args: &Args) -> CommandResult {
    let contents = read_rrd(&args.file)?;
    say!(
        "{}: {} entities, blueprint {}",
        args.file.display(),
        contents.rows.len(),
        if contents.has_blueprint {
            "present"
        } else {
            "absent"
        }
    );
    for (entity, rows) in &contents.rows {
        say!("  {rows:>8}  {entity}");
    }
    Ok(ExitCode::SUCCESS)
}
