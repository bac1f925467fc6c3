//! Timed plant-side disturbances: a payload step and a force pulse are recovered from.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use mjharness::scenario::{DEFAULT_SCENARIO, load_scenario_str};
use mjharness::sim::{Event, Observer, Run, RunReport, TickSample};

#[derive(Default)]
struct Errors {
    samples: Vec<(f64, f64)>,
    events: Vec<(f64, Event)>,
}

impl Observer for Errors {
    fn tick(&mut self, s: &TickSample<'_>) {
        self.samples.push((s.time, s.output.errors.e_p.norm()));
    }
    fn event(&mut self, time: f64, event: &Event) {
        self.events.push((time, event.clone()));
    }
}

fn run_with(disturbance: &str) -> (RunReport, Errors) {
    let text = DEFAULT_SCENARIO.replace("[criteria]", &format!("{disturbance}\n\n[criteria]"));
    let scenario = load_scenario_str("disturbed.toml", &text, Path::new("")).expect("scenario");
    let mut errors = Errors::default();
    let report = Run::prepare(scenario)
        .expect("setup")
        .execute(&mut [&mut errors], &AtomicBool::new(false));
    (report, errors)
}

fn max_between(e: &Errors, from: f64, to: f64) -> f64 {
    e.samples
        .iter()
        .filter(|(t, _)| *t >= from && *t < to)
        .map(|(_, x)| *x)
        .fold(0.0, f64::max)
}

#[test]
fn a_payload_step_is_recovered_by_adaptation_within_two_seconds() {
    // A 3 kg tool welded to the flange at t = 4 s (four times the Franka hand of panda-facts.md).
    let (report, e) = run_with(
        "[[disturbance]]\nkind = \"payload\"\ntime = 4.0\nmass = 3.0\ncom = [0.0, 0.0, 0.05]\ninertia = [0.004, 0.004, 0.002]",
    );
    let (_, clean) = run_with("");
    assert!(
        e.events
            .iter()
            .any(|(t, ev)| matches!(ev, Event::PayloadAttached { .. })
                && (*t - 4.0).abs() <= 1e-3 + 1e-9)
    );
    let before = max_between(&e, 3.0, 4.0);
    let spike = max_between(&e, 4.0, 5.0);
    let clean_spike = max_between(&clean, 4.0, 5.0);
    assert!(
        spike > 1.5 * clean_spike,
        "the payload disturbs the tracking: {spike:.3e} vs {clean_spike:.3e} m without it"
    );
    assert!(spike > before);
    println!(
        "payload: ‖e_p‖ before {before:.3e}, after the step {spike:.3e}, from t = 6 s {:.3e} m",
        max_between(&e, 6.0, 10.0)
    );
    // Back below the default criterion (1 mm) from 2 s after the step on, to the end.
    let after = max_between(&e, 6.0, 10.0);
    assert!(after < 1e-3, "recovered: {after:.3e} m");
    assert!(
        report.criteria[0].passed,
        "the position criterion is met again: {:?}",
        report.criteria[0]
    );
    // The probe's truth now includes the payload: its mass shows in link 7's true φ.
    assert!((report.true_phi[12 * 6] - (0.735522 + 3.0)).abs() < 1e-6);
}

#[test]
fn a_force_pulse_is_rejected_and_logged() {
    let (report, e) = run_with(
        "[[disturbance]]\nkind = \"force-pulse\"\ntime = 4.0\nduration = 0.2\nforce = [0.0, 0.0, -30.0]",
    );
    let (_, clean) = run_with("");
    assert!(
        e.events
            .iter()
            .any(|(_, ev)| matches!(ev, Event::ForcePulseStarted { .. }))
    );
    let spike = max_between(&e, 4.0, 4.5);
    assert!(
        spike > 3.0 * max_between(&clean, 4.0, 4.5),
        "a 30 N push moves the hand: {spike:.3e} m"
    );
    assert!(max_between(&e, 6.0, 10.0) < 1e-3);
    assert!(report.passed);
}

#[test]
fn measurement_noise_and_delay_are_seeded_and_felt_by_the_controller() {
    let (noisy, _) = run_with(
        "[[disturbance]]\nkind = \"measurement\"\nnoise_q = 1e-4\nnoise_qd = 1e-2\ndelay_ticks = 2\nseed = 7",
    );
    let (again, _) = run_with(
        "[[disturbance]]\nkind = \"measurement\"\nnoise_q = 1e-4\nnoise_qd = 1e-2\ndelay_ticks = 2\nseed = 7",
    );
    let (clean, _) = run_with("");
    assert_eq!(
        noisy.metrics.position_error.rms, again.metrics.position_error.rms,
        "seeded: deterministic"
    );
    assert!(
        noisy.metrics.filtered_error.expect("‖r‖").window_rms
            > 2.0 * clean.metrics.filtered_error.expect("‖r‖").window_rms
    );
}

#[test]
fn a_sensor_bias_run_reports_and_judges_the_true_error_beside_the_measured_one() {
    // 5 mrad of bias on joint 2: the controller tracks its own (wrong) view of the arm perfectly
    // well, while the real flange sits millimetres away.
    let (biased, _) = run_with(
        "[[disturbance]]\nkind = \"measurement\"\nbias_q = [0.0, 0.005, 0.0, 0.0, 0.0, 0.0, 0.0]\nseed = 1",
    );
    let m = &biased.metrics;
    let measured = m.controller_position_error.window_max;
    let truth = m.position_error;
    assert!(
        measured < 1e-3,
        "the controller's view converges: {measured:e}"
    );
    assert!(
        truth.window_max > 2e-3,
        "the true flange is off by the bias: {:e}",
        truth.window_max
    );
    let failed: Vec<&str> = biased
        .criteria
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(
        failed,
        ["final-window max ‖e_p‖ (m)", "final-window max ‖e_v‖"],
        "the criteria judge the true end effector: {:?}",
        biased.criteria
    );
    assert!(
        m.controller_orientation_error.window_max < 1e-3,
        "the view looks converged"
    );
    assert!(!biased.passed);
    // The Lyapunov probe sees both: V from the controller's view, and from the true state.
    let view = m.lyapunov.expect("V (measured)");
    let true_state = m.lyapunov_true_state.expect("V (true state)");
    assert!(
        true_state.final_value > view.final_value,
        "{true_state:?} vs {view:?}"
    );
    // Without a measurement disturbance the controller sees the true state: no second V.
    let (clean, _) = run_with("");
    assert!(clean.metrics.lyapunov_true_state.is_none());
}
