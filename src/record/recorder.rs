//! `RerunRecorder`: an [`Observer`] that writes a run to a `.rrd` file (and optionally a viewer).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use rerun::sink::{FileSink, GrpcSink, LogSink};
use rerun::{Color, RecordingStream, RecordingStreamBuilder, SeriesLines, TextLog};

use super::blueprint::{Contents, blueprint};
use super::scene::{self, WORLD};
use super::scene_columns::{Pose, SceneColumns};
use super::series::{SeriesBuffer, TIMELINE};
use crate::plant::{BodyPose, Plant};
use crate::robot::quaternion::{Quaternion, rotation_from_quaternion};
use crate::robot::smallest_singular_value;
use crate::sim::{Event, Observer, Run, RunReport, TickSample};

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("cannot write recording {path}: {message}")]
    Create { path: PathBuf, message: String },
    #[error("recording {path}: {message}")]
    Write { path: PathBuf, message: String },
}

/// The longest a recording waits for its sinks when it closes.
const FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// Whether something listens at `host:port`, within two seconds.
fn viewer_reachable(host: &str, port: u16) -> Result<(), String> {
    use std::net::{TcpStream, ToSocketAddrs};
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let addresses = (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve {host}: {e}"))?;
    let mut last = String::from("no address");
    for address in addresses {
        match TcpStream::connect_timeout(&address, std::time::Duration::from_secs(2)) {
            Ok(_) => return Ok(()),
            Err(e) => last = format!("{address}: {e}"),
        }
    }
    Err(last)
}

/// Rerun's writer thread reports a failed write only as having stopped; find out whether the
/// disk is full by writing beside the recording, and say so with the path.
fn explain_write_failure(path: &Path, message: String) -> String {
    let folder = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let probe = folder.join(".mjharness-space-probe");
    let full = std::fs::write(&probe, [0u8; 4096])
        .err()
        .is_some_and(|e| e.kind() == std::io::ErrorKind::StorageFull);
    let _ = std::fs::remove_file(&probe);
    if full {
        format!("no space left on device ({message})")
    } else {
        message
    }
}

/// Seconds of actual end-effector trail shown.
const TRAIL_SECONDS: f64 = 2.0;
/// The series' rate when `[record] series_rate` gives none, Hz: a 1 kHz run keeps one row in
/// four (the tick of each 4 ms with the largest true position error, and the last tick), which
/// draws the same plots over seconds and keeps the default run's recording near 2.4 MB (every
/// tick: 7.5 MB). `series_rate` at the control rate records every tick.
pub const DEFAULT_SERIES_RATE: f64 = 250.0;

/// Handles of the buffered series.
struct Handles {
    position_error: usize,
    /// log₁₀ of ‖e_p‖ and ‖e_v‖: convergence over decades, readable without zooming.
    log_errors: usize,
    orientation_error: usize,
    e0: usize,
    joints: usize,
    /// θ̇, and the controller's τ before the actuators' limits clamp it.
    velocities: usize,
    commanded: usize,
    torque: usize,
    /// ‖r‖, (‖φ̂‖, m̂ᵢ) and (V, ΔV), when the controller reports them.
    filtered_error: Option<usize>,
    adaptation: Option<(usize, usize)>,
    lyapunov: Option<(usize, usize)>,
    sigma_min: usize,
    self_motion: usize,
    /// β, y_a, (‖J_sN‖², δ̄) and Theorem 2's margin, when the run has a sub-task.
    sub_task: Option<(usize, usize, usize, usize)>,
    /// The plant-side friction torque, when the scenario applies one.
    friction: Option<usize>,
    /// With `[hardware]`: what the robot's interface received.
    interface: Option<usize>,
    /// The true ‖e_p‖ and ‖e_v‖ (MuJoCo's end-effector pose), and their log₁₀.
    true_errors: usize,
    log_true_errors: usize,
}

pub struct RerunRecorder {
    rec: RecordingStream,
    path: PathBuf,
    series: SeriesBuffer,
    handles: Option<Handles>,
    scene: SceneColumns,
    scene_handles: Option<SceneHandles>,
    /// The plant's body poses of the last scene frame, in storage kept across frames.
    body_poses: Vec<BodyPose>,
    last_tick: Option<LastTick>,
    error: Option<String>,
    /// δ̄ of the sub-task, logged beside ‖J_sN‖².
    delta_bar: f64,
    /// The URDF's joint names, for events.
    joint_names: Vec<String>,
    /// m̂ᵢ of the tick being recorded, in storage kept across ticks.
    link_masses: Vec<f64>,
}

/// σ_min(J) (Remark 1) of a 6×n Jacobian given column by column, exactly.
fn sigma_min_of_columns(entries: &[f64]) -> f64 {
    let columns = entries.len() / 6;
    smallest_singular_value(&nalgebra::MatrixView6xX::from_slice(entries, columns))
}

/// Handles of the scene's moving entities in [`SceneColumns`].
struct SceneHandles {
    /// The handle of every body but the world, in the plant's order.
    bodies: Vec<usize>,
    actual: usize,
    desired: usize,
    trail: usize,
}

/// What the scene needs from the most recent tick.
struct LastTick {
    position: Vector3<f64>,
    /// Turned into a rotation only when a scene frame needs it.
    quaternion: Quaternion<f64>,
    desired_position: Vector3<f64>,
    desired_rotation: Matrix3<f64>,
}

impl RerunRecorder {
    /// Opens `path` for writing; with `spawn` also streams to a newly started viewer, with
    /// `connect` to a running one at that gRPC URL.
    pub fn create(path: &Path, spawn: bool, connect: Option<&str>) -> Result<Self, RecordError> {
        let fail = |message: String| RecordError::Create {
            path: path.to_path_buf(),
            message,
        };
        let mut sinks: Vec<Box<dyn LogSink>> = vec![Box::new(
            FileSink::new(path).map_err(|e| fail(e.to_string()))?,
        )];
        let mut url = connect.map(str::to_string);
        if spawn {
            rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| fail(e.to_string()))?;
            url.get_or_insert_with(|| {
                format!(
                    "rerun+http://127.0.0.1:{}/proxy",
                    rerun::DEFAULT_SERVER_PORT
                )
            });
        }
        if let Some(url) = url {
            let rerun::external::re_uri::RedapUri::Proxy(uri) = url
                .parse()
                .map_err(|e: rerun::external::re_uri::Error| fail(format!("{url}: {e}")))?
            else {
                return Err(fail(format!("{url} is not a viewer (proxy) URL")));
            };
            // A viewer that cannot be reached would block the run (gRPC waits for it): check it
            // answers first, and record to the file only if it does not.
            match viewer_reachable(&uri.origin.host.to_string(), uri.origin.port) {
                Ok(()) => sinks.push(Box::new(GrpcSink::new(uri))),
                Err(why) => log::warn!(
                    "viewer {url} is not reachable ({why}); recording to {} only",
                    path.display()
                ),
            }
        }
        let rec = RecordingStreamBuilder::new("mjharness")
            .set_sinks(sinks)
            .map_err(|e| fail(e.to_string()))?;
        Ok(Self {
            rec,
            path: path.to_path_buf(),
            series: SeriesBuffer::new(1),
            handles: None,
            scene: SceneColumns::default(),
            scene_handles: None,
            body_poses: Vec::new(),
            last_tick: None,
            error: None,
            delta_bar: 0.0,
            joint_names: Vec::new(),
            link_masses: Vec::new(),
        })
    }

    /// Flushes everything to disk. The file is complete after this, whatever the run's outcome;
    /// a viewer that stops answering gets `FLUSH_TIMEOUT` (10 s), not forever.
    pub fn close(mut self) -> Result<(), RecordError> {
        self.attempt(|s| s.flush_buffers());
        if let Err(e) = self.rec.flush_with_timeout(FLUSH_TIMEOUT) {
            self.error.get_or_insert(e.to_string());
        }
        let path = self.path.clone();
        // Dropping the stream ends the file writer, which writes the footer.
        drop(self.rec);
        match self.error.take() {
            None => Ok(()),
            Some(message) => Err(RecordError::Write {
                message: explain_write_failure(&path, message),
                path,
            }),
        }
    }

    /// Sends the buffered series and scene frames.
    fn flush_buffers(&mut self) -> Result<(), String> {
        self.series.finish();
        self.series.flush(&self.rec).map_err(|e| e.to_string())?;
        self.scene.flush(&self.rec).map_err(|e| e.to_string())
    }

    /// Runs a logging step, remembering the first failure (logging never stops the run).
    fn attempt(&mut self, f: impl FnOnce(&mut Self) -> Result<(), String>) {
        if self.error.is_none()
            && let Err(e) = f(self)
        {
            self.error = Some(e);
        }
    }

    /// "panda_joint4 (#4)": a joint by its URDF name, with its number from 1.
    fn joint_label(&self, joint: usize) -> String {
        match self.joint_names.get(joint) {
            Some(name) => format!("{name} (#{})", joint + 1),
            None => format!("joint {}", joint + 1),
        }
    }

    fn log_text(&self, time: f64, level: &str, text: String) -> Result<(), String> {
        self.rec.set_duration_secs(TIMELINE, time);
        self.rec
            .log("events", &TextLog::new(text).with_level(level))
            .map_err(|e| e.to_string())
    }

    /// Before the first tick: the layout, the static scene and path, the series' names and the
    /// limit lines, then the series and scene handles the ticks fill.
    fn start_run(&mut self, run: &Run) -> Result<(), String> {
        let rec = &self.rec;
        let err = |e: rerun::RecordingStreamError| e.to_string();
        let chain = run.controller.chain();
        let joint_names: Vec<String> = chain.joints().iter().map(|j| j.name.clone()).collect();
        let contents = Contents {
            sub_task: run.controller.sub_task().is_some(),
            friction: run.friction.is_some(),
            filtered_error: run.controller.has_filtered_error(),
            adaptation: run.controller.parameter_estimate().is_some(),
            lyapunov: run.controller.lyapunov_terms().is_some(),
            hardware: run.hardware.is_some(),
        };
        blueprint(contents)
            .send(rec, rerun::blueprint::BlueprintActivation::default())
            .map_err(err)?;
        let plant_scene = run.plant.scene();
        scene::log_geometry(rec, &plant_scene).map_err(err)?;
        scene::log_desired_path(rec, &run.scenario.trajectory, run.scenario.duration)
            .map_err(err)?;
        scene::log_frame_axes(rec, &format!("{WORLD}/ee/actual")).map_err(err)?;
        scene::log_frame_axes(rec, &format!("{WORLD}/ee/desired")).map_err(err)?;

        self.name_series(run, contents, &joint_names)?;
        self.log_limit_lines(run, &joint_names)?;
        self.declare_series(run, contents);
        self.delta_bar = run.controller.sub_task().map_or(0.0, |t| t.delta_bar);
        self.joint_names = joint_names;
        self.declare_scene(run, &plant_scene);
        Ok(())
    }

    /// Each series' line names, logged once (static).
    fn name_series(
        &self,
        run: &Run,
        contents: Contents,
        joint_names: &[String],
    ) -> Result<(), String> {
        let rec = &self.rec;
        let err = |e: rerun::RecordingStreamError| e.to_string();
        let n = joint_names.len();
        let names = |entity: &str, names: Vec<String>| -> Result<(), String> {
            rec.log_static(entity, &SeriesLines::new().with_names(names))
                .map_err(err)
        };
        let xyz_norm = |label: &str| {
            ["x", "y", "z"]
                .iter()
                .map(|a| format!("{label}_{a}"))
                .chain([format!("‖{label}‖")])
                .collect()
        };
        names("errors/position", xyz_norm("e_p"))?;
        names("errors/orientation", xyz_norm("e_v"))?;
        names("errors/e0", vec!["e₀".into()])?;
        names(
            "errors/log10",
            vec![
                "controller's log₁₀ ‖e_p‖ (m)".into(),
                "controller's log₁₀ ‖e_v‖".into(),
            ],
        )?;
        names(
            "errors/log10_true",
            vec!["true log₁₀ ‖e_p‖ (m)".into(), "true log₁₀ ‖e_v‖".into()],
        )?;
        names(
            "errors/true",
            vec!["true ‖e_p‖ (m)".into(), "true ‖e_v‖".into()],
        )?;
        names("joints/angle", joint_names.to_vec())?;
        names(
            "torque/applied",
            joint_names.iter().map(|j| format!("τ {j}")).collect(),
        )?;
        if contents.filtered_error {
            names("errors/filtered", vec!["‖r‖".into()])?;
        }
        if contents.adaptation {
            names("adaptation/phi_norm", vec!["‖φ̂‖".into()])?;
            names(
                "adaptation/link_mass",
                (1..=n).map(|i| format!("m̂{i}")).collect(),
            )?;
        }
        if contents.lyapunov {
            names("lyapunov/V", vec!["V".into()])?;
            names("lyapunov/increase", vec!["ΔV".into()])?;
        }
        names("jacobian/sigma_min", vec!["σ_min(J)".into()])?;
        names("jacobian/self_motion", vec!["‖(I − J⁺J)θ̇‖".into()])?;
        names(
            "joints/velocity",
            joint_names.iter().map(|j| format!("θ̇ {j}")).collect(),
        )?;
        names(
            "torque/commanded",
            joint_names
                .iter()
                .map(|j| format!("τ commanded {j}"))
                .collect(),
        )?;
        if run.hardware.is_some() {
            names(
                "torque/interface",
                joint_names
                    .iter()
                    .map(|j| format!("τ the interface received {j}"))
                    .collect(),
            )?;
        }
        if run.friction.is_some() {
            names(
                "friction/torque",
                joint_names
                    .iter()
                    .map(|j| format!("friction {j}"))
                    .collect(),
            )?;
        }
        if let Some(task) = run.controller.sub_task() {
            names(
                "subtask/beta",
                vec![format!("β ({})", task.objective.name())],
            )?;
            names("subtask/y_a", vec!["y_a = exp(−αβ)".into()])?;
            names(
                "subtask/condition_46",
                vec!["‖J_s(I − J⁺J)‖²".into(), "δ̄".into()],
            )?;
            names(
                "subtask/theorem2_margin",
                vec!["(45) bound − |y_a| (while Theorem 2 applies)".into()],
            )?;
        }

        Ok(())
    }

    /// The joint and torque limits as flat lines from t = 0 to the end, beside the signals they
    /// bound.
    fn log_limit_lines(&self, run: &Run, joint_names: &[String]) -> Result<(), String> {
        let rec = &self.rec;
        let err = |e: rerun::RecordingStreamError| e.to_string();
        let chain = run.controller.chain();
        let duration = run.scenario.duration;
        let limit_line = |entity: &str, lo: Vec<f64>, hi: Vec<f64>| -> Result<(), String> {
            let line_names: Vec<String> = (joint_names.iter().map(|j| format!("lower {j}")))
                .chain(joint_names.iter().map(|j| format!("upper {j}")))
                .collect();
            let mut values = Vec::new();
            for _ in 0..2 {
                values.extend(lo.iter().chain(&hi).copied());
            }
            let width = lo.len() + hi.len();
            let time = rerun::TimeColumn::new_duration_secs(TIMELINE, [0.0, duration]);
            let cols = rerun::Scalars::new(values)
                .columns(std::iter::repeat_n(width, 2))
                .map_err(|e| e.to_string())?;
            rec.send_columns(entity, [time], cols).map_err(err)?;
            rec.log_static(
                entity,
                &SeriesLines::new()
                    .with_names(line_names)
                    .with_colors(vec![Color::from_rgb(150, 150, 150); width])
                    .with_widths(vec![1.0; width]),
            )
            .map_err(err)
        };
        let (lo, hi): (Vec<f64>, Vec<f64>) = chain.position_limits().into_iter().unzip();
        limit_line("joints/limits", lo, hi)?;
        let tau: Vec<f64> = run.plant.torque_limits().to_vec();
        limit_line("torque/limits", tau.iter().map(|t| -t).collect(), tau)?;

        Ok(())
    }

    /// The series buffer at the run's series rate, and each series' handle.
    fn declare_series(&mut self, run: &Run, contents: Contents) {
        let n = run.controller.chain().dof();
        let dt = run.control_period();
        // The series at `series_rate` (default DEFAULT_SERIES_RATE), each row the tick of the
        // largest true position error of its bucket.
        let rate = run
            .scenario
            .record
            .series_rate
            .unwrap_or(DEFAULT_SERIES_RATE);
        self.series = SeriesBuffer::new(((1.0 / (rate * dt)).round() as usize).max(1));
        let s = &mut self.series;
        self.handles = Some(Handles {
            position_error: s.add("errors/position", 4),
            log_errors: s.add("errors/log10", 2),
            orientation_error: s.add("errors/orientation", 4),
            e0: s.add("errors/e0", 1),
            joints: s.add("joints/angle", n),
            velocities: s.add("joints/velocity", n),
            commanded: s.add("torque/commanded", n),
            torque: s.add("torque/applied", n),
            filtered_error: contents.filtered_error.then(|| s.add("errors/filtered", 1)),
            adaptation: contents.adaptation.then(|| {
                (
                    s.add("adaptation/phi_norm", 1),
                    s.add("adaptation/link_mass", n),
                )
            }),
            lyapunov: contents
                .lyapunov
                .then(|| (s.add("lyapunov/V", 1), s.add("lyapunov/increase", 1))),
            // σ_min(J) from the kept rows' J only: an exact eigen-solve per kept row, not per tick.
            sigma_min: s.add_derived("jacobian/sigma_min", 6 * n, sigma_min_of_columns),
            self_motion: s.add("jacobian/self_motion", 1),
            friction: run.friction.as_ref().map(|_| s.add("friction/torque", n)),
            interface: run.hardware.as_ref().map(|_| s.add("torque/interface", n)),
            true_errors: s.add("errors/true", 2),
            log_true_errors: s.add("errors/log10_true", 2),
            sub_task: run.controller.sub_task().map(|_| {
                (
                    s.add("subtask/beta", 1),
                    s.add("subtask/y_a", 1),
                    s.add("subtask/condition_46", 2),
                    s.add("subtask/theorem2_margin", 1),
                )
            }),
        });
    }

    /// The scene's poses (every body, the actual and desired end effector) and the trail.
    fn declare_scene(&mut self, run: &Run, plant_scene: &crate::plant::Scene) {
        let trail_length =
            ((TRAIL_SECONDS * run.scenario.record.scene_rate).round() as usize).max(2);
        let scene = &mut self.scene;
        self.scene_handles = Some(SceneHandles {
            bodies: (1..plant_scene.bodies.len())
                .map(|body| scene.add_pose(scene::body_entity(plant_scene, body)))
                .collect(),
            actual: scene.add_pose(format!("{WORLD}/ee/actual")),
            desired: scene.add_pose(format!("{WORLD}/ee/desired")),
            trail: scene.add_trail(
                format!("{WORLD}/actual_trail"),
                trail_length,
                Color::from_rgb(255, 140, 40),
                0.0025,
            ),
        });
    }

    fn record_tick(&mut self, s: &TickSample<'_>) -> Result<(), String> {
        self.last_tick = Some(LastTick {
            position: s.output.position,
            quaternion: s.output.quaternion,
            desired_position: s.desired.position,
            desired_rotation: s.desired.rotation,
        });
        let Some(h) = &self.handles else {
            return Ok(());
        };
        let e = &s.output.errors;
        let b = &mut self.series;
        b.start_row(s.time);
        b.push(h.position_error, &[e.e_p.x, e.e_p.y, e.e_p.z, e.e_p.norm()]);
        b.push(
            h.orientation_error,
            &[e.e_v.x, e.e_v.y, e.e_v.z, e.e_v.norm()],
        );
        b.push(h.e0, &[e.e0]);
        b.push(h.log_errors, &[e.e_p.norm().log10(), e.e_v.norm().log10()]);
        b.push(h.joints, s.q);
        b.push(h.velocities, s.qd);
        b.push(h.commanded, s.output.torque.as_slice());
        b.push(h.torque, s.applied_torque);
        if let (Some(handle), Some(r)) = (h.filtered_error, s.output.filtered_error) {
            b.push(handle, &[r]);
        }
        if let (Some((norm, link_mass)), Some(phi)) = (h.adaptation, s.phi_hat) {
            b.push(norm, &[phi.norm()]);
            self.link_masses.clear();
            self.link_masses.extend(
                (0..s.q.len()).map(|i| phi[crate::robot::parameters::PARAMS_PER_JOINT * i]),
            );
            b.push(link_mass, &self.link_masses);
        }
        if let (Some((v, increase)), Some(value), Some(delta)) =
            (h.lyapunov, s.lyapunov, s.lyapunov_increase)
        {
            b.push(v, &[value]);
            b.push(increase, &[delta]);
        }
        b.push(h.sigma_min, s.output.jacobian.as_slice());
        b.push(h.self_motion, &[s.output.self_motion.norm()]);
        if let Some(friction) = h.friction {
            b.push(friction, s.friction_torque);
        }
        if let (Some(received), Some(sent)) = (h.interface, s.interface_command) {
            b.push(received, sent);
        }
        let truth = &s.truth;
        b.push(
            h.true_errors,
            &[truth.position_error, truth.orientation_error],
        );
        b.push(
            h.log_true_errors,
            &[
                truth.position_error.log10(),
                truth.orientation_error.log10(),
            ],
        );
        if let (Some((beta, y_a, condition, margin)), Some(st)) = (h.sub_task, &s.output.sub_task) {
            b.push(beta, &[st.beta]);
            b.push(y_a, &[st.y_a]);
            b.push(condition, &[st.js_n_norm_sq, self.delta_bar]);
            // NaN (a gap) outside the window and wherever the theorem does not apply.
            b.push(margin, &[s.theorem2_margin.unwrap_or(f64::NAN)]);
        }
        b.end_row(truth.position_error);
        b.maybe_flush(&self.rec).map_err(|e| e.to_string())
    }

    fn record_scene(&mut self, time: f64, plant: &dyn Plant) -> Result<(), String> {
        let Some(h) = &self.scene_handles else {
            return Ok(());
        };
        plant
            .body_poses(&mut self.body_poses)
            .map_err(|e| e.to_string())?;
        for (&handle, (p, r)) in h.bodies.iter().zip(&self.body_poses) {
            let translation = [p[0] as f32, p[1] as f32, p[2] as f32];
            self.scene
                .pose(handle, time, (translation, scene::column_major(r)));
        }
        if let Some(last) = &self.last_tick {
            let pose = |p: &Vector3<f64>, r: &Matrix3<f64>| -> Pose {
                let rows: [f64; 9] = std::array::from_fn(|k| r[(k / 3, k % 3)]);
                (
                    [p.x as f32, p.y as f32, p.z as f32],
                    scene::column_major(&rows),
                )
            };
            self.scene.pose(
                h.actual,
                time,
                pose(&last.position, &rotation_from_quaternion(&last.quaternion)),
            );
            self.scene.pose(
                h.desired,
                time,
                pose(&last.desired_position, &last.desired_rotation),
            );
            let p = last.position;
            self.scene
                .trail_point(h.trail, time, [p.x as f32, p.y as f32, p.z as f32]);
        }
        self.scene.end_frame(&self.rec).map_err(|e| e.to_string())
    }
}

