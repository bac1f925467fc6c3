//! Reading and checking scenario files.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};
use toml::Spanned;

use super::raw::*;
use super::*;
use crate::plant::friction::{FrictionLaw, PANDA_GAZ};
use crate::scenario::{Disturbance, SubTaskKind, SubTaskSpec};
use crate::trajectory::{OrientationMotion, PositionMotion, Segment};

mod controller_table;

use crate::control::subtask::theorem2::optimal_delta_2;

/// `scenarios/default.toml`, embedded: the main job.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/default.toml");

/// A scenario that cannot be run: the file, the line (when known), the key and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    pub file: String,
    pub line: Option<usize>,
    pub key: String,
    pub message: String,
}

impl ScenarioError {
    pub(crate) fn new(
        file: &str,
        line: Option<usize>,
        key: &str,
        message: impl Into<String>,
    ) -> Self {
        Self {
            file: file.to_string(),
            line,
            key: key.to_string(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "scenario {}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Checked parameters of a circle or lemniscate.
struct Planar {
    center: Vector3<f64>,
    size: f64,
    axis_a: Vector3<f64>,
    axis_b: Vector3<f64>,
    period: f64,
    phase: f64,
}

/// The lines of keys whose checks need the models (sizes per joint, limits).
#[derive(Debug, Clone, Default)]
pub(crate) struct KeyLines(HashMap<String, usize>);

impl KeyLines {
    pub(crate) fn line_of(&self, key: &str) -> Option<usize> {
        self.0.get(key).copied()
    }
}

/// Reads a scenario file; relative model paths resolve against its folder.
pub fn load_scenario_file(path: &Path) -> Result<Scenario, ScenarioError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::new(&file, None, "", format!("cannot read: {e}")))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    load_scenario_str(&file, &text, &base)
}

/// Parses scenario text; `file` names it in messages, `base` resolves relative paths.
pub fn load_scenario_str(file: &str, text: &str, base: &Path) -> Result<Scenario, ScenarioError> {
    let raw: RawScenario = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|span| line_at(text, span.start));
        ScenarioError::new(file, line, "", e.message().trim().to_string())
    })?;
    Checker {
        file,
        text,
        base,
        lines: KeyLines::default(),
    }
    .scenario(raw)
}

fn line_at(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

struct Checker<'a> {
    file: &'a str,
    text: &'a str,
    base: &'a Path,
    lines: KeyLines,
}

