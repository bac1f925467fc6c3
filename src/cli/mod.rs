//! The `mjharness` command line.

/// `println!` that never panics: output to a closed pipe (`mjharness … | head`) or a full disk is
/// dropped quietly; the files written and the exit code still tell the outcome.
macro_rules! say {
    () => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock());
    }};
    ($($arg:tt)+) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)+);
    }};
}

/// `print!` that never panics (see [`say`]).
macro_rules! say_part {
    ($($arg:tt)+) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)+);
    }};
}

/// `eprintln!` that never panics: a closed stderr loses the message, not the run.
macro_rules! complain {
    () => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock());
    }};
    ($($arg:tt)+) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)+);
    }};
}

mod check_model;
mod info;
mod inspect;
mod logging;
mod progress;
mod rrd_info;
mod run;
mod simulate;
mod study;
mod suite;

use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::models::ModelSource;
use crate::mujoco::Model;
use crate::robot::Chain;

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
    /// Run a scenario: its controller on the plant, with a recording, summary and verdict.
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
            complain!("error: {err}");
            ExitCode::from(2)
        }
    }
}

/// Most physics steps a run may take unless `--max-steps` says otherwise: about a quarter of an
/// hour of the default scenario's wall time.
const DEFAULT_MAX_STEPS: f64 = 1e8;

/// Refuses a run whose work exceeds `max_steps` physics steps, printing the estimate.
fn check_work(run: &crate::sim::Run, max_steps: f64) -> Result<(), String> {
    let steps = run.physics_steps();
    if steps > max_steps {
        Err(format!(
            "{}: the run needs {steps:.3e} physics steps ({} s at a {} s timestep), more than \
             --max-steps {max_steps:.0e}",
            run.scenario.source,
            run.scenario.duration,
            crate::plant::Plant::timestep(&run.plant)
        ))
    } else {
        Ok(())
    }
}

/// What a subcommand returns: its exit code, or an error printed as `error: ...` with exit code 2.
type CommandResult = Result<ExitCode, Box<dyn std::error::Error>>;

/// An MJCF path or `builtin:panda`.
fn load_model(spec: &str) -> Result<Model, Box<dyn std::error::Error>> {
    Ok(ModelSource::from_spec(spec, Path::new(""))?.load_mjcf()?)
}

/// A URDF path or `builtin:panda`, with an optional tip link.
fn load_chain(spec: &str, tip: Option<&str>) -> Result<Chain, Box<dyn std::error::Error>> {
    Ok(ModelSource::from_spec(spec, Path::new(""))?.load_urdf(tip)?)
}
