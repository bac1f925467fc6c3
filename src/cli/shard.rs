//! Scale-out: `suite --shard I/N` runs one share of the campaigns' samples and writes a partial
//! result; `mjharness merge OUT PARTIAL...` combines the partials into what a single-machine
//! `suite` writes (the same bytes, wall times aside).
//!
//! Work is split by (campaign, sample) in suite order, each unit to the shard with the least
//! expected work so far (a sample's control ticks), so the split depends only on the inputs and N.

use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::CommandResult;
use super::campaign::{CampaignCase, check_nominal, conclude, randomization_of, run_samples};
use super::suite::{SuiteOutputs, suite_title, write_outputs};
use crate::campaign::{CampaignWriter, SampleRow};
use crate::scenario::{DEFAULT_MAX_RUNS, Scenario, expand_scenario_file_within};

/// This process's share: shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Shard {
    pub index: usize,
    pub count: usize,
}

/// `I/N`, or `auto`: Slurm's `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT` (a job array from 0),
/// else a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` with `MJHARNESS_SHARD_COUNT`.
pub(super) fn parse_shard(spec: &str) -> Result<Shard, String> {
    let number = |name: &str, text: &str| {
        text.trim()
            .parse::<usize>()
            .map_err(|_| format!("--shard {spec}: {name} {text:?} is not a whole number"))
    };
    let (index, count) = if spec == "auto" {
        let var = |name: &str| std::env::var(name).ok();
        match (
            var("SLURM_ARRAY_TASK_ID"),
            var("SLURM_ARRAY_TASK_COUNT"),
            var("JOB_COMPLETION_INDEX"),
            var("MJHARNESS_SHARD_COUNT"),
        ) {
            (Some(i), Some(n), _, _) => (
                number("SLURM_ARRAY_TASK_ID", &i)?,
                number("SLURM_ARRAY_TASK_COUNT", &n)?,
            ),
            (_, _, Some(i), Some(n)) => (
                number("JOB_COMPLETION_INDEX", &i)?,
                number("MJHARNESS_SHARD_COUNT", &n)?,
            ),
            _ => {
                return Err(
                    "--shard auto needs SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (a Slurm job \
                     array), or JOB_COMPLETION_INDEX and MJHARNESS_SHARD_COUNT (a Kubernetes \
                     Indexed Job)"
                        .into(),
                );
            }
        }
    } else {
        let (i, n) = spec
            .split_once('/')
            .ok_or_else(|| format!("--shard {spec:?} is not I/N (e.g. 0/4) or auto"))?;
        (number("I", i)?, number("N", n)?)
    };
    if count == 0 || index >= count {
        return Err(format!(
            "--shard {spec}: shard {index} of {count} does not exist (shards are 0 to N − 1)"
        ));
    }
    Ok(Shard { index, count })
}

/// The shard of each unit: in order, to the shard with the least cost so far (lowest index on
/// ties).
pub(super) fn assign(costs: &[f64], count: usize) -> Vec<usize> {
    let mut load = vec![0.0f64; count];
    costs
        .iter()
        .map(|&c| {
            let shard = (0..count)
                .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
                .unwrap_or(0);
            load[shard] += c;
            shard
        })
        .collect()
}

/// What a finished shard leaves beside its rows, and what `merge` checks.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    shard: usize,
    shards: usize,
    /// The scenario files as the suite was given them.
    inputs: Vec<PathBuf>,
    /// Campaign names with their sample counts, in suite order.
    campaigns: Vec<(String, usize)>,
    /// How many samples this shard ran.
    samples: usize,
}

const MANIFEST: &str = "partial.json";
const ROWS: &str = "rows.jsonl";

/// A row as a shard keeps it: every number as its IEEE-754 bits (a JSON integer, which parses
/// back exactly; serde_json's decimal parsing can be one ulp off), with the criteria's limits
/// for the merged histograms.
#[derive(Serialize, Deserialize)]
struct ShardLine {
    sample: usize,
    parameters: BTreeMap<String, Vec<u64>>,
    passed: bool,
    end: String,
    metrics: BTreeMap<String, u64>,
    margin: Option<u64>,
    closest: Option<String>,
    limits: BTreeMap<String, u64>,
}

impl ShardLine {
    fn of(row: SampleRow) -> Self {
        let bits =
            |m: BTreeMap<String, f64>| m.into_iter().map(|(k, v)| (k, v.to_bits())).collect();
        Self {
            sample: row.sample,
            parameters: row
                .parameters
                .into_iter()
                .map(|(k, v)| (k, v.into_iter().map(f64::to_bits).collect()))
                .collect(),
            passed: row.passed,
            end: row.end,
            metrics: bits(row.metrics),
            margin: row.margin.map(f64::to_bits),
            closest: row.closest,
            limits: bits(row.limits),
        }
    }

