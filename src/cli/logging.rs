//! A minimal `log` backend: warnings (MuJoCo's included) always go to stderr, info with `--verbose`.

use log::{Level, LevelFilter, Metadata, Record};

struct StderrLogger {
    level: Level,
}

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &Record) {
        if self.enabled(record.metadata()) {
            let level = record.level().as_str().to_lowercase();
            complain!("{level} [{}]: {}", record.target(), record.args());
        }
    }

    fn flush(&self) {}
}

pub(super) fn init(verbose: bool) {
    let level = if verbose { Level::Info } else { Level::Warn };
    let logger = Box::leak(Box::new(StderrLogger { level }));
    if log::set_logger(logger).is_ok() {
        log::set_max_level(if verbose {
            LevelFilter::Info
        } else {
            LevelFilter::Warn
        });
    }
}