impl Observer for RerunRecorder {
    fn start(&mut self, run: &Run) {
        self.attempt(|s| s.start_run(run));
    }

    fn tick(&mut self, sample: &TickSample<'_>) {
        self.attempt(|s| s.record_tick(sample));
    }

    fn scene(&mut self, time: f64, plant: &dyn Plant) {
        self.attempt(|s| s.record_scene(time, plant));
    }

    fn event(&mut self, time: f64, event: &Event) {
        let (level, text) = match event {
            Event::SaturationStarted { joint } => (
                "WARN",
                format!("{} torque saturated", self.joint_label(*joint)),
            ),
            Event::VelocityLimitExceeded {
                joint,
                velocity,
                limit,
            } => (
                "WARN",
                format!(
                    "{} at {velocity:.3} rad/s exceeds its {limit} rad/s limit",
                    self.joint_label(*joint)
                ),
            ),
            Event::NegativeE0 { e0 } => (
                "WARN",
                format!("e₀ = {e0:.4} < 0: orientation error beyond 180°"),
            ),
            Event::LowManipulability {
                sigma_min,
                min_sigma,
            } => (
                "WARN",
                format!(
                    "σ_min(J) = {sigma_min:.4} < δ = {min_sigma}: near a singular configuration (Remark 1)"
                ),
            ),
            Event::Disturbed { text, .. } => ("WARN", text.clone()),
            Event::TrajectoryJump {
                quantity,
                size,
                segment,
            } => (
                "WARN",
                format!(
                    "the desired trajectory's {quantity} jumps by {size:.3e} into segment {segment}: \
                     u_d jumps, and this tick is left out of the Lyapunov probe"
                ),
            ),
            Event::NoRedundancy => (
                "WARN",
                "the arm has no redundancy (n = 6): I − J⁺J = 0 and the sub-task cannot act"
                    .to_string(),
            ),
            Event::Condition46Failed {
                js_n_norm_sq,
                delta_bar,
            } => (
                "WARN",
                format!(
                    "‖J_s(I − J⁺J)‖² = {js_n_norm_sq:.3e} ≤ δ̄ = {delta_bar:.3e}: condition (46) fails"
                ),
            ),
            Event::JointLimitReached {
                joint,
                position,
                limit,
            } => (
                "WARN",
                format!(
                    "{} at {position:.4} rad is on its limit {limit:.4} rad",
                    self.joint_label(*joint)
                ),
            ),
            Event::JointLimitLeft { joint, position } => (
                "INFO",
                format!(
                    "{} left its limit ({position:.4} rad)",
                    self.joint_label(*joint)
                ),
            ),
            Event::EffortExceeded {
                joint,
                torque,
                effort,
            } => (
                "WARN",
                format!(
                    "{} applies {torque:.1} N·m, above its URDF effort of {effort} N·m",
                    self.joint_label(*joint)
                ),
            ),
            Event::HardwareLimitExceeded {
                limit,
                joint,
                value,
                bound,
            } => (
                "WARN",
                format!(
                    "the robot's interface: {} {value:.4} {} on {} exceeds its limit {bound}",
                    limit.name(),
                    limit.unit(),
                    self.joint_label(*joint)
                ),
            ),
            Event::HardwareLimitLeft {
                limit,
                joint,
                value,
            } => (
                "INFO",
                format!(
                    "the robot's interface: {} on {} is back within its limit ({value:.4} {})",
                    limit.name(),
                    self.joint_label(*joint),
                    limit.unit()
                ),
            ),
            Event::Condition46Restored { js_n_norm_sq } => (
                "INFO",
                format!("‖J_s(I − J⁺J)‖² = {js_n_norm_sq:.3e}: condition (46) holds again"),
            ),
        };
        self.attempt(|s| s.log_text(time, level, text));
    }

    fn finish(&mut self, report: &RunReport) {
        let time = report.metrics.simulated_time;
        self.attempt(|s| {
            s.flush_buffers()?;
            if !matches!(report.end, crate::sim::RunEnd::Completed) {
                s.log_text(time, "ERROR", report.end.describe())?;
            }
            for c in report.criteria.iter().filter(|c| !c.passed) {
                s.log_text(time, "ERROR", format!("criterion failed: {}", c.describe()))?;
            }
            s.log_text(
                time,
                if report.passed { "INFO" } else { "ERROR" },
                format!("verdict: {} ({})", report.verdict(), report.end.describe()),
            )
        });
    }
}
