//! `mjharness simulate`: a passive run of the plant (zero torques), the main job until a controller
//! closes the loop.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use super::CommandResult;
use crate::models::BUILTIN_PANDA;
use crate::mujoco::MujocoPlant;
use crate::plant::Plant;

#[derive(clap::Args)]
pub(super) struct Args {
    /// MJCF file, or `builtin:panda` for the embedded plant.
    #[arg(long, default_value = BUILTIN_PANDA)]
    model: String,
    /// Load the file with this integrator instead of the one it names (Euler, RK4, implicit).
    #[arg(long)]
    integrator: Option<String>,
    /// Simulated time, s.
    #[arg(long, default_value_t = 2.0)]
    duration: f64,
    /// Refuse a simulation that needs more physics steps than this.
    #[arg(long, default_value_t = super::DEFAULT_MAX_STEPS, value_parser = super::parse_max_steps)]
    max_steps: f64,
}

pub(super) fn run(args: &Args) -> CommandResult {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        return Err(format!(
            "--duration must be a positive number of seconds, got {}",
            args.duration
        )
        .into());
    }
    let mut model = super::load_model(&args.model, args.integrator.as_deref())?;
    model.set_energy_enabled(true);
    let model = Arc::new(model);
    let steps = args.duration / model.timestep();
    if steps > args.max_steps {
        return Err(format!(
            "the simulation needs {steps:.3e} physics steps ({} s at a {} s timestep), more than \
             --max-steps {:.0e}",
            args.duration,
            model.timestep(),
            args.max_steps
        )
        .into());
    }
    let mut plant = MujocoPlant::new(model.clone())?;
    // Start at mid-range of every limited joint, at rest.
    let start: Vec<f64> = plant
        .arm()
        .joints
        .iter()
        .map(|&j| {
            let r = &model.jnt_range()[2 * j..2 * j + 2];
            if model.jnt_limited(j) {
                0.5 * (r[0] + r[1])
            } else {
                0.0
            }
        })
        .collect();
    plant.set_state(&start, &vec![0.0; start.len()])?;
    let zero = vec![0.0; plant.dof()];
    plant.apply_torques(&zero)?;

    say!(
        "passive simulation of {} (MuJoCo {}), {} joints, timestep {} s, zero joint torques",
        model.source_name(),
        crate::mujoco::version(),
        plant.dof(),
        plant.timestep()
    );
    say!(
        "{:>8} {:>12} {:>12} {:>12}",
        "t (s)",
        "|qd| rad/s",
        "E_pot (J)",
        "E_kin (J)"
    );
    let steps = (args.duration / plant.timestep()).round() as usize;
    let report_every = (steps / 10).max(1);
    let wall = Instant::now();
    for i in 0..=steps {
        if i % report_every == 0 || i == steps {
            let data = plant.data_mut();
            let (potential, kinetic) = data.energy()?;
            let speed = data.qvel().iter().map(|v| v * v).sum::<f64>().sqrt();
            say!(
                "{:>8.3} {speed:>12.5} {potential:>12.5} {kinetic:>12.5}",
                data.time()
            );
        }
        if i < steps {
            plant.step()?;
        }
    }
    let elapsed = wall.elapsed().as_secs_f64();
    say!(
        "simulated {:.3} s in {:.3} s wall time ({:.0}x real time)",
        plant.time(),
        elapsed,
        plant.time() / elapsed.max(1e-9)
    );
    Ok(ExitCode::SUCCESS)
}
