//! What a plant shows of itself for 3D display, engine-free: its bodies' shapes once
//! ([`Scene`]), their poses at each frame ([`crate::plant::Plant::body_poses`]).

/// A pose: the translation and the row-major rotation matrix.
pub type BodyPose = ([f64; 3], [f64; 9]);

/// The plant's bodies as drawn: body 0 is the world (static), the rest move.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub bodies: Vec<SceneBody>,
}

/// One body: its name (empty when it has none) and its shapes in its own frame.
#[derive(Debug, Clone, Default)]
pub struct SceneBody {
    pub name: String,
    pub geoms: Vec<SceneGeom>,
}

/// One drawable shape, placed in its body's frame.
#[derive(Debug, Clone)]
pub struct SceneGeom {
    /// The plant's own index of the shape (it names the shape's entity).
    pub index: usize,
    pub shape: SceneShape,
    pub position: [f64; 3],
    /// (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Linear RGBA in [0, 1].
    pub rgba: [f32; 4],
}

/// A shape, centred on its frame.
#[derive(Debug, Clone)]
pub enum SceneShape {
    /// Along z.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    /// Along z.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Sphere {
        radius: f64,
    },
    Box {
        half_sizes: [f64; 3],
    },
    /// In the xy-plane; `None` for an infinite extent.
    Plane {
        half_sizes: [Option<f64>; 2],
    },
    Mesh {
        vertices: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        triangles: Vec<[u32; 3]>,
    },
}
