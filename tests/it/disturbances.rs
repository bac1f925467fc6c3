//! Timed plant-side disturbances: a payload step and a force pulse are recovered from.

use mjharness::registry::Registry;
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
    let scenario = load_scenario_str("disturbed.toml", &text, Path::new(""), &Registry::builtin())
        .expect("scenario");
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
    assert!(e.events.iter().any(|(t, ev)| matches!(
        ev,
        Event::Disturbed {
            kind: "payload",
            ..
        }
    ) && (*t - 4.0).abs() <= 1e-3 + 1e-9));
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
    assert!(e.events.iter().any(|(_, ev)| matches!(
        ev,
        Event::Disturbed {
            kind: "force-pulse",
            ..
        }
    )));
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
        "[[disturbance]]\nkind = \"measurement-noise\"\nq = 1e-4\nqd = 1e-2\nseed = 7\n\n[[disturbance]]\nkind = \"measurement-delay\"\nticks = 2",
    );
    let (again, _) = run_with(
        "[[disturbance]]\nkind = \"measurement-noise\"\nq = 1e-4\nqd = 1e-2\nseed = 7\n\n[[disturbance]]\nkind = \"measurement-delay\"\nticks = 2",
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
        "[[disturbance]]\nkind = \"measurement-bias\"\nq = [0.0, 0.005, 0.0, 0.0, 0.0, 0.0, 0.0]",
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

/// Loads the default scenario with `disturbance` before `[criteria]`, with `registry`'s kinds.
fn run_with_kinds(disturbance: &str, registry: &Registry) -> RunReport {
    let text = DEFAULT_SCENARIO.replace("[criteria]", &format!("{disturbance}\n\n[criteria]"));
    let scenario =
        load_scenario_str("disturbed.toml", &text, Path::new(""), registry).expect("scenario");
    Run::prepare(scenario)
        .expect("setup")
        .execute(&mut [], &AtomicBool::new(false))
}

/// The numbers one `kind = "measurement"` table (noise, bias and delay together) gave before the
/// measurement disturbances became three kinds (main 362a903, on each engine CI tests): the kinds
/// apart, listed bias, noise, delay, must give them to 1e-9 relative, the golden test's bound.
/// (They gave them to the bit until issue 36 reorganised the tick's arithmetic, which moves the
/// last bits.)
#[test]
fn the_measurement_kinds_apart_give_the_numbers_of_the_former_combined_table() {
    let figures = |r: &RunReport| {
        [
            r.metrics.position_error.rms,
            r.metrics.controller_position_error.window_max,
            r.metrics
                .lyapunov_true_state
                .map_or(f64::NAN, |l| l.final_value),
        ]
    };
    let agree = |now: [f64; 3], former: [f64; 3]| {
        now.iter()
            .zip(&former)
            .all(|(a, b)| (a - b).abs() <= 1e-9 * b.abs())
    };
    let (noise_and_delay, _) = run_with(
        "[[disturbance]]\nkind = \"measurement-noise\"\nq = 1e-4\nqd = 1e-2\nseed = 7\n\n\
         [[disturbance]]\nkind = \"measurement-delay\"\nticks = 2",
    );
    let (noise_delay_before, bias_noise_before) = match crate::common::engine_major() {
        2 => (
            [
                0.0053774060649584635,
                0.0007655599901554435,
                3.891652192617738,
            ],
            [
                0.005557451277957945,
                0.0002191161406229074,
                2.9412013080811903,
            ],
        ),
        _ => (
            [
                0.005377406067062725,
                0.0007655599984859295,
                3.891652252287588,
            ],
            [
                0.005557451274322019,
                0.0002191161403569303,
                2.9412013513910082,
            ],
        ),
    };
    assert!(
        agree(figures(&noise_and_delay), noise_delay_before),
        "{:?} against {noise_delay_before:?}",
        figures(&noise_and_delay)
    );
    let (bias_and_noise, _) = run_with(
        "[[disturbance]]\nkind = \"measurement-bias\"\nq = [0.0, 0.005, 0.0, 0.0, 0.0, 0.0, 0.0]\n\n\
         [[disturbance]]\nkind = \"measurement-noise\"\nq = 2e-5\nseed = 3",
    );
    assert!(
        agree(figures(&bias_and_noise), bias_noise_before),
        "{:?} against {bias_noise_before:?}",
        figures(&bias_and_noise)
    );
}

mod user_kinds {
    //! A user's own disturbance kinds, registered beside the built-in ones: no `sim/` file names
    //! them, and they act through the same hooks as the built-in kinds.

    use mjharness::config::{KeyErrors, KindTable, ScenarioError};
    use mjharness::nalgebra::Vector3;
    use mjharness::plant::disturbance::{
        ActiveDisturbance, DisturbanceKind, DisturbanceModel, Disturbed,
    };

    /// `kind = "steady-push"`: a constant force at the end effector from `time` to the end.
    pub struct SteadyPushKind;

    #[derive(Debug, Clone, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct SteadyPush {
        time: f64,
        force: [f64; 3],
    }

    impl DisturbanceKind for SteadyPushKind {
        fn name(&self) -> &'static str {
            "steady-push"
        }
        fn check(
            &self,
            table: &mut KindTable<'_>,
        ) -> Result<Box<dyn DisturbanceModel>, ScenarioError> {
            Ok(Box::new(table.parse::<SteadyPush>()?))
        }
    }

    impl DisturbanceModel for SteadyPush {
        fn kind(&self) -> &'static str {
            "steady-push"
        }
        fn effect(&self) -> &'static str {
            "the steady push"
        }
        fn start_time(&self) -> f64 {
            self.time
        }
        fn activate(
            &self,
            _: usize,
            _: &dyn KeyErrors,
            _: &str,
        ) -> Result<Box<dyn ActiveDisturbance>, ScenarioError> {
            Ok(Box::new(self.clone()))
        }
    }

    impl ActiveDisturbance for SteadyPush {
        fn end_effector_force(
            &mut self,
            now: f64,
            h: f64,
        ) -> Option<(Vector3<f64>, Option<Disturbed>)> {
            // The share of the step after `time`, as a pulse's.
            let overlap = (now + h) - now.max(self.time);
            (overlap > 0.0).then(|| (Vector3::from(self.force) * (overlap.min(h) / h), None))
        }
    }

    /// `kind = "encoder-offset"`: joint `joint`'s angle measured `offset` rad off.
    pub struct EncoderOffsetKind;

    #[derive(Debug, Clone, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct EncoderOffset {
        joint: usize,
        offset: f64,
    }

    impl DisturbanceKind for EncoderOffsetKind {
        fn name(&self) -> &'static str {
            "encoder-offset"
        }
        fn check(
            &self,
            table: &mut KindTable<'_>,
        ) -> Result<Box<dyn DisturbanceModel>, ScenarioError> {
            Ok(Box::new(table.parse::<EncoderOffset>()?))
        }
    }

    impl DisturbanceModel for EncoderOffset {
        fn kind(&self) -> &'static str {
            "encoder-offset"
        }
        fn effect(&self) -> &'static str {
            "the encoder offset"
        }
        fn activate(
            &self,
            n: usize,
            errors: &dyn KeyErrors,
            key: &str,
        ) -> Result<Box<dyn ActiveDisturbance>, ScenarioError> {
            if self.joint >= n {
                return Err(errors.error_at(
                    &format!("{key}.joint"),
                    format!("the arm has joints 0 to {}", n - 1),
                ));
            }
            Ok(Box::new(self.clone()))
        }
    }

    impl ActiveDisturbance for EncoderOffset {
        fn disturbs_measurement(&self) -> bool {
            true
        }
        fn measure(&mut self, q: &mut [f64], _: &mut [f64]) {
            q[self.joint] += self.offset;
        }
    }
}

