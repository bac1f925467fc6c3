//! The 3D scene: the arm's geoms posed from the plant, end-effector frames, the desired path and
//! the actual trail.

use rerun::{
    Boxes3D, Capsules3D, Color, Cylinders3D, LineStrips3D, Mesh3D, Quaternion, RecordingStream,
    RecordingStreamResult, Transform3D, TransformAxes3D, ViewCoordinates,
};

use crate::plant::{Scene, SceneGeom, SceneShape};
use crate::trajectory::Trajectory;

/// Root of the 3D scene.
pub const WORLD: &str = "world";

/// Entity path of a body (the world body's geoms sit under `world/static`).
pub fn body_entity(scene: &Scene, body: usize) -> String {
    if body == 0 {
        return format!("{WORLD}/static");
    }
    let name = &scene.bodies[body].name;
    if name.is_empty() {
        format!("{WORLD}/arm/body{body}")
    } else {
        format!("{WORLD}/arm/{name}")
    }
}

fn color(rgba: &[f32; 4]) -> Color {
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

/// Logs every shape of the plant's scene once, as static data in its body's frame.
pub fn log_geometry(rec: &RecordingStream, scene: &Scene) -> RecordingStreamResult<()> {
    rec.log_static(WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    for (body, contents) in scene.bodies.iter().enumerate() {
        for geom in &contents.geoms {
            log_geom(
                rec,
                &format!("{}/geom{}", body_entity(scene, body), geom.index),
                geom,
            )?;
        }
    }
    Ok(())
}

fn log_geom(rec: &RecordingStream, entity: &str, geom: &SceneGeom) -> RecordingStreamResult<()> {
    let (pos, q) = (geom.position, geom.quaternion);
    let frame = Transform3D::from_translation([pos[0] as f32, pos[1] as f32, pos[2] as f32])
        .with_quaternion(Quaternion::from_xyzw([
            q[1] as f32,
            q[2] as f32,
            q[3] as f32,
            q[0] as f32,
        ]));
    let rgba = color(&geom.rgba);
    rec.log_static(entity, &frame)?;
    match &geom.shape {
        SceneShape::Capsule {
            radius,
            half_length,
        } => {
            let half = *half_length as f32;
            // Rerun's capsule runs from its origin along +z.
            rec.log_static(
                entity,
                &Capsules3D::from_lengths_and_radii([2.0 * half], [*radius as f32])
                    .with_translations([[0.0, 0.0, -half]])
                    .with_colors([rgba]),
            )
        }
        SceneShape::Cylinder {
            radius,
            half_length,
        } => rec.log_static(
            entity,
            &Cylinders3D::from_lengths_and_radii([2.0 * *half_length as f32], [*radius as f32])
                .with_colors([rgba]),
        ),
        SceneShape::Sphere { radius } => rec.log_static(
            entity,
            &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([rgba]),
        ),
        SceneShape::Box { half_sizes } => rec.log_static(
            entity,
            &Boxes3D::from_half_sizes([half_sizes.map(|x| x as f32)]).with_colors([rgba]),
        ),
        SceneShape::Plane { half_sizes } => {
            let extent = |x: Option<f64>| x.map_or(2.0, |x| x as f32);
            rec.log_static(
                entity,
                &Boxes3D::from_half_sizes([[extent(half_sizes[0]), extent(half_sizes[1]), 0.001]])
                    .with_colors([rgba])
                    .with_fill_mode(rerun::FillMode::Solid),
            )
        }
        SceneShape::Mesh {
            vertices,
            normals,
            triangles,
        } => {
            let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
            let [r, g, b, a] = geom.rgba;
            rec.log_static(
                entity,
                &Mesh3D::new(vertices.iter().copied())
                    .with_vertex_normals(normals.iter().copied())
                    .with_triangle_indices(triangles.iter().copied())
                    .with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(
                        c(r),
                        c(g),
                        c(b),
                        c(a),
                    )),
            )
        }
    }
}

/// The desired path over the whole trajectory, as one static line.
pub fn log_desired_path(
    rec: &RecordingStream,
    trajectory: &Trajectory,
    duration: f64,
) -> RecordingStreamResult<()> {
    let samples = 400;
    let points: Vec<[f32; 3]> = (0..=samples)
        .map(|k| {
            let p = trajectory
                .sample(duration * f64::from(k) / f64::from(samples))
                .position;
            [p.x as f32, p.y as f32, p.z as f32]
        })
        .collect();
    rec.log_static(
        format!("{WORLD}/desired/path"),
        &LineStrips3D::new([points])
            .with_colors([Color::from_rgb(80, 160, 255)])
            .with_radii([0.002]),
    )
}

/// Axes drawn at the end-effector frames, m.
pub const AXIS_LENGTH: f32 = 0.08;

/// Marks the entity as a frame drawn with axes (static, once).
pub fn log_frame_axes(rec: &RecordingStream, entity: &str) -> RecordingStreamResult<()> {
    rec.log_static(entity, &TransformAxes3D::new(AXIS_LENGTH))
}

/// A row-major 3×3 (MuJoCo, nalgebra row slices) as Rerun's column-major 9 floats.
pub fn column_major(row_major: &[f64; 9]) -> [f32; 9] {
    let m = row_major;
    [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]].map(|x| x as f32)
}
