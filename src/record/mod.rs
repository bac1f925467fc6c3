//! Evidence of a run: the Rerun recording (`.rrd`, with a blueprint), `summary.json`, and reading
//! recordings back.

mod blueprint;
mod compare;
mod junit;
mod recorder;
mod scene;
mod series;
mod summary;
mod verify;

pub use compare::{METRICS, RunSeries, SeriesCollector, svg_plot, write_comparison_rrd};
pub use junit::{CaseOutcome, JunitCase, junit_xml};
pub use recorder::{RecordError, RerunRecorder};
pub use summary::{write_atomically, write_summary};
pub use verify::{RrdContents, read_rrd};
