//! The MuJoCo model's bodies and drawable geoms as a plant-neutral [`Scene`].

use super::model::{GeomShape, Model, ObjectKind};
use crate::plant::{Scene, SceneBody, SceneGeom, SceneShape};

/// MuJoCo's default geom colour: a geom left at it shows its material's colour.
const DEFAULT_GEOM_RGBA: [f32; 4] = [0.5, 0.5, 0.5, 1.0];

/// The highest geom group MuJoCo's viewer shows by default; higher groups (Menagerie puts its
/// collision meshes in group 3) are not drawn, so visual and collision copies do not overlap.
const MAX_VISIBLE_GROUP: i32 = 2;

/// Every body (0 the world) with the geoms MuJoCo's viewer shows by default.
pub(super) fn scene_of(model: &Model) -> Scene {
    let mut bodies: Vec<SceneBody> = (0..model.nbody())
        .map(|body| SceneBody {
            name: model.name(ObjectKind::Body, body),
            geoms: Vec::new(),
        })
        .collect();
    for g in 0..model.ngeom() {
        if model.geom_group()[g] > MAX_VISIBLE_GROUP {
            continue;
        }
        let Some(shape) = shape_of(model, g) else {
            continue;
        };
        let pos = &model.geom_pos()[3 * g..3 * g + 3];
        let q = &model.geom_quat()[4 * g..4 * g + 4];
        bodies[model.geom_bodyid()[g] as usize]
            .geoms
            .push(SceneGeom {
                index: g,
                shape,
                position: [pos[0], pos[1], pos[2]],
                quaternion: [q[0], q[1], q[2], q[3]],
                rgba: geom_rgba(model, g),
            });
    }
    Scene { bodies }
}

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

/// Geom `g`'s shape; `None` for one that is not drawn (height fields, ellipsoids, a mesh geom
/// without its mesh).
fn shape_of(model: &Model, g: usize) -> Option<SceneShape> {
    let size = &model.geom_size()[3 * g..3 * g + 3];
    let (r, half) = (size[0], size[1]);
    Some(match GeomShape::of(model.geom_type()[g]) {
        GeomShape::Capsule => SceneShape::Capsule {
            radius: r,
            half_length: half,
        },
        GeomShape::Cylinder => SceneShape::Cylinder {
            radius: r,
            half_length: half,
        },
        GeomShape::Sphere => SceneShape::Sphere { radius: r },
        GeomShape::Box => SceneShape::Box {
            half_sizes: [size[0], size[1], size[2]],
        },
        GeomShape::Plane => {
            let extent = |x: f64| (x > 0.0).then_some(x);
            SceneShape::Plane {
                half_sizes: [extent(size[0]), extent(size[1])],
            }
        }
        GeomShape::Mesh => {
            let mesh = usize::try_from(model.geom_dataid()[g]).ok()?;
            let (vertices, normals, faces) = model.mesh(mesh);
            let triple_f = |v: &[f32]| [v[0], v[1], v[2]];
            SceneShape::Mesh {
                vertices: vertices.chunks_exact(3).map(triple_f).collect(),
                normals: normals.chunks_exact(3).map(triple_f).collect(),
                triangles: faces
                    .chunks_exact(3)
                    .map(|f| [f[0] as u32, f[1] as u32, f[2] as u32])
                    .collect(),
            }
        }
        GeomShape::Other => return None,
    })
}
