//! Campaigns: one scenario over many randomized plants (`[randomize]`), summarised as a pass rate
//! with its exact confidence interval, quantiles of every criterion's metric and the samples
//! nearest to failing. Samples stream through a [`CampaignWriter`]: each row goes to
//! `campaign.json` in sample order as soon as the rows before it are in, and only the metric
//! values (8 bytes per sample and criterion) stay in memory for the quantiles. The file is written
//! under a temporary name and renamed when its last row is in: a `campaign.json` is complete.

mod provenance;
pub mod stats;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::Serialize;
use serde_json::json;

use crate::sim::{RunEnd, RunReport};
pub use provenance::{Build, Provenance};
use stats::{clopper_pearson, quantile};

pub use crate::config::CONFIDENCE;

/// A criterion's limit and its direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    pub threshold: f64,
    /// "at least" (larger is better), else "at most".
    pub at_least: bool,
}

impl Limit {
    /// The value a sample without a measurement counts as: the failing end of the line.
    pub fn failing_value(self) -> f64 {
        if self.at_least {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    }
}

/// One sample's outcome, as a row of `campaign.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SampleRow {
    pub sample: usize,
    /// The perturbations drawn, by `[randomize]` key (one value per body or joint, or a vector).
    pub parameters: BTreeMap<String, Vec<f64>>,
    pub passed: bool,
    /// How the run ended ("completed", or why not), or why it could not run.
    pub end: String,
    /// Each criterion's metric, by criterion name.
    pub metrics: BTreeMap<String, f64>,
    /// The smallest relative slack over the criteria ((limit − value)/|limit| for "at most"),
    /// negative when failed; `None` when the run did not complete.
    pub margin: Option<f64>,
    /// The criterion with that smallest slack.
    pub closest: Option<String>,
    /// Each criterion's limit (the same in every sample; kept for the quantiles and histograms
    /// and in a shard's rows, not in `campaign.json`).
    #[serde(skip)]
    pub limits: BTreeMap<String, Limit>,
}

impl SampleRow {
    /// The row of a sample that ran.
    pub fn from_report(
        sample: usize,
        parameters: BTreeMap<String, Vec<f64>>,
        report: &RunReport,
    ) -> Self {
        let completed = report.end == RunEnd::Completed;
        let slack = |c: &crate::sim::CriterionResult| {
            let scale = c.threshold.abs().max(f64::MIN_POSITIVE);
            let s = if c.bound == "at least" {
                (c.value - c.threshold) / scale
            } else {
                (c.threshold - c.value) / scale
            };
            if s.is_nan() { f64::NEG_INFINITY } else { s }
        };
        let closest = report
            .criteria
            .iter()
            .map(|c| (slack(c), c.name.clone()))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        Self {
            sample,
            parameters,
            passed: report.passed,
            end: report.end.describe(),
            metrics: report
                .criteria
                .iter()
                .map(|c| (c.name.clone(), c.value))
                .collect(),
            margin: closest
                .as_ref()
                .filter(|_| completed)
                .map(|(s, _)| *s)
                .filter(|s| s.is_finite()),
            closest: closest.map(|(_, name)| name),
            limits: report
                .criteria
                .iter()
                .map(|c| {
                    let limit = Limit {
                        threshold: c.threshold,
                        at_least: c.bound == "at least",
                    };
                    (c.name.clone(), limit)
                })
                .collect(),
        }
    }

    /// The row of a sample that could not be set up (an unreachable start, say): a failure.
    pub fn from_error(sample: usize, parameters: BTreeMap<String, Vec<f64>>, error: &str) -> Self {
        Self {
            sample,
            parameters,
            passed: false,
            end: format!("not run: {error}"),
            metrics: BTreeMap::new(),
            margin: None,
            closest: None,
            limits: BTreeMap::new(),
        }
    }

    /// Whether the row's verdict is the one its own metrics give against its limits (a run
    /// passes when it completed and meets every criterion); else why not.
    pub fn verdict_is_its_own(&self) -> Result<(), String> {
        let failed: Vec<&str> = self
            .limits
            .iter()
            .filter(|(name, limit)| {
                let value = self.metrics.get(*name).copied().unwrap_or(f64::NAN);
                let met = value.is_finite()
                    && if limit.at_least {
                        value >= limit.threshold
                    } else {
                        value <= limit.threshold
                    };
                !met
            })
            .map(|(name, _)| name.as_str())
            .collect();
        let missing = self.metrics.keys().any(|k| !self.limits.contains_key(k));
        let passes = self.end == RunEnd::Completed.describe() && failed.is_empty() && !missing;
        match (self.passed, passes) {
            (true, false) => Err(format!(
                "it says passed, but its own metrics say it failed ({})",
                if failed.is_empty() {
                    format!("it ended: {}", self.end)
                } else {
                    failed.join(", ")
                }
            )),
            (false, true) if !self.limits.is_empty() => {
                Err("it says failed, but its own metrics meet every limit and it completed".into())
            }
            _ => Ok(()),
        }
    }

