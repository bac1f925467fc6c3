//! The 3D scene: the arm's geoms posed from the plant, end-effector frames, the desired path and
//! the actual trail.

use rerun::{
    Boxes3D, Capsules3D, Color, Cylinders3D, LineStrips3D, Mesh3D, Quaternion, RecordingStream,
    RecordingStreamResult, Transform3D, TransformAxes3D, ViewCoordinates,
};

use crate::mujoco::{GeomShape, Model, ObjectKind};
use crate::trajectory::Trajectory;

/// Root of the 3D scene.
pub const WORLD: &str = "world";

/// Entity path of a body (the world body's geoms sit under `world/static`).
pub fn body_entity(model: &Model, body: usize) -> String {
    if body == 0 {
        return format!("{WORLD}/static");
    }
    let name = model.name(ObjectKind::Body, body);
    let name = if name.is_empty() {
        format!("body{body}")
    } else {
        name
    };
    format!("{WORLD}/arm/{name}")
}

fn color(rgba: &[f32]) -> Color {
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

/// MuJoCo's default geom colour: a geom left at it shows its material's colour.
const DEFAULT_GEOM_RGBA: [f32; 4] = [0.5, 0.5, 0.5, 1.0];

/// The colour MuJoCo shows a geom in: its own, or its material's when it has one and kept the
/// default colour.
fn geom_rgba(model: &Model, g: usize) -> [f32; 4] {
    let own = &model.geom_rgba()[4 * g..4 * g + 4];
    match usize::try_from(model.geom_matid()[g]) {
        Ok(m) if own == DEFAULT_GEOM_RGBA => {
            let rgba = &model.mat_rgba()[4 * m..4 * m + 4];
            [rgba[0], rgba[1], rgba[2], rgba[3]]
        }
        _ => [own[0], own[1], own[2], own[3]],
    }
}

/// The highest geom group MuJoCo's viewer shows by default; higher groups (Menagerie puts its
/// collision meshes in group 3) are not drawn, so visual and collision copies do not overlap.
const MAX_VISIBLE_GROUP: i32 = 2;

/// A mesh geom as Rerun's `Mesh3D`, from the compiled model's own vertex, normal and face arrays.
fn mesh_geom(model: &Model, g: usize, rgba: [f32; 4]) -> Option<Mesh3D> {
    let mesh = usize::try_from(model.geom_dataid()[g]).ok()?;
    let (vertices, normals, faces) = model.mesh(mesh);
    let triple_f = |v: &[f32]| [v[0], v[1], v[2]];
    let triple_u = |f: &[i32]| [f[0] as u32, f[1] as u32, f[2] as u32];
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Some(
        Mesh3D::new(vertices.chunks_exact(3).map(triple_f))
            .with_vertex_normals(normals.chunks_exact(3).map(triple_f))
            .with_triangle_indices(faces.chunks_exact(3).map(triple_u))
            .with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(
                c(rgba[0]),
                c(rgba[1]),
                c(rgba[2]),
                c(rgba[3]),
            )),
    )
}

/// Logs every drawable geom once, as static data in its body's frame.
pub fn log_geometry(rec: &RecordingStream, model: &Model) -> RecordingStreamResult<()> {
    rec.log_static(WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    for g in 0..model.ngeom() {
        if model.geom_group()[g] > MAX_VISIBLE_GROUP {
            continue;
        }
        let body = model.geom_bodyid()[g] as usize;
        let entity = format!("{}/geom{g}", body_entity(model, body));
        let size = &model.geom_size()[3 * g..3 * g + 3];
        let pos = &model.geom_pos()[3 * g..3 * g + 3];
        let q = &model.geom_quat()[4 * g..4 * g + 4];
        let rgba_f = geom_rgba(model, g);
        let rgba = color(&rgba_f);
        let frame = Transform3D::from_translation([pos[0] as f32, pos[1] as f32, pos[2] as f32])
            .with_quaternion(Quaternion::from_xyzw([
                q[1] as f32,
                q[2] as f32,
                q[3] as f32,
                q[0] as f32,
            ]));
        let (r, half) = (size[0] as f32, size[1] as f32);
        match GeomShape::of(model.geom_type()[g]) {
            GeomShape::Capsule => {
                rec.log_static(entity.as_str(), &frame)?;
                // Rerun's capsule runs from its origin along +z.
                rec.log_static(
                    entity.as_str(),
                    &Capsules3D::from_lengths_and_radii([2.0 * half], [r])
                        .with_translations([[0.0, 0.0, -half]])
                        .with_colors([rgba]),
                )?;
            }
            GeomShape::Cylinder => {
                rec.log_static(entity.as_str(), &frame)?;
                rec.log_static(
                    entity.as_str(),
                    &Cylinders3D::from_lengths_and_radii([2.0 * half], [r]).with_colors([rgba]),
                )?;
            }
            GeomShape::Sphere => {
                rec.log_static(entity.as_str(), &frame)?;
                rec.log_static(
                    entity.as_str(),
                    &rerun::Ellipsoids3D::from_radii([r]).with_colors([rgba]),
                )?;
            }
            GeomShape::Box => {
                rec.log_static(entity.as_str(), &frame)?;
                rec.log_static(
                    entity.as_str(),
                    &Boxes3D::from_half_sizes([[r, half, size[2] as f32]]).with_colors([rgba]),
                )?;
            }
            GeomShape::Plane => {
                rec.log_static(entity.as_str(), &frame)?;
                let extent = |x: f64| if x > 0.0 { x as f32 } else { 2.0 };
                rec.log_static(
                    entity.as_str(),
                    &Boxes3D::from_half_sizes([[extent(size[0]), extent(size[1]), 0.001]])
                        .with_colors([rgba])
                        .with_fill_mode(rerun::FillMode::Solid),
                )?;
            }
            GeomShape::Mesh => {
                if let Some(mesh) = mesh_geom(model, g, rgba_f) {
                    rec.log_static(entity.as_str(), &frame)?;
                    rec.log_static(entity.as_str(), &mesh)?;
                }
            }
            GeomShape::Other => {}
        }
    }
    Ok(())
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
