//! What the harness costs on a scenario (`mjharness bench`): the plant alone, replaying the
//! torques the closed loop applied, against the controller's ticks replayed on the states the
//! closed loop saw, and the whole closed loop. Every figure is a wall-clock time per physics step
//! (or per tick) measured in the same process, so their ratios are what to compare.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::run::{Observer, Run, TickSample};
use crate::plant::PlantError;
use crate::trajectory::DesiredState;

/// What one closed-loop pass saw at each tick: the controller's input and the torque applied.
#[derive(Default)]
pub struct TickTrace {
    time: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    desired: Vec<DesiredState>,
    applied: Vec<Vec<f64>>,
}

impl TickTrace {
    pub fn ticks(&self) -> usize {
        self.time.len()
    }
}

impl Observer for TickTrace {
    fn tick(&mut self, s: &TickSample<'_>) {
        self.time.push(s.time);
        self.q.push(s.q.to_vec());
        self.qd.push(s.qd.to_vec());
        self.desired.push(*s.desired);
        self.applied.push(s.applied_torque.to_vec());
    }
}

/// Runs `run` once, recording what the bench replays.
pub fn trace(run: Run) -> TickTrace {
    let mut trace = TickTrace::default();
    run.execute(&mut [&mut trace], &AtomicBool::new(false));
    trace
}

/// Seconds per physics step of the plant alone: a freshly prepared `run`'s plant stepped with the
/// torques `trace` applied, held over each control period as the closed loop holds them; with
/// `truth`, the true end-effector pose is read at each tick as the loop reads it.
pub fn plant_alone(mut run: Run, trace: &TickTrace, truth: bool) -> Result<f64, PlantError> {
    let steps_per_tick = run.steps_per_tick;
    let start = Instant::now();
    let mut steps = 0usize;
    for torque in &trace.applied {
        if truth {
            std::hint::black_box(run.plant.end_effector_pose()?);
        }
        run.plant.apply_torques(torque)?;
        for _ in 0..steps_per_tick {
            run.plant.step()?;
            steps += 1;
        }
    }
    Ok(start.elapsed().as_secs_f64() / steps.max(1) as f64)
}

/// Seconds per tick of the controller alone, replayed on the states and references of `trace`
/// (a fresh controller from a freshly prepared run, so its adaptation follows the same path).
pub fn controller_alone(mut run: Run, trace: &TickTrace) -> f64 {
    let dt = run.control_period();
    let start = Instant::now();
    for k in 0..trace.ticks() {
        if run
            .controller
            .tick(
                trace.time[k],
                &trace.q[k],
                &trace.qd[k],
                &trace.desired[k],
                dt,
            )
            .is_err()
        {
            break;
        }
    }
    start.elapsed().as_secs_f64() / trace.ticks().max(1) as f64
}

/// Seconds per physics step of the whole closed loop with `observers`, and the simulated time.
pub fn closed_loop(run: Run, observers: &mut [&mut dyn Observer]) -> (f64, f64) {
    let timestep = run.plant.timestep();
    let start = Instant::now();
    let report = run.execute(observers, &AtomicBool::new(false));
    let wall = start.elapsed().as_secs_f64();
    let simulated = report.metrics.simulated_time;
    (wall / (simulated / timestep).round().max(1.0), simulated)
}