    /// Sort key of "nearest to failing": failed runs first, then the smallest margin.
    fn closeness(&self) -> f64 {
        self.margin.unwrap_or(f64::NEG_INFINITY)
    }
}

/// Quantiles of one criterion's metric over every sample: a sample that was not run, or stopped
/// before the final window, counts as failing (+∞ for "at most", −∞ for "at least"; written
/// `"inf"` / `"-inf"` in JSON).
#[derive(Debug, Clone, Serialize)]
pub struct MetricQuantiles {
    /// Every sample of the campaign (the quantiles' count).
    pub samples: usize,
    /// The samples with a measured value; the other `samples − measured` count as failing.
    pub measured: usize,
    #[serde(serialize_with = "number_or_infinity")]
    pub p05: f64,
    #[serde(serialize_with = "number_or_infinity")]
    pub p50: f64,
    #[serde(serialize_with = "number_or_infinity")]
    pub p95: f64,
    #[serde(serialize_with = "number_or_infinity")]
    pub max: f64,
    #[serde(serialize_with = "number_or_infinity")]
    pub min: f64,
}

/// A finite number as itself, ±∞ as the strings "inf" / "-inf" (JSON has no infinity), NaN as
/// null.
fn number_or_infinity<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    match *x {
        x if x.is_finite() => s.serialize_f64(x),
        x if x == f64::INFINITY => s.serialize_str("inf"),
        x if x == f64::NEG_INFINITY => s.serialize_str("-inf"),
        _ => s.serialize_none(),
    }
}

/// What a campaign concludes.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignSummary {
    pub scenario: String,
    pub provenance: Provenance,
    pub samples: usize,
    pub passed: usize,
    pub pass_rate: f64,
    /// The 95 % Clopper–Pearson interval of the pass rate.
    pub pass_rate_interval: [f64; 2],
    pub confidence: f64,
    /// `[criteria] min_pass_rate`, and whether the interval's lower end meets it.
    pub min_pass_rate: Option<f64>,
    pub meets_min_pass_rate: bool,
    pub metrics: BTreeMap<String, MetricQuantiles>,
    /// The samples nearest to failing, nearest first: (sample, margin, criterion).
    pub worst: Vec<(usize, Option<f64>, Option<String>)>,
    pub failing: Vec<usize>,
}

/// Each criterion's sorted measured values, its limit, and how many samples have no value.
pub type MetricDistributions = BTreeMap<String, (Vec<f64>, Option<f64>, usize)>;

/// Writes `campaign.json` row by row in sample order and keeps what the summary needs.
pub struct CampaignWriter {
    file: std::io::BufWriter<std::fs::File>,
    /// The file being written (`.campaign.json.part`) and its name once complete.
    partial: std::path::PathBuf,
    path: std::path::PathBuf,
    provenance: Provenance,
    /// Rows that arrived before a lower-numbered one.
    waiting: BTreeMap<usize, SampleRow>,
    next: usize,
    written: usize,
    passed: usize,
    values: BTreeMap<String, Vec<f64>>,
    limits: BTreeMap<String, Limit>,
    worst: Vec<(f64, usize, Option<f64>, Option<String>)>,
    keep_worst: usize,
    failing: Vec<usize>,
}

