//! Evidence of a run: the Rerun recording (`.rrd`, with a blueprint), `summary.json`, and reading
//! recordings back.

mod blueprint;
mod compare;
mod histogram;
mod html;
mod junit;
mod plots;
mod recorder;
mod run_plots;
mod scene;
mod scene_columns;
mod series;
mod summary;
mod verify;

pub use compare::{METRICS, RunSeries, SeriesCollector, write_comparison_rrd};
pub use histogram::{Histogram, write_histogram};
pub use html::{
    CriterionRow, PageFigure, RunPage, VerdictRow, write_run_report, write_suite_report,
};
pub use junit::{CaseOutcome, JunitCase, junit_xml};
pub use plots::{Figure, FigureFiles, Line, write_figure};
pub use recorder::{RecordError, RerunRecorder};
pub use run_plots::RunPlotCollector;
pub use summary::{write_atomically, write_summary};
pub use verify::{RrdContents, read_rrd};