#[test]
fn a_users_disturbance_kinds_act_through_the_hooks_the_built_in_ones_use() {
    let registry = Registry::builtin()
        .with_disturbance(user_kinds::SteadyPushKind)
        .with_disturbance(user_kinds::EncoderOffsetKind);
    let same = |a: &RunReport, b: &RunReport| {
        assert_eq!(
            a.metrics.position_error.rms.to_bits(),
            b.metrics.position_error.rms.to_bits()
        );
        assert_eq!(a.final_q, b.final_q);
    };
    // A push from 4 s to the end is the built-in pulse of that length, to the bit.
    let push = run_with_kinds(
        "[[disturbance]]\nkind = \"steady-push\"\ntime = 4.0\nforce = [0.0, 0.0, -30.0]",
        &registry,
    );
    let pulse = run_with_kinds(
        "[[disturbance]]\nkind = \"force-pulse\"\ntime = 4.0\nduration = 6.0\nforce = [0.0, 0.0, -30.0]",
        &registry,
    );
    same(&push, &pulse);
    let (clean, _) = run_with("");
    assert!(
        push.metrics.position_error.window_max > 2.0 * clean.metrics.position_error.window_max,
        "the push is felt: {:?}",
        push.metrics.position_error
    );
    // An offset of one encoder is the built-in bias on that joint alone.
    let offset = run_with_kinds(
        "[[disturbance]]\nkind = \"encoder-offset\"\njoint = 1\noffset = 0.005",
        &registry,
    );
    let (bias, _) = run_with(
        "[[disturbance]]\nkind = \"measurement-bias\"\nq = [0.0, 0.005, 0.0, 0.0, 0.0, 0.0, 0.0]",
    );
    same(&offset, &bias);
    assert!(offset.metrics.lyapunov_true_state.is_some());
    // Its errors name the file, line and key, like a built-in kind's.
    let text = DEFAULT_SCENARIO.replace(
        "[criteria]",
        "[[disturbance]]\nkind = \"encoder-offset\"\njoint = 9\noffset = 0.005\n\n[criteria]",
    );
    let scenario =
        load_scenario_str("offset.toml", &text, Path::new(""), &registry).expect("loads");
    let err = Run::prepare(scenario).err().expect("refused").to_string();
    let line = text.lines().position(|l| l == "joint = 9").expect("line") + 1;
    assert!(
        err.contains(&format!(
            "offset.toml:{line}: disturbance[0].joint: the arm has joints 0 to 6"
        )),
        "{err}"
    );
    // The stock registry has no such kind, and lists the ones it has.
    let err = load_scenario_str("offset.toml", &text, Path::new(""), &Registry::builtin())
        .expect_err("refused");
    assert_eq!(err.key, "disturbance[0].kind", "{err}");
    assert!(
        err.message.contains(
            "no kind \"encoder-offset\" is registered; the kinds are \"force-pulse\", \
             \"measurement-bias\", \"measurement-delay\", \"measurement-noise\", \"payload\""
        ),
        "{err}"
    );
}

