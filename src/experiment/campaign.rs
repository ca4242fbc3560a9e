//! Campaigns: every design point × replicate as a lift, in parallel, with a crash-safe results file.
//!
//! Each finished run is added to `runs.csv` by rewriting the file under a temporary name and renaming it,
//! so the file always holds exactly the finished runs. `--resume` reads it and runs only what is missing;
//! a campaign killed at any moment loses at most the runs that were in flight. `--shard K/N` runs only the
//! runs whose number is K modulo N (1-based) into `runs.shard-K-of-N.csv`; `merge_shards` combines them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use super::events::{BatchEvent, RunId};
use super::formats::results_table::{
    LIFT_COLUMNS, TableError, lift_cells, read_table, write_table,
};
use super::lift::RunError;
use super::run::{HeapSummary, RunFailure, run_and_measure};
use super::workers::{Next, run_queue};
use crate::doe::DoeError;
use crate::doe::analysis::{Dataset, RunLabels};
use crate::doe::design::{DesignFile, DesignPoint, SeedPlan};
use crate::experiment::preset::{LoadedPreset, Preset, PresetError};

/// Errors of a campaign.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The design or a run's preset is refused.
    #[error("{0}")]
    BadInput(String),
    /// A run failed.
    #[error("run {index} replicate {replicate}: {source}")]
    Run {
        /// Design point.
        index: usize,
        /// Replicate.
        replicate: usize,
        /// Why.
        source: RunFailure,
    },
    /// Reading or writing the results.
    #[error("{0}")]
    Io(String),
    /// Some runs failed; every other run finished and is in the results file, and `--resume` retries
    /// the failed ones.
    #[error(
        "{failed} run(s) failed, the first: {first}; the others are in the results file, --resume retries the failed ones"
    )]
    Incomplete {
        /// How many failed.
        failed: usize,
        /// The first failure.
        first: String,
    },
    /// Stopped on request: the runs that finished are in the results file, the running ones were
    /// dropped, and `--resume` carries on.
    #[error(
        "stopped on request with {finished} of {total} runs finished; they are in the results file, --resume carries on"
    )]
    Stopped {
        /// Runs in the results file.
        finished: usize,
        /// Runs of the design (or shard).
        total: usize,
    },
}

impl From<PresetError> for CampaignError {
    fn from(e: PresetError) -> Self {
        Self::BadInput(e.to_string())
    }
}

impl From<DoeError> for CampaignError {
    fn from(e: DoeError) -> Self {
        Self::BadInput(e.to_string())
    }
}

/// One finished run (a row of runs.csv).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunRow {
    /// Design point (1-based).
    pub index: usize,
    /// Replicate (1-based).
    pub replicate: usize,
    /// Factor values by name.
    pub factors: BTreeMap<String, f64>,
    /// Seed of the run.
    pub seed: u64,
    /// The heap.
    #[serde(flatten)]
    pub heap: HeapSummary,
}