    fn row(self) -> SampleRow {
        let floats =
            |m: BTreeMap<String, u64>| m.into_iter().map(|(k, v)| (k, f64::from_bits(v))).collect();
        SampleRow {
            sample: self.sample,
            parameters: self
                .parameters
                .into_iter()
                .map(|(k, v)| (k, v.into_iter().map(f64::from_bits).collect()))
                .collect(),
            passed: self.passed,
            end: self.end,
            metrics: floats(self.metrics),
            margin: self.margin.map(f64::from_bits),
            closest: self.closest,
            limits: floats(self.limits),
        }
    }
}

/// The campaigns of `inputs` with the file each came from, in suite order; plain scenarios
/// cannot be sharded.
fn campaigns_of(inputs: &[PathBuf], max_runs: usize) -> Result<Vec<(PathBuf, Scenario)>, String> {
    let mut out = Vec::new();
    for file in inputs {
        for scenario in expand_scenario_file_within(file, max_runs).map_err(|e| e.to_string())? {
            if scenario.randomize.is_none() {
                return Err(format!(
                    "{}: scenario {:?} is not a campaign; --shard splits campaigns' samples (run \
                     plain scenarios with `mjharness suite` unsharded)",
                    file.display(),
                    scenario.name
                ));
            }
            out.push((file.clone(), scenario));
        }
    }
    Ok(out)
}

