//! `--record all|failures|none` (and `--no-record`): which runs of a suite, a campaign's re-run
//! worst samples, or a merge keep their Rerun recording. `failures` keeps a CI artifact small:
//! every run is recorded, and a run that passed has its recording removed once it has passed
//! (the suite's `compare.rrd` is written either way).

/// Which runs keep their recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum RecordChoice {
    /// Every run's.
    #[default]
    All,
    /// Only the recordings of runs that failed.
    Failures,
    /// None.
    None,
}

#[derive(clap::Args, Clone, Copy, Default)]
pub(super) struct RecordArgs {
    /// Which runs keep their Rerun recording: all, failures (a passing run's is removed once it
    /// has passed; compare.rrd is kept) or none.
    #[arg(long, value_enum, default_value_t = RecordChoice::All, conflicts_with = "no_record")]
    record: RecordChoice,
    /// Write no Rerun recordings (`--record none`).
    #[arg(long)]
    no_record: bool,
}

impl RecordArgs {
    pub(super) fn choice(self) -> RecordChoice {
        if self.no_record {
            RecordChoice::None
        } else {
            self.record
        }
    }

    /// Whether any run is recorded.
    pub(super) fn any(self) -> bool {
        self.choice() != RecordChoice::None
    }

    /// Whether a run that passed keeps its recording.
    pub(super) fn keeps_passing(self) -> bool {
        self.choice() == RecordChoice::All
    }
}
