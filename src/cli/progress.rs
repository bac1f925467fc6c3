//! Progress displays with `indicatif`: a bar in simulated seconds for one run, and for a suite a
//! bar with the count, rate, ETA and failures so far, each failure printed above it. Where the
//! output is not a terminal (CI logs) a suite prints a plain line every
//! [`PLAIN_LINE_INTERVAL`] instead of redrawing; `--quiet` silences both.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::sim::{Observer, RunReport, TickSample};

/// How often a suite's progress line is printed when stderr is not a terminal.
pub(super) const PLAIN_LINE_INTERVAL: Duration = Duration::from_secs(10);

/// Simulated milliseconds per bar unit.
const MS: f64 = 1000.0;

/// One run's bar, in simulated seconds, with the current ‖e_p‖.
pub(super) struct RunProgress {
    bar: ProgressBar,
    last: Instant,
}

impl RunProgress {
    pub(super) fn new(duration: f64, quiet: bool) -> Self {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(
                Some((duration * MS) as u64),
                ProgressDrawTarget::stderr(),
            )
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise}, ETA {eta}]")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Self {
            bar,
            last: Instant::now(),
        }
    }
}

impl Observer for RunProgress {
    fn tick(&mut self, sample: &TickSample<'_>) {
        if self.last.elapsed() < Duration::from_millis(100) {
            return;
        }
        self.last = Instant::now();
        self.bar.set_position((sample.time * MS) as u64);
        self.bar.set_message(format!(
            "t = {:.2} s, ‖e_p‖ = {:.2e} m",
            sample.time,
            sample.output.errors.e_p.norm()
        ));
    }

    fn finish(&mut self, _report: &RunReport) {
        self.bar.finish_and_clear();
    }
}

/// A suite's progress over its scenarios.
pub(super) struct SuiteProgress {
    bar: ProgressBar,
    plain: bool,
    quiet: bool,
    total: usize,
    done: usize,
    failed: usize,
    started: Instant,
    last_line: Instant,
}

impl SuiteProgress {
    pub(super) fn new(total: usize, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if quiet || !terminal {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} scenarios, {per_sec}, ETA {eta}, {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message("0 failed");
        Self {
            bar,
            plain: !terminal && !quiet,
            quiet,
            total,
            done: 0,
            failed: 0,
            started: Instant::now(),
            last_line: Instant::now(),
        }
    }

    /// One scenario finished: `line` describes it; failures are printed above the bar.
    pub(super) fn finished(&mut self, line: &str, failed: bool) {
        self.done += 1;
        self.failed += usize::from(failed);
        if failed && !self.quiet {
            self.bar.suspend(|| complain!("{line}"));
        }
        self.bar.set_message(format!("{} failed", self.failed));
        self.bar.inc(1);
        if self.plain
            && (self.last_line.elapsed() >= PLAIN_LINE_INTERVAL || self.done == self.total)
        {
            self.last_line = Instant::now();
            let elapsed = self.started.elapsed().as_secs_f64();
            let eta = elapsed / self.done as f64 * (self.total - self.done) as f64;
            complain!(
                "suite: {} of {} done, {} failed, {:.1} s elapsed, ETA {:.0} s",
                self.done,
                self.total,
                self.failed,
                elapsed,
                eta
            );
        }
    }

    pub(super) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
