//! Campaigns: one scenario over many randomized plants (`[randomize]`), summarised as a pass rate
//! with its exact confidence interval, quantiles of every criterion's metric and the samples
//! nearest to failing. Samples stream through a [`CampaignWriter`]: each row goes to
//! `campaign.json` in sample order as soon as the rows before it are in, and only the metric
//! values (8 bytes per sample and criterion) stay in memory for the quantiles.

pub mod stats;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::Serialize;
use serde_json::json;

use crate::sim::{RunEnd, RunReport};
use stats::{clopper_pearson, quantile};

/// The confidence of the pass rate's interval.
pub const CONFIDENCE: f64 = 0.95;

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
    /// Each criterion's limit (the same in every sample; kept for the histograms and in a
    /// shard's rows, not in `campaign.json`).
    #[serde(skip)]
    pub limits: BTreeMap<String, f64>,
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
                .map(|c| (c.name.clone(), c.threshold))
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

    /// Sort key of "nearest to failing": failed runs first, then the smallest margin.
    fn closeness(&self) -> f64 {
        self.margin.unwrap_or(f64::NEG_INFINITY)
    }
}

/// Quantiles of one criterion's metric over the samples that reported it.
#[derive(Debug, Clone, Serialize)]
pub struct MetricQuantiles {
    pub samples: usize,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
    pub min: f64,
}

/// What a campaign concludes.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignSummary {
    pub scenario: String,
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

/// Each criterion's sorted values over the samples and its limit.
pub type MetricDistributions = BTreeMap<String, (Vec<f64>, Option<f64>)>;

/// Writes `campaign.json` row by row in sample order and keeps what the summary needs.
pub struct CampaignWriter {
    file: std::io::BufWriter<std::fs::File>,
    /// Rows that arrived before a lower-numbered one.
    waiting: BTreeMap<usize, SampleRow>,
    next: usize,
    written: usize,
    passed: usize,
    values: BTreeMap<String, Vec<f64>>,
    limits: BTreeMap<String, f64>,
    worst: Vec<(f64, usize, Option<f64>, Option<String>)>,
    keep_worst: usize,
    failing: Vec<usize>,
}

impl CampaignWriter {
    /// Starts `path` (`campaign.json`) for rows from sample 0 on; keeps the `keep_worst` samples
    /// nearest to failing.
    pub fn create(path: &Path, keep_worst: usize) -> Result<Self, String> {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut file = std::io::BufWriter::new(file);
        file.write_all(b"[\n")
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(Self {
            file,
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
        let separator: &[u8] = if self.written == 0 { b"  " } else { b",\n  " };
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

    /// Closes `campaign.json` and summarises; also returns each criterion's sorted values and
    /// limit, for the histograms. Rows still waiting (a gap in the samples) are an error naming
    /// the first missing sample.
    pub fn finish(
        mut self,
        scenario: &str,
        min_pass_rate: Option<f64>,
    ) -> Result<(CampaignSummary, MetricDistributions), String> {
        if let Some(first) = self.waiting.keys().next() {
            return Err(format!(
                "sample {} is missing (sample {first} arrived after it)",
                self.next
            ));
        }
        self.file
            .write_all(b"\n]\n")
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("cannot write campaign.json: {e}"))?;
        let (lower, upper) = clopper_pearson(self.passed, self.written, CONFIDENCE);
        let mut distributions = BTreeMap::new();
        let metrics = self
            .values
            .into_iter()
            .map(|(name, mut v)| {
                v.sort_by(f64::total_cmp);
                let q = MetricQuantiles {
                    samples: v.len(),
                    p05: quantile(&v, 0.05),
                    p50: quantile(&v, 0.5),
                    p95: quantile(&v, 0.95),
                    max: v.last().copied().unwrap_or(f64::NAN),
                    min: v.first().copied().unwrap_or(f64::NAN),
                };
                distributions.insert(name.clone(), (v, self.limits.get(&name).copied()));
                (name, q)
            })
            .collect();
        let summary = CampaignSummary {
            scenario: scenario.to_string(),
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