#[test]
fn a_campaigns_measurement_quantities_draw_into_the_measurement_kinds() {
    let text = DEFAULT_SCENARIO.replace(
        "[criteria]",
        "[[disturbance]]\nkind = \"measurement-bias\"\nq = 0.0\n\n\
         [[disturbance]]\nkind = \"measurement-noise\"\nq = 0.0\nseed = 3\n\n\
         [randomize]\nsamples = 4\nseed = 11\n\
         measurement_bias_q = { distribution = \"uniform\", low = -0.01, high = 0.01 }\n\
         measurement_noise_q = { distribution = \"uniform\", low = 1e-5, high = 1e-4 }\n\n[criteria]",
    );
    let mut scenario =
        load_scenario_str("c.toml", &text, Path::new(""), &Registry::builtin()).expect("campaign");
    scenario.sample = Some(2);
    let run = Run::prepare(scenario).expect("setup");
    let drawn = &run.sample_parameters;
    let bias = run.scenario.disturbances[0]
        .get::<mjharness::plant::disturbance::measurement_bias::MeasurementBias>()
        .expect("a bias");
    assert_eq!(bias.q, drawn["measurement_bias_q"]);
    assert_eq!(bias.q.len(), 7);
    assert!(bias.q.iter().any(|&b| b != 0.0));
    let noise = run.scenario.disturbances[1]
        .get::<mjharness::plant::disturbance::measurement_noise::MeasurementNoise>()
        .expect("a noise");
    assert_eq!(vec![noise.q], drawn["measurement_noise_q"]);
    assert!(noise.q >= 1e-5 && noise.q <= 1e-4);
}