/// The analysis input of finished runs: one column per named factor (NaN where a row lacks it), the
/// angle, and each row's design point and replicate.
pub fn rows_dataset(factors: &[String], rows: &[RunRow]) -> Dataset {
    Dataset {
        labels: RunLabels {
            run: Some(rows.iter().map(|r| r.index).collect()),
            replicate: Some(rows.iter().map(|r| r.replicate).collect()),
        },
        factors: factors.to_vec(),
        columns: factors
            .iter()
            .map(|n| {
                rows.iter()
                    .map(|r| r.factors.get(n).copied().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect(),
        response: rows.iter().map(|r| r.heap.angle_deg).collect(),
    }
}

/// A loaded design with its base preset.
pub struct Campaign {
    /// The design.
    pub design: DesignFile,
    /// The design file, for messages.
    pub file: String,
    /// Folder of the design file.
    pub dir: PathBuf,
    /// The base preset text.
    base_text: String,
    /// The base preset's path.
    base_path: PathBuf,
}

/// The seed of a run: the base seed mixed with the point and replicate (SplitMix64), so replicates differ
/// and a rerun of the same design agrees. With common seeds every point passes `index` 0.
pub fn run_seed(base: u64, index: usize, replicate: usize) -> u64 {
    let mut z = base ^ ((index as u64) << 32) ^ replicate as u64;
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) >> 1
}

/// Which runs a shard takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Parses "K/N" with 1 <= K <= N.
    pub fn parse(s: &str) -> Result<Self, CampaignError> {
        let bad = || CampaignError::BadInput(format!("--shard {s}: expected K/N with 1 <= K <= N"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// The results file of this shard.
    pub fn file_name(&self) -> String {
        format!("runs.shard-{}-of-{}.csv", self.k, self.n)
    }
}

impl Campaign {
    /// Loads a design file and its base preset.
    pub fn load(path: &Path) -> Result<Self, CampaignError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CampaignError::BadInput(format!("{file}: cannot read: {e}")))?;
        let design = DesignFile::parse(&text, &file)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let base_path = dir.join(&design.base_preset);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            CampaignError::BadInput(format!(
                "{file}: base_preset {}: cannot read: {e}",
                base_path.display()
            ))
        })?;
        let c = Self {
            design,
            file,
            dir,
            base_text,
            base_path,
        };
        // Refuse bad keys or levels before anything runs or is written.
        for p in c.design.points()? {
            c.preset_for(&p, 1)?;
        }
        Ok(c)
    }

    /// The preset of one run: base + `[set]` + factor values + seed.
    pub fn preset_for(
        &self,
        point: &DesignPoint,
        replicate: usize,
    ) -> Result<LoadedPreset, CampaignError> {
        let mut sets = self.design.set_overrides();
        for (f, v) in self.design.factors.iter().zip(&point.values) {
            sets.push(format!("{}={v}", f.key));
        }
        let base = Preset::parse(
            &self.base_text,
            &self.base_path.display().to_string(),
            &sets,
        )
        .map_err(|e| {
            CampaignError::BadInput(format!("{} (design {}, run {})", e, self.file, point.index))
        })?;
        let mut preset = base;
        let seed_point = match self.design.seeds {
            SeedPlan::Common => 0,
            SeedPlan::Independent => point.index,
        };
        preset.numerics.seed = run_seed(preset.numerics.seed, seed_point, replicate);
        Ok(LoadedPreset {
            preset,
            file: self.base_path.display().to_string(),
            dir: Some(
                self.base_path
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default(),
            ),
        })
    }

    /// All (point, replicate) pairs in order, filtered by the shard.
    pub fn runs(&self, shard: Option<Shard>) -> Result<Vec<(DesignPoint, usize)>, CampaignError> {
        let mut out = Vec::new();
        let mut number = 0;
        for p in self.design.points()? {
            for rep in 1..=self.design.replicates {
                number += 1;
                if shard.is_none_or(|s| (number - 1) % s.n == s.k - 1) {
                    out.push((p.clone(), rep));
                }
            }
        }
        Ok(out)
    }

    /// CSV header of the results file.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string(), "replicate".to_string()];
        h.extend(self.design.factors.iter().map(|f| f.name.clone()));
        h.extend(LIFT_COLUMNS.map(String::from));
        h
    }
}

/// Reads finished rows of a results file (missing file: none). Rows must match the header.
pub fn read_rows(path: &Path, campaign: &Campaign) -> Result<Vec<RunRow>, CampaignError> {
    let factors = &campaign.design.factors;
    let nf = factors.len();
    let rows = read_table(path, &campaign.header(), "this design", |c| {
        let (heap, seed) = c.lift(2 + nf)?;
        Ok(RunRow {
            index: c.whole(0)? as usize,
            replicate: c.whole(1)? as usize,
            factors: (factors.iter().enumerate())
                .map(|(i, f)| Ok((f.name.clone(), c.number(2 + i)?)))
                .collect::<Result<_, TableError>>()?,
            seed,
            heap,
        })
    });
    rows.map_err(|e| CampaignError::Io(e.to_string()))
}

/// Writes the rows (sorted by run and replicate) atomically.
pub fn write_rows(path: &Path, campaign: &Campaign, rows: &[RunRow]) -> Result<(), CampaignError> {
    let mut sorted = rows.to_vec();
    sorted.sort_by_key(|r| (r.index, r.replicate));
    let cells = sorted.iter().map(|r| {
        let mut rec = vec![r.index.to_string(), r.replicate.to_string()];
        rec.extend(campaign.design.factors.iter().map(|f| {
            r.factors
                .get(&f.name)
                .map(|v| v.to_string())
                .unwrap_or_default()
        }));
        rec.extend(lift_cells(&r.heap, r.seed));
        rec
    });
    write_table(path, &campaign.header(), cells).map_err(|e| CampaignError::Io(e.to_string()))
}

/// Progress of a campaign.
pub type CampaignEvent = BatchEvent<RunRow>;