/// `suite --shard`: this shard's samples of every campaign, into `out/<campaign>/rows.jsonl`,
/// then `out/partial.json`.
pub(super) fn run_shard(
    files: &[PathBuf],
    shard: Shard,
    out: &Path,
    jobs: usize,
    max_runs: usize,
    max_steps: f64,
    cancel: &AtomicBool,
) -> CommandResult {
    let campaigns: Vec<Scenario> = campaigns_of(files, max_runs)?
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    let mut units = Vec::new();
    let mut costs = Vec::new();
    for (c, scenario) in campaigns.iter().enumerate() {
        let samples = randomization_of(scenario)?.samples;
        let ticks = scenario.duration * scenario.controller.rate;
        units.extend((0..samples).map(|k| (c, k)));
        costs.extend(std::iter::repeat_n(ticks, samples));
    }
    if units.len() > max_runs {
        return Err(format!(
            "the campaigns hold {} samples, more than --max-runs {max_runs}",
            units.len()
        )
        .into());
    }
    let owner = assign(&costs, shard.count);
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let _ = std::fs::remove_file(out.join(MANIFEST)); // a rerun of a killed shard starts over
    let mut ran = 0;
    say!(
        "shard {}/{}: {} of {} samples from {} campaigns",
        shard.index,
        shard.count,
        owner.iter().filter(|&&s| s == shard.index).count(),
        units.len(),
        campaigns.len()
    );
    for (c, scenario) in campaigns.iter().enumerate() {
        let mine: Vec<usize> = units
            .iter()
            .zip(&owner)
            .filter(|((campaign, _), s)| *campaign == c && **s == shard.index)
            .map(|((_, k), _)| *k)
            .collect();
        let dir = out.join(&scenario.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let path = dir.join(ROWS);
        let file = std::fs::File::create(&path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        if mine.is_empty() {
            continue;
        }
        check_nominal(scenario, max_steps)?;
        let rows = Mutex::new(std::io::BufWriter::new(file));
        run_samples(scenario, &mine, jobs, max_steps, cancel, &|row| {
            let line = serde_json::to_string(&ShardLine::of(row)).map_err(|e| e.to_string())?;
            let mut w = rows.lock().map_err(|_| "a worker panicked".to_string())?;
            writeln!(w, "{line}").map_err(|e| format!("cannot write {}: {e}", path.display()))
        })?;
        rows.into_inner()
            .map_err(|_| "a worker panicked".to_string())?
            .flush()
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        ran += mine.len();
    }
    let manifest = Manifest {
        format: 1,
        shard: shard.index,
        shards: shard.count,
        inputs: files.to_vec(),
        campaigns: campaigns
            .iter()
            .map(|s| {
                (
                    s.name.clone(),
                    s.randomize.as_ref().map_or(0, |r| r.samples),
                )
            })
            .collect(),
        samples: ran,
    };
    crate::record::write_atomically(
        &out.join(MANIFEST),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    say!(
        "shard {}/{}: {ran} samples; partial result in {}",
        shard.index,
        shard.count,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args)]
pub(super) struct MergeArgs {
    /// Output folder (must not exist or be empty: nothing is overwritten).
    out: PathBuf,
    /// The shards' output folders (each with its `partial.json`).
    #[arg(required = true)]
    partials: Vec<PathBuf>,
    /// Also write a JUnit XML report here.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Do not re-run the worst samples with recording.
    #[arg(long)]
    no_record: bool,
    /// Refuse a matrix that expands into more runs than this.
    #[arg(long, default_value_t = DEFAULT_MAX_RUNS)]
    max_runs: usize,
}

/// `mjharness merge OUT PARTIAL...`: exit 0 when every campaign passes, 1 when one fails, 2 when
/// the partials cannot be merged (missing or duplicate shards, different inputs).
pub(super) fn merge(args: &MergeArgs) -> CommandResult {
    let started = Instant::now();
    let mut manifests = Vec::new();
    for p in &args.partials {
        let path = p.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "{}: no readable {MANIFEST} ({e}): that shard did not finish; run it again",
                p.display()
            )
        })?;
        let m: Manifest =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        manifests.push((p.clone(), m));
    }
    let first = &manifests[0].1;
    let count = first.shards;
    for (p, m) in &manifests {
        if m.shards != count || m.inputs != first.inputs || m.campaigns != first.campaigns {
            return Err(format!(
                "{} is shard {} of {} over {:?}, unlike {} (shard {} of {} over {:?}): they are not \
                 parts of one suite",
                p.display(),
                m.shard,
                m.shards,
                m.inputs,
                manifests[0].0.display(),
                first.shard,
                count,
                first.inputs
            )
            .into());
        }
    }
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (p, m) in &manifests {
        if let Some(other) = seen.insert(m.shard, p) {
            return Err(format!(
                "shard {} is given twice: {} and {}",
                m.shard,
                other.display(),
                p.display()
            )
            .into());
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(format!("shards {} of {count} are missing", missing.join(", ")).into());
    }
    if args.out.exists()
        && std::fs::read_dir(&args.out)
            .map_err(|e| format!("cannot read {}: {e}", args.out.display()))?
            .next()
            .is_some()
    {
        return Err(format!(
            "{} exists and is not empty: merge writes a fresh folder and overwrites nothing",
            args.out.display()
        )
        .into());
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let campaigns = campaigns_of(&first.inputs, args.max_runs)?;
    let cancel = AtomicBool::new(false);
    let mut cases = Vec::new();
    for (file, scenario) in &campaigns {
        let case_started = Instant::now();
        let randomization = randomization_of(scenario)?;
        let dir = args.out.join(&scenario.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let mut writer = CampaignWriter::create(&dir.join("campaign.json"), randomization.worst)?;
        let mut from: BTreeMap<usize, PathBuf> = BTreeMap::new();
        for (p, _) in &manifests {
            let path = p.join(&scenario.name).join(ROWS);
            let file = std::fs::File::open(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
                let line = line.map_err(|e| format!("{}: {e}", path.display()))?;
                let row = serde_json::from_str::<ShardLine>(&line)
                    .map_err(|e| format!("{} line {}: {e}", path.display(), n + 1))?
                    .row();
                if let Some(other) = from.insert(row.sample, path.clone()) {
                    return Err(format!(
                        "campaign {}: sample {} is in both {} and {}",
                        scenario.name,
                        row.sample,
                        other.display(),
                        path.display()
                    )
                    .into());
                }
                writer.add(row)?;
            }
        }
        if writer.rows_written() != randomization.samples {
            let absent: Vec<String> = (0..randomization.samples)
                .filter(|k| !from.contains_key(k))
                .take(20)
                .map(|k| k.to_string())
                .collect();
            return Err(format!(
                "campaign {}: samples {} are in no partial",
                scenario.name,
                absent.join(", ")
            )
            .into());
        }
        let mut figures = Vec::new();
        let result = conclude(
            file,
            scenario,
            writer,
            &dir,
            !args.no_record,
            &cancel,
            &mut figures,
        );
        cases.push(CampaignCase {
            file: file.clone(),
            name: scenario.name.clone(),
            description: scenario.description.clone(),
            seconds: case_started.elapsed().as_secs_f64(),
            variants: scenario.variants.clone(),
            result,
            figures,
        });
    }
    write_outputs(
        &SuiteOutputs {
            out: &args.out,
            title: suite_title(&first.inputs),
            junit: args.junit.as_deref(),
            record: !args.no_record,
            started,
        },
        &[],
        &cases,
    )
}
