//! Time series buffered in memory and sent to Rerun in column batches, off the per-tick path.
//!
//! Rows may be decimated by buckets of ticks: of each bucket the row of the tick with the highest
//! score (the true position error) is kept, so that a plot at the lower rate still shows every
//! peak of the error (the recording's largest error is the run's), and the run's last tick is
//! always kept (its final value).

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
    /// The row being written, and the best row of the current bucket (for a derived series, the
    /// payload it is derived from).
    candidate: Vec<f64>,
    best: Vec<f64>,
    /// For a series derived from a payload ([`SeriesBuffer::add_derived`]): the one value of a
    /// kept row, from its payload.
    derive: Option<fn(&[f64]) -> f64>,
}

impl Series {
    /// Appends a kept row (a payload becomes its derived value).
    fn keep(values: &mut Vec<f64>, derive: Option<fn(&[f64]) -> f64>, row: &[f64]) {
        match derive {
            Some(derive) => values.push(derive(row)),
            None => values.extend_from_slice(row),
        }
    }
}

/// All series of a run, sharing one time column.
pub struct SeriesBuffer {
    times: Vec<f64>,
    series: Vec<Series>,
    /// Ticks per kept row.
    bucket: usize,
    in_bucket: usize,
    candidate_time: f64,
    best_time: f64,
    best_score: f64,
    /// Whether the last row ended was its bucket's best (else it is still the candidate, kept
    /// by `finish` as the run's final value).
    last_is_best: bool,
}

impl SeriesBuffer {
    /// Keeps one row of every `bucket` ticks (1: every tick).
    pub fn new(bucket: usize) -> Self {
        Self {
            times: Vec::with_capacity(BATCH_ROWS),
            series: Vec::new(),
            bucket: bucket.max(1),
            in_bucket: 0,
            candidate_time: 0.0,
            best_time: 0.0,
            best_score: f64::NEG_INFINITY,
            last_is_best: true,
        }
    }

    /// Declares a series; returns its handle for [`SeriesBuffer::push`].
    pub fn add(&mut self, entity: impl Into<String>, width: usize) -> usize {
        self.declare(entity.into(), width, width, None)
    }

    /// Declares a series of one value per row that is costly to compute: each row pushes a
    /// `payload_width` payload, and `derive` turns it into the value for the rows kept only (one
    /// in a bucket), not for every tick.
    pub fn add_derived(
        &mut self,
        entity: impl Into<String>,
        payload_width: usize,
        derive: fn(&[f64]) -> f64,
    ) -> usize {
        self.declare(entity.into(), 1, payload_width, Some(derive))
    }

    fn declare(
        &mut self,
        entity: String,
        width: usize,
        payload_width: usize,
        derive: Option<fn(&[f64]) -> f64>,
    ) -> usize {
        self.series.push(Series {
            entity,
            width,
            values: Vec::with_capacity(BATCH_ROWS * width),
            candidate: Vec::with_capacity(payload_width),
            best: Vec::with_capacity(payload_width),
            derive,
        });
        self.series.len() - 1
    }

    /// Starts a row at time `t`; every series must then get exactly one `push`, and the row
    /// ends with [`SeriesBuffer::end_row`].
    pub fn start_row(&mut self, t: f64) {
        self.candidate_time = t;
        for series in &mut self.series {
            series.candidate.clear();
        }
    }

    pub fn push(&mut self, handle: usize, values: &[f64]) {
        let series = &mut self.series[handle];
        debug_assert!(series.derive.is_some() || values.len() == series.width);
        series.candidate.extend_from_slice(values);
    }

    /// Ends the row with its `score`: the bucket keeps its highest-scoring row (a NaN scores
    /// highest: a blow-up is never decimated away), written when the bucket is full.
    pub fn end_row(&mut self, score: f64) {
        let best = self.in_bucket == 0 || score.is_nan() || score > self.best_score;
        if best {
            for series in &mut self.series {
                std::mem::swap(&mut series.candidate, &mut series.best);
            }
            self.best_time = self.candidate_time;
            self.best_score = if score.is_nan() { f64::INFINITY } else { score };
        }
        self.last_is_best = best;
        self.in_bucket += 1;
        if self.in_bucket == self.bucket {
            self.keep_best();
        }
    }

    /// Moves the bucket's best row into the batch and opens the next bucket.
    fn keep_best(&mut self) {
        if self.in_bucket == 0 {
            return;
        }
        self.times.push(self.best_time);
        for series in &mut self.series {
            Series::keep(&mut series.values, series.derive, &series.best);
        }
        self.in_bucket = 0;
        self.best_score = f64::NEG_INFINITY;
    }

    /// Keeps what the last, unfinished bucket holds: its best row, and the run's last row when
    /// that is another (the final value). Call once, after the last tick.
    pub fn finish(&mut self) {
        self.keep_best();
        // A row that was not its bucket's best is never kept but here, as the last one.
        if !self.last_is_best {
            self.times.push(self.candidate_time);
            for series in &mut self.series {
                Series::keep(&mut series.values, series.derive, &series.candidate);
            }
            self.last_is_best = true;
        }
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
