//! Time series buffered in memory and sent to Rerun in column batches, off the per-tick path.

use rerun::{RecordingStream, Scalars, TimeColumn};

/// The timeline every series and scene entity is logged on.
pub const TIMELINE: &str = "sim_time";

/// Rows buffered before a batch is sent.
const BATCH_ROWS: usize = 1000;

/// One entity with `width` scalars per row (e.g. x, y, z, norm).
struct Series {
    entity: String,
    width: usize,
    values: Vec<f64>,
}

/// All series of a run, sharing one time column.
pub struct SeriesBuffer {
    times: Vec<f64>,
    series: Vec<Series>,
}

impl SeriesBuffer {
    pub fn new() -> Self {
        Self {
            times: Vec::with_capacity(BATCH_ROWS),
            series: Vec::new(),
        }
    }

    /// Declares a series; returns its handle for [`SeriesBuffer::push`].
    pub fn add(&mut self, entity: impl Into<String>, width: usize) -> usize {
        self.series.push(Series {
            entity: entity.into(),
            width,
            values: Vec::with_capacity(BATCH_ROWS * width),
        });
        self.series.len() - 1
    }

    /// Starts a row at time `t`; every series must then get exactly one `push`.
    pub fn start_row(&mut self, t: f64) {
        self.times.push(t);
    }

    pub fn push(&mut self, handle: usize, values: &[f64]) {
        let series = &mut self.series[handle];
        debug_assert_eq!(values.len(), series.width);
        series.values.extend_from_slice(values);
    }

    /// Sends the batch when it is full.
    pub fn maybe_flush(&mut self, rec: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        if self.times.len() >= BATCH_ROWS {
            self.flush(rec)?;
        }
        Ok(())
    }

    /// Sends every buffered row.
    pub fn flush(&mut self, rec: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let rows = self.times.len();
        for series in &mut self.series {
            let time = TimeColumn::new_duration_secs(TIMELINE, self.times.iter().copied());
            let values = std::mem::take(&mut series.values);
            let columns = Scalars::new(values).columns(std::iter::repeat_n(series.width, rows))?;
            rec.send_columns(series.entity.as_str(), [time], columns)?;
        }
        self.times.clear();
        Ok(())
    }
}