/// Runs every missing run of `campaign` into `out/<results file>` with `jobs` lifts at a time, each on a pool of
/// `threads_per_job`. Returns all rows of the file (old and new). Setting `cancel` stops the running lifts
/// at their next check (a fraction of a second of simulated time) and starts no more.
#[allow(clippy::too_many_arguments)] // each is one of the campaign's independent choices
pub fn run_campaign(
    campaign: &Campaign,
    out: &Path,
    jobs: usize,
    threads_per_job: usize,
    resume: bool,
    shard: Option<Shard>,
    cancel: Option<&AtomicBool>,
    events: &(dyn Fn(CampaignEvent) + Sync),
) -> Result<Vec<RunRow>, CampaignError> {
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    std::fs::create_dir_all(out)
        .map_err(|e| CampaignError::Io(format!("{}: {e}", out.display())))?;
    let path = out.join(shard.map_or_else(|| "runs.csv".to_string(), |s| s.file_name()));
    remove_stale_temps(&path);
    let existing = read_rows(&path, campaign)?;
    if !existing.is_empty() && !resume {
        return Err(CampaignError::BadInput(format!(
            "{} already holds {} finished runs: pass --resume to continue it, or choose another --out",
            path.display(),
            existing.len()
        )));
    }
    let runs = campaign.runs(shard)?;
    let total = runs.len();
    let todo: Vec<(DesignPoint, usize)> = runs
        .into_iter()
        .filter(|(p, rep)| {
            !existing
                .iter()
                .any(|r| r.index == p.index && r.replicate == *rep)
        })
        .collect();
    let rows = Mutex::new(existing);
    let failure: Mutex<Option<CampaignError>> = Mutex::new(None);
    let failed_runs: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let keep_going = || !cancelled() && failure.lock().unwrap_or_else(|p| p.into_inner()).is_none();
    let work = |(point, replicate): (DesignPoint, usize), pool: &rayon::ThreadPool| {
        let run = RunId {
            point: point.index,
            replicate,
        };
        events(CampaignEvent::Started(run));
        let outcome = campaign.preset_for(&point, replicate).and_then(|preset| {
            let result = pool
                .install(|| run_and_measure(&preset, None, threads_per_job, cancel, &mut |_| {}))
                .map_err(|source| CampaignError::Run {
                    index: point.index,
                    replicate,
                    source,
                })?;
            Ok(RunRow {
                index: point.index,
                replicate,
                factors: campaign
                    .design
                    .factors
                    .iter()
                    .zip(&point.values)
                    .map(|(f, v)| (f.name.clone(), *v))
                    .collect(),
                seed: preset.preset.numerics.seed,
                heap: result.summary(),
            })
        });
        match outcome {
            Ok(row) => {
                let mut all = rows.lock().unwrap_or_else(|p| p.into_inner());
                all.push(row.clone());
                if let Err(e) = write_rows(&path, campaign, &all) {
                    *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    return Next::Stop;
                }
                drop(all);
                events(CampaignEvent::Finished(row));
                Next::Continue
            }
            // A lift stopped on request is neither a result nor a failure.
            Err(CampaignError::Run {
                source: RunFailure::Run(RunError::Cancelled),
                ..
            }) => Next::Stop,
            // A run that fails (a blow-up, a heap that never comes to rest) is reported and the others
            // go on: a long campaign is not lost to one bad run.
            Err(e @ CampaignError::Run { .. }) => {
                let message = e.to_string();
                failed_runs
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(message.clone());
                events(CampaignEvent::Failed { run, message });
                Next::Continue
            }
            Err(e) => {
                *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                Next::Stop
            }
        }
    };
    run_queue(todo, jobs, threads_per_job, &keep_going, &work)
        .map_err(|e| CampaignError::Io(e.to_string()))?;
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let all = rows.into_inner().unwrap_or_else(|p| p.into_inner());
    if cancelled() {
        return Err(CampaignError::Stopped {
            finished: all.len(),
            total,
        });
    }
    let failed_runs = failed_runs.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(first) = failed_runs.first() {
        return Err(CampaignError::Incomplete {
            failed: failed_runs.len(),
            first: first.clone(),
        });
    }
    let mut all = all;
    all.sort_by_key(|r| (r.index, r.replicate));
    Ok(all)
}

/// Removes temporary files a killed campaign left beside `path` (the rename never happened, so the results
/// file itself is intact).
fn remove_stale_temps(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name().and_then(|n| n.to_str())) else {
        return;
    };
    let prefix = format!(".{name}.tmp-");
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name()
                .to_str()
                .is_some_and(|n| n.starts_with(&prefix))
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Combines every `runs.shard-*-of-N.csv` in `out` into `runs.csv` (duplicates refused).
pub fn merge_shards(campaign: &Campaign, out: &Path) -> Result<Vec<RunRow>, CampaignError> {
    let mut all: Vec<RunRow> = Vec::new();
    let entries =
        std::fs::read_dir(out).map_err(|e| CampaignError::Io(format!("{}: {e}", out.display())))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("runs.shard-") && n.ends_with(".csv"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(CampaignError::BadInput(format!(
            "{}: no runs.shard-K-of-N.csv files to merge",
            out.display()
        )));
    }
    for f in &files {
        for r in read_rows(f, campaign)? {
            if all
                .iter()
                .any(|a| a.index == r.index && a.replicate == r.replicate)
            {
                return Err(CampaignError::BadInput(format!(
                    "{}: run {} replicate {} appears in two shards",
                    f.display(),
                    r.index,
                    r.replicate
                )));
            }
            all.push(r);
        }
    }
    write_rows(&out.join("runs.csv"), campaign, &all)?;
    all.sort_by_key(|r| (r.index, r.replicate));
    Ok(all)
}