impl CampaignWriter {
    /// Starts `path` (`campaign.json`, written as a hidden `.part` sibling until [`finish`])
    /// for rows from sample 0 on; keeps the `keep_worst` samples nearest to failing.
    ///
    /// [`finish`]: CampaignWriter::finish
    pub fn create(path: &Path, keep_worst: usize, provenance: &Provenance) -> Result<Self, String> {
        let name = path.file_name().map_or_else(
            || "campaign.json".into(),
            |n| n.to_string_lossy().into_owned(),
        );
        let partial = path.with_file_name(format!(".{name}.part"));
        let file = std::fs::File::create(&partial)
            .map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
        let mut file = std::io::BufWriter::new(file);
        let head = format!(
            "{{\n  \"provenance\": {},\n  \"samples\": [\n",
            serde_json::to_string(provenance).map_err(|e| e.to_string())?
        );
        file.write_all(head.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
        Ok(Self {
            file,
            partial,
            path: path.to_path_buf(),
            provenance: provenance.clone(),
            waiting: BTreeMap::new(),
            next: 0,
            written: 0,
            passed: 0,
            values: BTreeMap::new(),
            limits: BTreeMap::new(),
            worst: Vec::new(),
            keep_worst,
            failing: Vec::new(),
        })
    }

    /// Rows written so far.
    pub fn rows_written(&self) -> usize {
        self.written
    }

    /// Takes a row (in any order) and writes every row now in sequence.
    pub fn add(&mut self, row: SampleRow) -> Result<(), String> {
        self.waiting.insert(row.sample, row);
        while let Some(row) = self.waiting.remove(&self.next) {
            self.write(&row)?;
            self.next += 1;
        }
        Ok(())
    }

    fn write(&mut self, row: &SampleRow) -> Result<(), String> {
        let text = serde_json::to_string(row).map_err(|e| e.to_string())?;
        let separator: &[u8] = if self.written == 0 {
            b"    "
        } else {
            b",\n    "
        };
        self.file
            .write_all(separator)
            .and_then(|()| self.file.write_all(text.as_bytes()))
            .map_err(|e| format!("cannot write campaign.json: {e}"))?;
        self.written += 1;
        if row.passed {
            self.passed += 1;
        } else {
            self.failing.push(row.sample);
        }
        for (name, &limit) in &row.limits {
            self.limits.entry(name.clone()).or_insert(limit);
            self.values.entry(name.clone()).or_default();
        }
        for (name, &value) in &row.metrics {
            if value.is_finite() {
                self.values.entry(name.clone()).or_default().push(value);
            }
        }
        self.worst
            .push((row.closeness(), row.sample, row.margin, row.closest.clone()));
        self.worst
            .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        self.worst.truncate(self.keep_worst);
        Ok(())
    }

    /// Closes `campaign.json` (renamed into place) and summarises; also returns each criterion's
    /// sorted measured values, limit and unmeasured count, for the histograms. Rows still waiting
    /// (a gap in the samples) are an error naming the first missing sample, and leave no
    /// `campaign.json`.
    pub fn finish(
        mut self,
        scenario: &str,
        min_pass_rate: Option<f64>,
    ) -> Result<(CampaignSummary, MetricDistributions), String> {
        if let Some(first) = self.waiting.keys().next() {
            let _ = std::fs::remove_file(&self.partial);
            return Err(format!(
                "sample {} is missing (sample {first} arrived after it)",
                self.next
            ));
        }
        self.file
            .write_all(b"\n  ]\n}\n")
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("cannot write {}: {e}", self.partial.display()))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| {
            format!(
                "cannot rename {} to {}: {e}",
                self.partial.display(),
                self.path.display()
            )
        })?;
        let (lower, upper) = clopper_pearson(self.passed, self.written, CONFIDENCE);
        let mut distributions = BTreeMap::new();
        let mut metrics = BTreeMap::new();
        for (name, mut measured) in self.values {
            measured.sort_by(f64::total_cmp);
            let limit = self.limits.get(&name).copied();
            let unmeasured = self.written - measured.len();
            // Every sample counts: the unmeasured ones at the failing end.
            let failing = limit.map_or(f64::INFINITY, Limit::failing_value);
            let mut all = measured.clone();
            all.extend(std::iter::repeat_n(failing, unmeasured));
            all.sort_by(f64::total_cmp);
            let q = MetricQuantiles {
                samples: all.len(),
                measured: measured.len(),
                p05: quantile(&all, 0.05),
                p50: quantile(&all, 0.5),
                p95: quantile(&all, 0.95),
                max: all.last().copied().unwrap_or(f64::NAN),
                min: all.first().copied().unwrap_or(f64::NAN),
            };
            distributions.insert(
                name.clone(),
                (measured, limit.map(|l| l.threshold), unmeasured),
            );
            metrics.insert(name, q);
        }
        let summary = CampaignSummary {
            scenario: scenario.to_string(),
            provenance: self.provenance,
            samples: self.written,
            passed: self.passed,
            pass_rate: if self.written == 0 {
                0.0
            } else {
                self.passed as f64 / self.written as f64
            },
            pass_rate_interval: [lower, upper],
            confidence: CONFIDENCE,
            min_pass_rate,
            // Without a minimum, every sample must pass.
            meets_min_pass_rate: match min_pass_rate {
                Some(m) => lower >= m,
                None => self.passed == self.written,
            },
            metrics,
            worst: self
                .worst
                .into_iter()
                .map(|(_, sample, margin, closest)| (sample, margin, closest))
                .collect(),
            failing: self.failing,
        };
        Ok((summary, distributions))
    }
}

impl CampaignSummary {
    /// "38/40 passed, 95.0 % (95 % CI 83.1–99.4 %)".
    pub fn describe(&self) -> String {
        format!(
            "{}/{} passed, {:.1} % ({:.0} % CI {:.1}–{:.1} %)",
            self.passed,
            self.samples,
            100.0 * self.pass_rate,
            100.0 * self.confidence,
            100.0 * self.pass_rate_interval[0],
            100.0 * self.pass_rate_interval[1]
        )
    }

    /// As JSON, for `campaign-summary.json` and the suite summary.
    pub fn to_json(&self) -> serde_json::Value {
        json!(self)
    }
}
