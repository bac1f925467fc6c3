//! The 3D scene buffered in memory and sent to Rerun in column batches, like the time series:
//! one `send_columns` per entity and batch instead of one `log` per entity and frame (each of
//! those serialises its own Arrow arrays and wakes the batcher thread).

use std::collections::VecDeque;

use rerun::{Color, LineStrips3D, RecordingStream, RecordingStreamResult, TimeColumn, Transform3D};

use super::series::TIMELINE;

/// Scene frames buffered before a batch is sent (one second at the default 50 Hz).
const BATCH_FRAMES: usize = 50;

/// A pose (translation, column-major rotation) in single precision, as Rerun stores it.
pub type Pose = ([f32; 3], [f32; 9]);

/// One entity's poses over time.
struct PoseColumn {
    entity: String,
    times: Vec<f64>,
    poses: Vec<Pose>,
}

impl PoseColumn {
    fn flush(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = TimeColumn::new_duration_secs(TIMELINE, self.times.drain(..));
        let (translations, rotations): (Vec<[f32; 3]>, Vec<[f32; 9]>) =
            self.poses.drain(..).unzip();
        let columns = Transform3D::update_fields()
            .with_many_translation(translations)
            .with_many_mat3x3(rotations.into_iter().map(rerun::datatypes::Mat3x3))
            .columns_of_unit_batches()?;
        rec.send_columns(self.entity.as_str(), [time], columns)
    }
}

/// A trail of recent positions, drawn as one line strip per frame.
pub struct Trail {
    entity: String,
    length: usize,
    color: Color,
    radius: f32,
    recent: VecDeque<[f32; 3]>,
    times: Vec<f64>,
    strips: Vec<Vec<[f32; 3]>>,
}

impl Trail {
    fn flush(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let rows = self.times.len();
        let time = TimeColumn::new_duration_secs(TIMELINE, self.times.drain(..));
        let columns = LineStrips3D::update_fields()
            .with_strips(self.strips.drain(..))
            .with_colors(std::iter::repeat_n(self.color, rows))
            .with_radii(std::iter::repeat_n(self.radius, rows))
            .columns_of_unit_batches()?;
        rec.send_columns(self.entity.as_str(), [time], columns)
    }
}

/// Every moving part of the scene: poses by entity, and trails.
#[derive(Default)]
pub struct SceneColumns {
    poses: Vec<PoseColumn>,
    trails: Vec<Trail>,
    frames: usize,
}

impl SceneColumns {
    /// Declares an entity with a pose; returns its handle for [`SceneColumns::pose`].
    pub fn add_pose(&mut self, entity: impl Into<String>) -> usize {
        self.poses.push(PoseColumn {
            entity: entity.into(),
            times: Vec::with_capacity(BATCH_FRAMES),
            poses: Vec::with_capacity(BATCH_FRAMES),
        });
        self.poses.len() - 1
    }

    /// Declares a trail of the last `length` points; returns its handle for
    /// [`SceneColumns::trail_point`].
    pub fn add_trail(
        &mut self,
        entity: impl Into<String>,
        length: usize,
        color: Color,
        radius: f32,
    ) -> usize {
        self.trails.push(Trail {
            entity: entity.into(),
            length,
            color,
            radius,
            recent: VecDeque::with_capacity(length + 1),
            times: Vec::with_capacity(BATCH_FRAMES),
            strips: Vec::with_capacity(BATCH_FRAMES),
        });
        self.trails.len() - 1
    }

    pub fn pose(&mut self, handle: usize, time: f64, pose: Pose) {
        let column = &mut self.poses[handle];
        column.times.push(time);
        column.poses.push(pose);
    }

    /// Adds a point to a trail and buffers the trail as it now is.
    pub fn trail_point(&mut self, handle: usize, time: f64, point: [f32; 3]) {
        let trail = &mut self.trails[handle];
        trail.recent.push_back(point);
        while trail.recent.len() > trail.length {
            trail.recent.pop_front();
        }
        trail.times.push(time);
        trail.strips.push(trail.recent.iter().copied().collect());
    }

    /// Ends a frame; sends the batch when it is full.
    pub fn end_frame(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        self.frames += 1;
        if self.frames >= BATCH_FRAMES {
            self.flush(rec)?;
        }
        Ok(())
    }

    /// Sends every buffered frame.
    pub fn flush(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        self.frames = 0;
        for column in &mut self.poses {
            column.flush(rec)?;
        }
        for trail in &mut self.trails {
            trail.flush(rec)?;
        }
        Ok(())
    }
}