impl Checker<'_> {
    fn error(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError::new(
            self.file,
            Some(line_at(self.text, span.start)),
            key,
            message,
        )
    }

    fn remember<T>(&mut self, key: &str, value: &Spanned<T>) {
        let line = line_at(self.text, value.span().start);
        self.lines.0.insert(key.to_string(), line);
    }

    /// The number, if `accept` holds for it; else an error saying it `must be …`.
    fn number(
        &self,
        key: &str,
        value: &Spanned<f64>,
        accept: fn(f64) -> bool,
        must_be: &str,
    ) -> Result<f64, ScenarioError> {
        let v = *value.get_ref();
        if v.is_finite() && accept(v) {
            Ok(v)
        } else {
            Err(self.error(value.span(), key, format!("must be {must_be}, got {v}")))
        }
    }

    fn positive(&self, key: &str, value: &Spanned<f64>) -> Result<f64, ScenarioError> {
        self.number(key, value, |v| v > 0.0, "a positive number")
    }

    fn finite(&self, key: &str, value: &Spanned<f64>) -> Result<f64, ScenarioError> {
        self.number(key, value, |_| true, "a finite number")
    }

    fn non_negative(&self, key: &str, value: &Spanned<f64>) -> Result<f64, ScenarioError> {
        self.number(key, value, |v| v >= 0.0, "zero or positive")
    }

    fn model_source(
        &self,
        key: &str,
        spec: &Spanned<String>,
    ) -> Result<ModelSource, ScenarioError> {
        ModelSource::from_spec(spec.get_ref(), self.base)
            .map_err(|why| self.error(spec.span(), key, why))
    }

    fn scenario(mut self, raw: RawScenario) -> Result<Scenario, ScenarioError> {
        let duration = self.positive("duration", &raw.duration)?;
        let plant = self.plant(&raw.plant)?;
        let controller = self.controller(&raw.controller)?;
        let initial = self.initial(&raw.initial)?;
        let trajectory = self.trajectory(&raw.trajectory)?;
        if !raw.allow_jumps
            && let Some(jump) = trajectory.jumps(duration).first()
        {
            let segments = raw.trajectory.get_ref();
            return Err(if jump.segment < segments.len() {
                self.error(
                    segments[jump.segment].duration.span(),
                    &format!("trajectory[{}]", jump.segment),
                    format!(
                        "starts at t = {:.4} s with a {} jump of {:.3e} from trajectory[{}]'s end: \
                         u_d would jump and u̇_d be wrong there (set allow_jumps = true to run it \
                         anyway, with the jump logged)",
                        jump.time,
                        jump.quantity,
                        jump.size,
                        jump.segment - 1
                    ),
                )
            } else {
                self.error(
                    segments[jump.segment - 1].duration.span(),
                    &format!("trajectory[{}]", jump.segment - 1),
                    format!(
                        "ends at t = {:.4} s with {} {:.3e}, but the run lasts {duration} s and the \
                         hold after the last segment is at rest (extend the trajectory, or set \
                         allow_jumps = true)",
                        jump.time, jump.quantity, jump.size
                    ),
                )
            });
        }
        let sub_task = raw
            .sub_task
            .as_ref()
            .map(|s| self.sub_task(s))
            .transpose()?;
        let disturbances = raw
            .disturbance
            .iter()
            .enumerate()
            .map(|(i, d)| self.disturbance(i, d))
            .collect::<Result<Vec<_>, _>>()?;
        if disturbances
            .iter()
            .filter(|d| matches!(d, Disturbance::Measurement { .. }))
            .count()
            > 1
        {
            return Err(self.error(
                raw.disturbance[0].span(),
                "disturbance",
                "at most one kind = \"measurement\"",
            ));
        }
        let mut criteria = self.criteria(&raw.criteria)?;
        if raw.criteria.final_window.is_none() {
            // The default window, but never longer than the run.
            criteria.final_window = criteria.final_window.min(duration);
        }
        if let (Some([_, t1]), Some(w)) = (
            sub_task.as_ref().and_then(|s| s.theorem2_window),
            raw.sub_task
                .as_ref()
                .and_then(|s| s.theorem2_window.as_ref()),
        ) && t1 > duration
        {
            return Err(self.error(
                w.span(),
                "sub_task.theorem2_window",
                format!("ends after the run's duration ({duration} s)"),
            ));
        }
        if sub_task.is_none() {
            for (key, value) in [
                ("criteria.min_final_beta", &raw.criteria.min_final_beta),
                ("criteria.min_beta_gain", &raw.criteria.min_beta_gain),
            ] {
                if let Some(v) = value {
                    return Err(self.error(v.span(), key, "needs a [sub_task]"));
                }
            }
        }
        if let ControlLaw::Osc(BaselineSpec {
            posture: Some(_), ..
        }) = &controller.law
            && sub_task.is_some()
        {
            return Err(ScenarioError::new(
                self.file,
                self.lines.line_of("controller.gains.posture"),
                "controller.gains.posture",
                "the null-space term is either the posture or the [sub_task], not both \
                 (a posture sub-task is [sub_task] kind = \"posture\")",
            ));
        }
        if let Some(v) = &raw.criteria.max_lyapunov_increase
            && !controller.law.has_lyapunov_function()
        {
            return Err(self.error(
                v.span(),
                "criteria.max_lyapunov_increase",
                format!(
                    "kind = \"{}\" has no Lyapunov function to probe",
                    controller.law.kind()
                ),
            ));
        }
        let record = self.record(&raw.record)?;
        self.check_work(&raw, duration, &controller, &criteria, &disturbances)?;
        let name = match &raw.name {
            Some(name) => {
                check_run_name(name.get_ref())
                    .map_err(|why| self.error(name.span(), "name", why))?;
                name.get_ref().clone()
            }
            None => {
                let stem = Path::new(self.file)
                    .file_stem()
                    .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
                check_run_name(&stem).map_err(|why| {
                    ScenarioError::new(
                        self.file,
                        None,
                        "name",
                        format!("(from the file name) {why}; give the scenario a `name`"),
                    )
                })?;
                stem
            }
        };
        Ok(Scenario {
            name,
            description: raw.description.unwrap_or_default(),
            source: self.file.to_string(),
            text: self.text.to_string(),
            duration,
            plant,
            controller,
            initial,
            trajectory,
            allow_jumps: raw.allow_jumps,
            sub_task,
            disturbances,
            criteria,
            record,
            variants: Vec::new(),
            lines: self.lines,
        })
    }

    /// A per-joint list (or a scalar for every joint) of non-negative numbers; its length is
    /// checked against the model later.
    fn per_joint(
        &mut self,
        key: &str,
        value: &Option<Spanned<ScalarOrList>>,
    ) -> Result<Option<Vec<f64>>, ScenarioError> {
        let Some(value) = value else { return Ok(None) };
        self.remember(key, value);
        let list = match value.get_ref() {
            ScalarOrList::Scalar(x) => vec![*x],
            ScalarOrList::List(v) => v.clone(),
        };
        if list.is_empty() || list.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(self.error(value.span(), key, "needs non-negative numbers"));
        }
        Ok(Some(list))
    }

    fn plant(&mut self, raw: &RawPlant) -> Result<PlantSpec, ScenarioError> {
        self.remember("plant.model", &raw.model);
        self.remember("plant.site", &raw.site);
        let friction = raw
            .friction
            .as_ref()
            .map(|f| self.friction(f))
            .transpose()?;
        Ok(PlantSpec {
            model: self.model_source("plant.model", &raw.model)?,
            site: raw.site.get_ref().clone(),
            friction,
            overrides: PlantOverrides {
                damping: self.per_joint("plant.damping", &raw.damping)?,
                frictionloss: self.per_joint("plant.frictionloss", &raw.frictionloss)?,
                armature: self.per_joint("plant.armature", &raw.armature)?,
            },
        })
    }

    fn friction(&mut self, raw: &RawFriction) -> Result<FrictionLaw, ScenarioError> {
        self.remember("plant.friction", &raw.law);
        let scale = match &raw.scale {
            Some(s) => self.non_negative("plant.friction.scale", s)?,
            None => 1.0,
        };
        let law = *raw.law.get_ref();
        let not_for = |key: &str, span: Option<Range<usize>>| match span {
            Some(span) => Err(self.error(span, key, format!("does not apply to law = {law:?}"))),
            None => Ok(()),
        };
        match law {
            RawFrictionLaw::Gaz => {
                for (key, value) in [
                    (
                        "plant.friction.coulomb",
                        raw.coulomb.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.stiction",
                        raw.stiction.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.viscous",
                        raw.viscous.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.stribeck_velocity",
                        raw.stribeck_velocity.as_ref().map(Spanned::span),
                    ),
                    (
                        "plant.friction.regularisation",
                        raw.regularisation.as_ref().map(Spanned::span),
                    ),
                ] {
                    not_for(key, value)?;
                }
                let coefficients = match (&raw.phi1, &raw.phi2, &raw.phi3) {
                    (None, None, None) => None,
                    (Some(a), Some(b), Some(c)) => {
                        let (a, b, c) = (a.get_ref(), b.get_ref(), c.get_ref());
                        if a.len() != b.len()
                            || a.len() != c.len()
                            || a.iter().chain(b).chain(c).any(|x| !x.is_finite())
                        {
                            return Err(self.error(
                                raw.law.span(),
                                "plant.friction",
                                "phi1, phi2 and phi3 need one finite number per joint each",
                            ));
                        }
                        Some(
                            a.iter()
                                .zip(b)
                                .zip(c)
                                .map(|((&x, &y), &z)| [x, y, z])
                                .collect(),
                        )
                    }
                    _ => {
                        return Err(self.error(
                            raw.law.span(),
                            "plant.friction",
                            "give all of phi1, phi2, phi3 or none (the Panda's)",
                        ));
                    }
                };
                Ok(FrictionLaw::Gaz {
                    coefficients: coefficients.unwrap_or_else(|| PANDA_GAZ.to_vec()),
                    scale,
                })
            }
            RawFrictionLaw::Stribeck => {
                not_for("plant.friction.phi1", raw.phi1.as_ref().map(Spanned::span))?;
                not_for("plant.friction.phi2", raw.phi2.as_ref().map(Spanned::span))?;
                not_for("plant.friction.phi3", raw.phi3.as_ref().map(Spanned::span))?;
                let Some(coulomb) = self.per_joint("plant.friction.coulomb", &raw.coulomb)? else {
                    return Err(self.error(
                        raw.law.span(),
                        "plant.friction.coulomb",
                        "is required for law = \"stribeck\"",
                    ));
                };
                let stiction = self
                    .per_joint("plant.friction.stiction", &raw.stiction)?
                    .unwrap_or_else(|| coulomb.clone());
                let viscous = self
                    .per_joint("plant.friction.viscous", &raw.viscous)?
                    .unwrap_or_else(|| vec![0.0]);
                let stribeck_velocity = match &raw.stribeck_velocity {
                    Some(v) => self.positive("plant.friction.stribeck_velocity", v)?,
                    None => 0.05,
                };
                let regularisation = match &raw.regularisation {
                    Some(v) => self.positive("plant.friction.regularisation", v)?,
                    None => 0.01,
                };
                Ok(FrictionLaw::Stribeck {
                    coulomb,
                    stiction,
                    stribeck_velocity,
                    viscous,
                    regularisation,
                    scale,
                })
            }
        }
    }

    fn gain3(
        &self,
        key: &str,
        value: &Spanned<ScalarOrList>,
    ) -> Result<Vector3<f64>, ScenarioError> {
        let v = match value.get_ref() {
            ScalarOrList::Scalar(x) => Vector3::repeat(*x),
            ScalarOrList::List(v) if v.len() == 3 => Vector3::new(v[0], v[1], v[2]),
            ScalarOrList::List(v) => {
                return Err(self.error(
                    value.span(),
                    key,
                    format!("needs 3 gains, got {}", v.len()),
                ));
            }
        };
        if v.iter().all(|x| x.is_finite() && *x > 0.0) {
            Ok(v)
        } else {
            Err(self.error(
                value.span(),
                key,
                "gains must be positive (positive-definite diagonal)",
            ))
        }
    }

    fn vector3(&self, key: &str, value: &Spanned<Vec<f64>>) -> Result<Vector3<f64>, ScenarioError> {
        self.vector3_at(key, value.get_ref(), value.span())
    }

    fn vector3_at(
        &self,
        key: &str,
        v: &[f64],
        span: Range<usize>,
    ) -> Result<Vector3<f64>, ScenarioError> {
        if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
            return Err(self.error(span, key, format!("needs 3 finite numbers, got {v:?}")));
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    fn initial(&mut self, raw: &RawInitial) -> Result<InitialState, ScenarioError> {
        self.remember("initial.q", &raw.q);
        if raw.q.get_ref().iter().any(|x| !x.is_finite()) {
            return Err(self.error(raw.q.span(), "initial.q", "needs finite joint angles"));
        }
        let qd = match &raw.qd {
            Some(qd) => {
                self.remember("initial.qd", qd);
                if qd.get_ref().len() != raw.q.get_ref().len() {
                    return Err(self.error(
                        qd.span(),
                        "initial.qd",
                        "needs as many entries as initial.q",
                    ));
                }
                if qd.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(self.error(
                        qd.span(),
                        "initial.qd",
                        "needs finite joint velocities",
                    ));
                }
                qd.get_ref().clone()
            }
            None => vec![0.0; raw.q.get_ref().len()],
        };
        if let Some(p) = &raw.offset_position {
            self.remember("initial.offset_position", p);
        }
        let offset = match (&raw.offset_position, &raw.offset_rotation_deg) {
            (None, None) => None,
            (p, r) => Some(PoseOffset {
                position: match p {
                    Some(p) => self.vector3("initial.offset_position", p)?,
                    None => Vector3::zeros(),
                },
                rotation: match r {
                    Some(r) => {
                        let v = self.vector3("initial.offset_rotation_deg", r)?;
                        Rotation3::new(v.map(f64::to_radians)).into_inner()
                    }
                    None => Matrix3::identity(),
                },
            }),
        };
        Ok(InitialState {
            q: raw.q.get_ref().clone(),
            qd,
            offset,
        })
    }

    fn rotation(
        &self,
        key: &str,
        raw: &RawRotation,
        span: Range<usize>,
    ) -> Result<Matrix3<f64>, ScenarioError> {
        match (&raw.rpy_deg, &raw.quat_wxyz) {
            (Some(rpy), None) => {
                let v = self.vector3_at(&format!("{key}.rpy_deg"), rpy, span)?;
                let r = v.map(f64::to_radians);
                Ok(Rotation3::from_euler_angles(r.x, r.y, r.z).into_inner())
            }
            (None, Some(q)) if q.len() == 4 && q.iter().all(|x| x.is_finite()) => {
                let quat = nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]);
                if (quat.norm() - 1.0).abs() > 1e-3 {
                    return Err(self.error(
                        span,
                        &format!("{key}.quat_wxyz"),
                        "must be a unit quaternion",
                    ));
                }
                Ok(UnitQuaternion::from_quaternion(quat)
                    .to_rotation_matrix()
                    .into_inner())
            }
            (None, Some(_)) => Err(self.error(
                span,
                &format!("{key}.quat_wxyz"),
                "needs 4 finite numbers (w, x, y, z)",
            )),
            _ => Err(self.error(span, key, "give exactly one of rpy_deg or quat_wxyz")),
        }
    }

    /// Two in-plane axes: unit (normalised) and perpendicular.
    fn plane(
        &self,
        key: &str,
        a: &[f64],
        b: &[f64],
        span: Range<usize>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), ScenarioError> {
        let a = self.vector3_at(&format!("{key}.axis_a"), a, span.clone())?;
        let b = self.vector3_at(&format!("{key}.axis_b"), b, span.clone())?;
        if a.norm() < 1e-9 || b.norm() < 1e-9 {
            return Err(self.error(span, key, "axis_a and axis_b must be non-zero"));
        }
        let (a, b) = (a.normalize(), b.normalize());
        if a.dot(&b).abs() > 1e-6 {
            return Err(self.error(span, key, "axis_a and axis_b must be perpendicular"));
        }
        Ok((a, b))
    }

    /// The shared parameters of the planar periodic paths (circle, lemniscate).
    #[allow(clippy::too_many_arguments)]
    fn planar(
        &self,
        key: &str,
        size_name: &str,
        size: f64,
        center: &[f64],
        axis_a: &[f64],
        axis_b: &[f64],
        period: f64,
        phase_deg: f64,
        span: Range<usize>,
    ) -> Result<Planar, ScenarioError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.error(
                    span.clone(),
                    &format!("{key}.{name}"),
                    format!("must be positive, got {v}"),
                ))
            }
        };
        let (axis_a, axis_b) = self.plane(key, axis_a, axis_b, span.clone())?;
        if !phase_deg.is_finite() {
            return Err(self.error(
                span,
                &format!("{key}.phase_deg"),
                format!("must be a finite angle, got {phase_deg}"),
            ));
        }
        Ok(Planar {
            center: self.vector3_at(&format!("{key}.center"), center, span.clone())?,
            size: positive(size_name, size)?,
            axis_a,
            axis_b,
            period: positive("period", period)?,
            phase: phase_deg.to_radians(),
        })
    }

    fn trajectory(&mut self, raw: &Spanned<Vec<RawSegment>>) -> Result<Trajectory, ScenarioError> {
        if raw.get_ref().is_empty() {
            return Err(self.error(
                raw.span(),
                "trajectory",
                "needs at least one [[trajectory]] segment",
            ));
        }
        let mut segments = Vec::new();
        for (i, seg) in raw.get_ref().iter().enumerate() {
            let key = format!("trajectory[{i}]");
            let duration = self.positive(&format!("{key}.duration"), &seg.duration)?;
            let positive = |name: &str, v: f64, span: Range<usize>| {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(self.error(
                        span,
                        &format!("{key}.{name}"),
                        format!("must be positive, got {v}"),
                    ))
                }
            };
            let pspan = seg.position.span();
            let pkey = format!("{key}.position");
            let position = match seg.position.get_ref() {
                RawPosition::Hold { point } => PositionMotion::Hold {
                    point: self.vector3_at(&format!("{pkey}.point"), point, pspan)?,
                },
                RawPosition::Circle {
                    center,
                    radius,
                    axis_a,
                    axis_b,
                    period,
                    phase_deg,
                } => {
                    let p = self.planar(
                        &pkey, "radius", *radius, center, axis_a, axis_b, *period, *phase_deg,
                        pspan,
                    )?;
                    PositionMotion::Circle {
                        center: p.center,
                        radius: p.size,
                        axis_a: p.axis_a,
                        axis_b: p.axis_b,
                        period: p.period,
                        phase: p.phase,
                    }
                }
                RawPosition::Lemniscate {
                    center,
                    amplitude,
                    axis_a,
                    axis_b,
                    period,
                    phase_deg,
                } => {
                    let p = self.planar(
                        &pkey,
                        "amplitude",
                        *amplitude,
                        center,
                        axis_a,
                        axis_b,
                        *period,
                        *phase_deg,
                        pspan,
                    )?;
                    PositionMotion::Lemniscate {
                        center: p.center,
                        amplitude: p.size,
                        axis_a: p.axis_a,
                        axis_b: p.axis_b,
                        period: p.period,
                        phase: p.phase,
                    }
                }
                RawPosition::MinimumJerk { from, to } => PositionMotion::MinimumJerk {
                    from: self.vector3_at(&format!("{pkey}.from"), from, pspan.clone())?,
                    to: self.vector3_at(&format!("{pkey}.to"), to, pspan)?,
                    duration,
                },
            };
            let ospan = seg.orientation.span();
            let okey = format!("{key}.orientation");
            let orientation = match seg.orientation.get_ref() {
                RawOrientation::Hold { rotation } => OrientationMotion::Hold {
                    rotation: self.rotation(&format!("{okey}.rotation"), rotation, ospan)?,
                },
                RawOrientation::Sinusoid {
                    base,
                    axis,
                    amplitude_deg,
                    period,
                    phase_deg,
                } => {
                    let axis = self.vector3_at(&format!("{okey}.axis"), axis, ospan.clone())?;
                    for (name, value) in
                        [("amplitude_deg", amplitude_deg), ("phase_deg", phase_deg)]
                    {
                        if !value.is_finite() {
                            return Err(self.error(
                                ospan,
                                &format!("{okey}.{name}"),
                                format!("must be a finite angle, got {value}"),
                            ));
                        }
                    }
                    if axis.norm() < 1e-9 {
                        return Err(self.error(ospan, &format!("{okey}.axis"), "must be non-zero"));
                    }
                    OrientationMotion::Sinusoid {
                        base: self.rotation(&format!("{okey}.base"), base, ospan.clone())?,
                        axis: Unit::new_normalize(axis),
                        amplitude: amplitude_deg.to_radians(),
                        period: positive("orientation.period", *period, ospan)?,
                        phase: phase_deg.to_radians(),
                    }
                }
                RawOrientation::MinimumJerkSlerp { from, to } => {
                    OrientationMotion::MinimumJerkSlerp {
                        from: self.rotation(&format!("{okey}.from"), from, ospan.clone())?,
                        to: self.rotation(&format!("{okey}.to"), to, ospan)?,
                        duration,
                    }
                }
            };
            segments.push(Segment {
                duration,
                position,
                orientation,
            });
        }
        Ok(Trajectory::new(segments))
    }

    fn disturbance(
        &mut self,
        i: usize,
        raw: &Spanned<RawDisturbance>,
    ) -> Result<Disturbance, ScenarioError> {
        let key = format!("disturbance[{i}]");
        let span = raw.span();
        self.lines
            .0
            .insert(key.clone(), line_at(self.text, span.start));
        let check = |ok: bool, what: &str| {
            if ok {
                Ok(())
            } else {
                Err(self.error(span.clone(), &key, what.to_string()))
            }
        };
        Ok(match raw.get_ref() {
            RawDisturbance::Payload {
                time,
                mass,
                com,
                inertia,
            } => {
                check(
                    time.is_finite() && *time >= 0.0,
                    "time must be zero or positive",
                )?;
                check(mass.is_finite() && *mass > 0.0, "mass must be positive")?;
                let com = self.vector3_at(&format!("{key}.com"), com, span.clone())?;
                let inertia = self.vector3_at(&format!("{key}.inertia"), inertia, span.clone())?;
                check(
                    inertia.iter().all(|&x| x > 0.0),
                    "inertia needs three positive principal moments",
                )?;
                let sum = inertia.sum();
                check(
                    inertia.iter().all(|&x| x <= sum - x),
                    "inertia violates the triangle inequality (each principal moment at most the \
                     sum of the other two): no rigid body has it",
                )?;
                Disturbance::Payload {
                    time: *time,
                    mass: *mass,
                    com,
                    inertia,
                }
            }
            RawDisturbance::ForcePulse {
                time,
                duration,
                force,
            } => {
                check(
                    time.is_finite() && *time >= 0.0,
                    "time must be zero or positive",
                )?;
                check(
                    duration.is_finite() && *duration > 0.0,
                    "duration must be positive",
                )?;
                let force = self.vector3_at(&format!("{key}.force"), force, span.clone())?;
                Disturbance::ForcePulse {
                    time: *time,
                    duration: *duration,
                    force,
                }
            }
            RawDisturbance::Measurement {
                noise_q,
                noise_qd,
                bias_q,
                delay_ticks,
                seed,
            } => {
                check(
                    noise_q.is_finite()
                        && *noise_q >= 0.0
                        && noise_qd.is_finite()
                        && *noise_qd >= 0.0,
                    "noise levels must be zero or positive",
                )?;
                let bias_q = match bias_q {
                    None => None,
                    Some(ScalarOrList::Scalar(x)) => Some(vec![*x]),
                    Some(ScalarOrList::List(v)) => Some(v.clone()),
                };
                check(
                    bias_q
                        .as_ref()
                        .is_none_or(|b| !b.is_empty() && b.iter().all(|x| x.is_finite())),
                    "bias_q needs finite numbers",
                )?;
                Disturbance::Measurement {
                    noise_q: *noise_q,
                    noise_qd: *noise_qd,
                    bias_q,
                    delay_ticks: *delay_ticks,
                    seed: *seed,
                }
            }
        })
    }

    fn sub_task(&mut self, raw: &RawSubTask) -> Result<SubTaskSpec, ScenarioError> {
        let kind_span = raw.kind.span();
        let needs = |what: &str| {
            self.error(
                kind_span.clone(),
                &format!("sub_task.{what}"),
                format!("is required for kind = {:?}", raw.kind.get_ref()),
            )
        };
        let kind = match raw.kind.get_ref() {
            RawSubTaskKind::Manipulability => SubTaskKind::Manipulability,
            RawSubTaskKind::JointLimits => SubTaskKind::JointLimits,
            RawSubTaskKind::ImpactForce => {
                let d = raw.direction.as_ref().ok_or_else(|| needs("direction"))?;
                let v = self.vector3("sub_task.direction", d)?;
                if v.norm() < 1e-9 {
                    return Err(self.error(d.span(), "sub_task.direction", "must be non-zero"));
                }
                SubTaskKind::ImpactForce {
                    direction: v.normalize(),
                }
            }
            RawSubTaskKind::PotentialEnergy => {
                let p = raw.p_max.as_ref().ok_or_else(|| needs("p_max"))?;
                let value = *p.get_ref();
                if !value.is_finite() {
                    return Err(self.error(p.span(), "sub_task.p_max", "must be finite"));
                }
                SubTaskKind::PotentialEnergy { p_max: value }
            }
            RawSubTaskKind::Posture => {
                let t = raw.target.as_ref().ok_or_else(|| needs("target"))?;
                self.remember("sub_task.target", t);
                if t.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(self.error(
                        t.span(),
                        "sub_task.target",
                        "needs finite joint angles",
                    ));
                }
                SubTaskKind::Posture {
                    target: t.get_ref().clone(),
                }
            }
        };
        for (key, value, applies) in [
            (
                "sub_task.direction",
                raw.direction.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::ImpactForce { .. }),
            ),
            (
                "sub_task.p_max",
                raw.p_max.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::PotentialEnergy { .. }),
            ),
            (
                "sub_task.target",
                raw.target.as_ref().map(Spanned::span),
                matches!(kind, SubTaskKind::Posture { .. }),
            ),
        ] {
            if let (Some(span), false) = (value, applies) {
                return Err(self.error(
                    span,
                    key,
                    format!("does not apply to kind = {:?}", raw.kind.get_ref()),
                ));
            }
        }
        let gain = self.positive("sub_task.gain", &raw.gain)?;
        let delta_bar = self
            .optional_positive("sub_task.delta_bar", &raw.delta_bar)?
            .unwrap_or(1e-6);
        let theorem2_window = match &raw.theorem2_window {
            None => None,
            Some(w) => match w.get_ref().as_slice() {
                &[t0, t1] if t0.is_finite() && t1.is_finite() && 0.0 <= t0 && t0 < t1 => {
                    self.remember("sub_task.theorem2_window", w);
                    Some([t0, t1])
                }
                _ => {
                    return Err(self.error(
                        w.span(),
                        "sub_task.theorem2_window",
                        "must be [t0, t1] with 0 ≤ t0 < t1 (s)",
                    ));
                }
            },
        };
        Ok(SubTaskSpec {
            kind,
            active: raw.active,
            alpha: self.positive("sub_task.alpha", &raw.alpha)?,
            gain,
            delta_bar,
            delta_2: self
                .optional_positive("sub_task.delta_2", &raw.delta_2)?
                .unwrap_or_else(|| optimal_delta_2(gain, delta_bar)),
            theorem2_window,
        })
    }

    /// The run must have work to judge: at least one control tick, a final window inside the run
    /// holding at least one tick, and a measurement delay shorter than the run.
    fn check_work(
        &self,
        raw: &RawScenario,
        duration: f64,
        controller: &ControllerSpec,
        criteria: &Criteria,
        disturbances: &[Disturbance],
    ) -> Result<(), ScenarioError> {
        let ticks = (duration * controller.rate).round();
        if ticks < 1.0 {
            return Err(self.error(
                raw.duration.span(),
                "duration",
                format!(
                    "holds no control tick at {} Hz (duration × rate = {:.3e}): nothing would be \
                     run or judged",
                    controller.rate,
                    duration * controller.rate
                ),
            ));
        }
        if let Some(w) = &raw.criteria.final_window {
            if criteria.final_window > duration {
                return Err(self.error(
                    w.span(),
                    "criteria.final_window",
                    format!(
                        "is longer than the run ({} s > {duration} s)",
                        criteria.final_window
                    ),
                ));
            }
            if (criteria.final_window * controller.rate).round() < 1.0 {
                return Err(self.error(
                    w.span(),
                    "criteria.final_window",
                    format!("holds no control tick at {} Hz", controller.rate),
                ));
            }
        }
        for (i, d) in disturbances.iter().enumerate() {
            if let Disturbance::Measurement { delay_ticks, .. } = d
                && *delay_ticks as f64 >= ticks
            {
                return Err(self.error(
                    raw.disturbance[i].span(),
                    &format!("disturbance[{i}].delay_ticks"),
                    format!(
                        "{delay_ticks} ticks is not shorter than the run ({ticks} control ticks)"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn optional_positive(
        &self,
        key: &str,
        value: &Option<Spanned<f64>>,
    ) -> Result<Option<f64>, ScenarioError> {
        value.as_ref().map(|v| self.positive(key, v)).transpose()
    }

    fn criteria(&mut self, raw: &RawCriteria) -> Result<Criteria, ScenarioError> {
        let max_saturation =
            self.optional_positive("criteria.max_saturation", &raw.max_saturation)?;
        if let (Some(s), Some(span)) = (
            max_saturation,
            raw.max_saturation.as_ref().map(Spanned::span),
        ) && s > 1.0
        {
            return Err(self.error(
                span,
                "criteria.max_saturation",
                "is a fraction of ticks: at most 1",
            ));
        }
        let final_window = self
            .optional_positive("criteria.final_window", &raw.final_window)?
            .unwrap_or(2.0);
        Ok(Criteria {
            final_window,
            max_final_position_error: self.optional_positive(
                "criteria.max_final_position_error",
                &raw.max_final_position_error,
            )?,
            max_final_orientation_error: self.optional_positive(
                "criteria.max_final_orientation_error",
                &raw.max_final_orientation_error,
            )?,
            max_saturation,
            max_lyapunov_increase: self
                .optional_positive("criteria.max_lyapunov_increase", &raw.max_lyapunov_increase)?,
            min_sigma: self
                .optional_positive("criteria.min_sigma", &raw.min_sigma)?
                .unwrap_or(DEFAULT_MIN_SIGMA),
            min_final_beta: raw
                .min_final_beta
                .as_ref()
                .map(|v| self.finite("criteria.min_final_beta", v))
                .transpose()?,
            min_beta_gain: raw
                .min_beta_gain
                .as_ref()
                .map(|v| self.finite("criteria.min_beta_gain", v))
                .transpose()?,
        })
    }

    fn record(&mut self, raw: &RawRecord) -> Result<RecordSpec, ScenarioError> {
        Ok(RecordSpec {
            enabled: raw.enabled.unwrap_or(true),
            scene_rate: self
                .optional_positive("record.scene_rate", &raw.scene_rate)?
                .unwrap_or(50.0),
            series_rate: self.optional_positive("record.series_rate", &raw.series_rate)?,
        })
    }
}
