//! Checking `[[trajectory]]`: segments, positions, orientations and rotations.

use super::*;

impl Checker<'_> {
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
                    format!("must be positive, got {v:?}"),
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

    /// `origin` of the segments: one value for all of them ("world" when none gives it).
    pub(super) fn trajectory_origin(
        &self,
        raw: &Spanned<Vec<RawSegment>>,
    ) -> Result<TrajectoryOrigin, ScenarioError> {
        let mut origin = None;
        for (i, seg) in raw.get_ref().iter().enumerate() {
            let Some(value) = &seg.origin else { continue };
            let key = format!("trajectory[{i}].origin");
            let this = match value.get_ref().as_str() {
                "world" => TrajectoryOrigin::World,
                "start" => TrajectoryOrigin::Start,
                other => {
                    return Err(self.error(
                        value.span(),
                        &key,
                        format!(
                            "{other:?} is not an origin: \"world\" (the base frame) or \"start\" \
                             (the arm's start pose)"
                        ),
                    ));
                }
            };
            match origin {
                Some(first) if first != this => {
                    return Err(self.error(
                        value.span(),
                        &key,
                        "differs from an earlier segment's: one trajectory has one origin",
                    ));
                }
                _ => origin = Some(this),
            }
        }
        Ok(origin.unwrap_or(TrajectoryOrigin::World))
    }

    pub(super) fn trajectory(
        &mut self,
        raw: &Spanned<Vec<RawSegment>>,
    ) -> Result<Trajectory, ScenarioError> {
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
            let position = self.position_motion(&key, seg, duration)?;
            let orientation = self.orientation_motion(&key, seg, duration)?;
            let segment = Segment {
                duration,
                position,
                orientation,
            };
            // Numbers each finite can still make a path that is not (a period so short that
            // 2π/period overflows): refused here, not blamed on the controller that follows it.
            const SAMPLES: usize = 64;
            for k in 0..=SAMPLES {
                let t = duration * k as f64 / SAMPLES as f64;
                if let Some(what) = segment.sample(t).non_finite() {
                    return Err(self.error(
                        seg.duration.span(),
                        &key,
                        format!(
                            "its desired {what} is not finite at t = {t} s into the segment: a \
                             period, size or duration this far out of scale overflows"
                        ),
                    ));
                }
            }
            segments.push(segment);
        }
        Ok(Trajectory::new(segments))
    }

    /// A segment's `position`: its kind and the kind's keys, checked.
    fn position_motion(
        &self,
        key: &str,
        seg: &RawSegment,
        duration: f64,
    ) -> Result<PositionMotion, ScenarioError> {
        let pspan = seg.position.span();
        let pkey = format!("{key}.position");
        Ok(match seg.position.get_ref() {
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
                    &pkey, "radius", *radius, center, axis_a, axis_b, *period, *phase_deg, pspan,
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
        })
    }

    /// A segment's `orientation`: its kind and the kind's keys, checked.
    fn orientation_motion(
        &self,
        key: &str,
        seg: &RawSegment,
        duration: f64,
    ) -> Result<OrientationMotion, ScenarioError> {
        let positive = |name: &str, v: f64, span: Range<usize>| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.error(
                    span,
                    &format!("{key}.{name}"),
                    format!("must be positive, got {v:?}"),
                ))
            }
        };
        let ospan = seg.orientation.span();
        let okey = format!("{key}.orientation");
        Ok(match seg.orientation.get_ref() {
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
                for (name, value) in [("amplitude_deg", amplitude_deg), ("phase_deg", phase_deg)] {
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
            RawOrientation::MinimumJerkSlerp { from, to } => OrientationMotion::MinimumJerkSlerp {
                from: self.rotation(&format!("{okey}.from"), from, ospan.clone())?,
                to: self.rotation(&format!("{okey}.to"), to, ospan)?,
                duration,
            },
        })
    }
}
