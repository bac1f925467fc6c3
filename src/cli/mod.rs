//! The `mjharness` command line.

mod check_model;
mod info;
mod inspect;
mod logging;
mod rrd_info;
mod run;
mod simulate;
mod study;
mod suite;

use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::models::ModelSource;
use crate::mujoco::{Model, MujocoError};
use crate::robot::{Chain, RobotModelError};

#[derive(Parser)]
#[command(
    name = "mjharness",
    version,
    about = "Validation harness for model-based control of redundant arms on MuJoCo"
)]
struct Cli {
    /// Print MuJoCo's warnings and the harness's progress messages.
    #[arg(long, short, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: the adaptive controller on the plant, with a recording, summary and verdict.
    Run(run::Args),
    /// Run many scenarios in parallel, with a JUnit XML and an overall summary.
    Suite(suite::Args),
    /// Print the joints, bodies, actuators, timestep and integrator of an MJCF model.
    Info(info::Args),
    /// Simulate the plant passively (zero joint torques) and report its motion and energy.
    Simulate(simulate::Args),
    /// Check that a URDF describes the same arm as an MJCF plant (kinematics, limits, inertias).
    CheckModel(check_model::Args),
    /// Print the controller's model (p, q, J, σ_min, M, V_m, G, Y, φ) at one state.
    Inspect(inspect::Args),
    /// Read a recording back and list its entities and row counts.
    RrdInfo(rrd_info::Args),
}

/// Exit codes: 0 success, 1 a run's criteria failed, 2 an error (bad input, engine failure).
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let _ = err.print();
            return if err.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    logging::init(cli.verbose);
    let outcome = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Suite(args) => suite::run(&args),
        Command::Info(args) => info::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::CheckModel(args) => check_model::run(&args),
        Command::Inspect(args) => inspect::run(&args),
        Command::RrdInfo(args) => rrd_info::run(&args),
    };
    match outcome {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::from(2)
        }
    }
}

/// What a subcommand returns: its exit code, or an error printed as `error: ...` with exit code 2.
type CommandResult = Result<ExitCode, Box<dyn std::error::Error>>;

/// An MJCF path or `builtin:panda`.
fn load_model(spec: &str) -> Result<Model, MujocoError> {
    ModelSource::from_spec(spec, Path::new("")).load_mjcf()
}

/// A URDF path or `builtin:panda`, with an optional tip link.
fn load_chain(spec: &str, tip: Option<&str>) -> Result<Chain, RobotModelError> {
    ModelSource::from_spec(spec, Path::new("")).load_urdf(tip)
}
