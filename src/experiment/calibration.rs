//! `repose calibrate` and the app's Calibrate view: the sequential calibration of one factor against a
//! measured angle (`doe::sequential` decides; this runs the lifts, keeps them and reports).
//!
//! Rounds of `batch` lifts run side by side; a round's lifts are chosen from every lift of the rounds
//! before it, so the choices are a pure function of `runs.csv`. Every finished lift is added to
//! `DIR/runs.csv` at once (written under a temporary name and renamed); `DIR/calibration.json` is rewritten
//! after every round and at the end. Resuming replays the decisions from the file, runs the lifts of the
//! first round that is not complete and goes on, so a killed and resumed calibration writes the same file
//! as one that ran through. `--validate N` then runs N heaps at the solution (seeds of replicates 1..=N,
//! as `repose validate`), kept in `DIR/validation.csv` the same way.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::campaign::run_seed;
use super::formats::results_table::{LIFT_COLUMNS, lift_cells, read_table, write_table};
use super::run::{HeapOutcome, run_and_measure};
use super::workers::{Next, run_queue};
use crate::doe::DoeError;
use crate::doe::noise::{HeapSample, NoiseBudget, noise_budget};
use crate::doe::sequential::{
    Decision, Observation, PlannedLift, RoundFit, Settings, StopReason, decide, fit,
    lifts_for_tolerance,
};
use crate::doe::solve::Interval;
use crate::experiment::preset::LoadedPreset;
use crate::experiment::preset::fields::{Field, Kind};
use crate::fsutil::atomic_write;

/// Errors of a calibration.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// Settings, preset or results files that cannot be used (names the field and what is allowed).
    #[error("{0}")]
    BadInput(String),
    /// Reading or writing the results.
    #[error("{0}")]
    Io(String),
    /// A lift failed; the finished ones are in runs.csv and resuming retries the failed one.
    #[error(
        "lift {run} ({factor} = {x}): {message}; the finished lifts are kept, resume retries it"
    )]
    Lift {
        /// Lift number.
        run: usize,
        /// The factor's name.
        factor: String,
        /// Its value.
        x: f64,
        /// Why.
        message: String,
    },
}

impl From<DoeError> for CalibrationError {
    fn from(e: DoeError) -> Self {
        Self::BadInput(e.to_string())
    }
}

/// What makes a heap at a factor value and a seed: the DEM lift of a preset, or a stand-in in tests.
pub trait HeapSimulator: Sync {
    /// The heap at factor value `x` with `seed`; `cancel` stops it (an `Err` then).
    /// Runs inside a rayon pool of `threads` threads.
    fn heap(
        &self,
        x: f64,
        seed: u64,
        threads: usize,
        cancel: Option<&AtomicBool>,
    ) -> Result<HeapOutcome, String>;
    /// The seed replicate seeds are drawn from.
    fn base_seed(&self) -> u64;
}

/// The lift of a preset with one numeric key as the factor.
pub struct PresetLift {
    preset: LoadedPreset,
    field: &'static Field,
}

impl PresetLift {
    /// The lift of `preset` with `key` free over [low, high]; refuses a key that is not a real-valued
    /// preset field and a range whose ends the preset does not allow.
    pub fn new(
        preset: LoadedPreset,
        key: &str,
        low: f64,
        high: f64,
    ) -> Result<Self, CalibrationError> {
        let field = Field::named(key).filter(|f| f.kind == Kind::Real).ok_or_else(|| {
            CalibrationError::BadInput(format!(
                "factor key {key}: not a real-valued preset key (see docs/interfaces.md for the keys)"
            ))
        })?;
        let s = Self { preset, field };
        for x in [low, high] {
            let p = s.at(x);
            if !field.is_allowed(&p.preset) {
                return Err(CalibrationError::BadInput(format!(
                    "factor {key} = {x}: out of range (allowed: {})",
                    field.allowed
                )));
            }
            p.preset
                .validate(&p.file)
                .map_err(|e| CalibrationError::BadInput(e.to_string()))?;
        }
        Ok(s)
    }

    fn at(&self, x: f64) -> LoadedPreset {
        let mut p = self.preset.clone();
        self.field.set(&mut p.preset, x);
        p
    }
}

impl HeapSimulator for PresetLift {
    fn heap(
        &self,
        x: f64,
        seed: u64,
        threads: usize,
        cancel: Option<&AtomicBool>,
    ) -> Result<HeapOutcome, String> {
        let mut p = self.at(x);
        p.preset.numerics.seed = seed;
        run_and_measure(&p, None, threads, cancel, &mut |_| {})
            .map(|r| r.outcome())
            .map_err(|e| e.to_string())
    }

    fn base_seed(&self) -> u64 {
        self.preset.preset.numerics.seed
    }
}

/// One finished lift (a row of runs.csv or validation.csv).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LiftRow {
    /// Lift number, from 1 in the order the lifts were chosen.
    pub run: usize,
    /// Replicate at its factor value: its seed is replicate `replicate`'s.
    pub replicate: usize,
    /// The round that chose it (0 for a validation heap).
    pub round: usize,
    /// The factor's value.
    pub x: f64,
    /// The seed.
    pub seed: u64,
    /// The heap.
    #[serde(skip)]
    pub heap: HeapOutcome,
}

/// The columns of a calibration's lifts file: the lift's labels, the factor, the lift columns every
/// results table has, and the flank count the noise budget weighs.
fn header(factor: &str) -> Vec<String> {
    let mut h: Vec<String> = ["run", "replicate", "round", factor]
        .map(String::from)
        .to_vec();
    h.extend(LIFT_COLUMNS.map(String::from));
    h.push("flank_count".into());
    h
}

/// Reads a lifts file (missing: no rows); its columns must be this factor's.
pub fn read_lifts(path: &Path, factor: &str) -> Result<Vec<LiftRow>, CalibrationError> {
    let what = format!("a calibration of {factor}");
    let rows = read_table(path, &header(factor), &what, |c| {
        let (summary, seed) = c.lift(4)?;
        Ok(LiftRow {
            run: c.whole(0)? as usize,
            replicate: c.whole(1)? as usize,
            round: c.whole(2)? as usize,
            x: c.number(3)?,
            seed,
            heap: HeapOutcome {
                summary,
                flank_count: c.whole(4 + LIFT_COLUMNS.len())? as usize,
            },
        })
    });
    let mut rows = rows.map_err(|e| CalibrationError::Io(e.to_string()))?;
    rows.sort_by_key(|r| r.run);
    Ok(rows)
}

fn write_lifts(path: &Path, factor: &str, rows: &[LiftRow]) -> Result<(), CalibrationError> {
    let mut sorted = rows.to_vec();
    sorted.sort_by_key(|r| r.run);
    let cells = sorted.iter().map(|r| {
        let mut rec = vec![
            r.run.to_string(),
            r.replicate.to_string(),
            r.round.to_string(),
            r.x.to_string(),
        ];
        rec.extend(lift_cells(&r.heap.summary, r.seed));
        rec.push(r.heap.flank_count.to_string());
        rec
    });
    write_table(path, &header(factor), cells).map_err(|e| CalibrationError::Io(e.to_string()))
}

/// The validation heaps at the solution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// The factor's value they ran at.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub x: f64,
    /// Their angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Mean, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub mean_deg: f64,
    /// |mean − target| / target (as `repose validate`).
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub relative_error: f64,
    /// The noise budget for a half-width of tolerance × |dθ/dx| (the heaps that pin the angle to the
    /// calibration's tolerance).
    pub noise: Option<NoiseBudget>,
}

/// `DIR/calibration.json`: what was asked, every round's fit, where it stands and why it stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The settings.
    pub settings: Settings,
    /// The preset key of the factor, when the heaps are the DEM lift's.
    pub key: Option<String>,
    /// The seed the replicate seeds come from.
    pub base_seed: u64,
    /// "running", "stopped" (a stop reason is given).
    pub status: String,
    /// Why it stopped.
    pub stop: Option<StopReason>,
    /// The reason in words.
    pub stop_words: Option<String>,
    /// The fit after each round (the convergence history).
    pub rounds: Vec<RoundFit>,
    /// The latest fit's interval.
    pub interval: Option<Interval>,
    /// Total lifts that would reach the tolerance at the design's proportions (None: not by lifts).
    pub lifts_for_tolerance: Option<usize>,
    /// Lifts run.
    pub lifts: usize,
    /// The validation heaps.
    pub validation: Option<Validation>,
}

impl Report {
    /// The latest solution.
    pub fn solution(&self) -> Option<f64> {
        self.rounds.last().and_then(|r| r.solution)
    }
}

/// Progress of a calibration.
#[derive(Clone, Debug)]
pub enum CalibrationEvent {
    /// A lift started.
    Started {
        /// Lift number.
        run: usize,
        /// What.
        lift: PlannedLift,
    },
    /// A lift finished (already in runs.csv).
    Finished(LiftRow),
    /// A round's fit (after the first round).
    Round(RoundFit),
    /// A validation heap finished.
    Validated(LiftRow),
}

/// How a calibration runs.
pub struct RunOptions<'a> {
    /// Lifts at the same time.
    pub jobs: usize,
    /// Worker threads of each lift.
    pub threads_per_job: usize,
    /// Continue the calibration in `out`.
    pub resume: bool,
    /// Validation heaps at the solution.
    pub validate: usize,
    /// The preset key of the factor (recorded).
    pub key: Option<String>,
    /// Stops the running lifts and starts no more.
    pub cancel: Option<&'a AtomicBool>,
}

fn observations(rows: &[LiftRow]) -> Vec<Observation> {
    rows.iter()
        .map(|r| Observation {
            x: r.x,
            angle_deg: r.heap.summary.angle_deg,
        })
        .collect()
}

/// Runs lifts `todo` (run number, lift, round) side by side, adding each finished one to `rows` and the
/// file at once. Returns whether every one finished.
#[allow(clippy::too_many_arguments)] // the lifts, their file, and the run's choices
fn run_lifts(
    todo: Vec<(usize, PlannedLift, usize)>,
    rows: &mut Vec<LiftRow>,
    path: &Path,
    s: &Settings,
    sim: &dyn HeapSimulator,
    o: &RunOptions<'_>,
    events: &(dyn Fn(CalibrationEvent) + Sync),
    validation: bool,
) -> Result<bool, CalibrationError> {
    let cancelled = || o.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let shared = Mutex::new(std::mem::take(rows));
    let failure: Mutex<Option<CalibrationError>> = Mutex::new(None);
    let keep_going = || !cancelled() && failure.lock().unwrap_or_else(|p| p.into_inner()).is_none();
    let work = |(run, lift, round): (usize, PlannedLift, usize), pool: &rayon::ThreadPool| {
        events(CalibrationEvent::Started { run, lift });
        let seed = run_seed(sim.base_seed(), 0, lift.replicate);
        let threads = o.threads_per_job;
        match pool.install(|| sim.heap(lift.x, seed, threads, o.cancel)) {
            Ok(heap) => {
                let row = LiftRow {
                    run,
                    replicate: lift.replicate,
                    round,
                    x: lift.x,
                    seed,
                    heap,
                };
                let mut all = shared.lock().unwrap_or_else(|p| p.into_inner());
                all.push(row.clone());
                if let Err(e) = write_lifts(path, &s.factor, &all) {
                    *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    return Next::Stop;
                }
                drop(all);
                events(if validation {
                    CalibrationEvent::Validated(row)
                } else {
                    CalibrationEvent::Finished(row)
                });
                Next::Continue
            }
            Err(_) if cancelled() => Next::Stop,
            Err(message) => {
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(CalibrationError::Lift {
                        run,
                        factor: s.factor.clone(),
                        x: lift.x,
                        message,
                    });
                Next::Stop
            }
        }
    };
    run_queue(todo, o.jobs, o.threads_per_job, &keep_going, &work)
        .map_err(|e| CalibrationError::Io(e.to_string()))?;
    *rows = shared.into_inner().unwrap_or_else(|p| p.into_inner());
    rows.sort_by_key(|r| r.run);
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    Ok(!cancelled())
}

/// Reads `out/calibration.json`.
pub fn read_report(out: &Path) -> Result<Report, CalibrationError> {
    let path = out.join("calibration.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CalibrationError::Io(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| CalibrationError::Io(format!("{}: not a calibration: {e}", path.display())))
}

fn write_report(out: &Path, report: &Report) -> Result<(), CalibrationError> {
    let path = out.join("calibration.json");
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| CalibrationError::Io(format!("{}: {e}", path.display())))?;
    atomic_write(&path, text.as_bytes())
        .map_err(|e| CalibrationError::Io(format!("{}: {e}", path.display())))
}

/// Refuses to resume a calibration made with other settings (a larger lift budget is allowed).
fn check_resumable(out: &Path, s: &Settings, base_seed: u64) -> Result<(), CalibrationError> {
    if !out.join("calibration.json").exists() {
        return Ok(());
    }
    let old = read_report(out)?;
    let mut same = old.settings.clone();
    same.max_lifts = s.max_lifts;
    if same != *s || old.base_seed != base_seed {
        return Err(CalibrationError::BadInput(format!(
            "{} was made with other settings or another seed ({:?}, seed {}); resume with the same ones (only the lift budget may change) or choose another output folder",
            out.join("calibration.json").display(),
            old.settings,
            old.base_seed
        )));
    }
    Ok(())
}

/// Runs (or resumes) the calibration of `s` with heaps from `sim` into `out`, and returns the report
/// (also in `out/calibration.json`). A stop on request returns the report with [`StopReason::Stopped`].
pub fn run_calibration(
    s: &Settings,
    sim: &dyn HeapSimulator,
    out: &Path,
    o: &RunOptions<'_>,
    events: &(dyn Fn(CalibrationEvent) + Sync),
) -> Result<Report, CalibrationError> {
    s.check()?;
    std::fs::create_dir_all(out)
        .map_err(|e| CalibrationError::Io(format!("{}: {e}", out.display())))?;
    let runs_path = out.join("runs.csv");
    let mut rows = read_lifts(&runs_path, &s.factor)?;
    if !rows.is_empty() && !o.resume {
        return Err(CalibrationError::BadInput(format!(
            "{} already holds {} lifts: pass --resume to continue it, or choose another output folder",
            runs_path.display(),
            rows.len()
        )));
    }
    if o.resume {
        check_resumable(out, s, sim.base_seed())?;
    }
    let mut report = Report {
        settings: s.clone(),
        key: o.key.clone(),
        base_seed: sim.base_seed(),
        status: "running".into(),
        stop: None,
        stop_words: None,
        rounds: Vec::new(),
        interval: None,
        lifts_for_tolerance: None,
        lifts: rows.len(),
        validation: None,
    };
    let mut round = 1;
    let stop = loop {
        let prior: Vec<LiftRow> = rows.iter().filter(|r| r.round < round).cloned().collect();
        let (fitted, decision) = decide(s, &observations(&prior))?;
        if let Some(f) = &fitted {
            report.rounds.push(f.summary.clone());
            report.interval = f.interval.clone();
            events(CalibrationEvent::Round(f.summary.clone()));
        }
        let plan = match decision {
            Decision::Stop(reason) => {
                if let Some(f) = &fitted {
                    report.lifts_for_tolerance = lifts_for_tolerance(s, f)?;
                }
                break reason;
            }
            Decision::Run(plan) => plan,
        };
        let first = prior.len() + 1;
        let planned = first..first + plan.len();
        let mut todo = Vec::new();
        for (i, lift) in plan.into_iter().enumerate() {
            let run = first + i;
            match rows.iter().find(|r| r.run == run) {
                Some(r) if r.x == lift.x && r.replicate == lift.replicate && r.round == round => {}
                Some(r) => {
                    return Err(CalibrationError::BadInput(format!(
                        "{}: lift {run} is {} = {} replicate {} round {}, but these settings choose {} replicate {} in round {round}: it was made with other settings",
                        runs_path.display(),
                        s.factor,
                        r.x,
                        r.replicate,
                        r.round,
                        lift.x,
                        lift.replicate
                    )));
                }
                None => todo.push((run, lift, round)),
            }
        }
        if let Some(extra) = rows
            .iter()
            .find(|r| r.round == round && !planned.contains(&r.run))
        {
            return Err(CalibrationError::BadInput(format!(
                "{}: lift {} does not belong to round {round} of these settings",
                runs_path.display(),
                extra.run
            )));
        }
        if !todo.is_empty() {
            write_report(out, &report)?;
            let finished = run_lifts(todo, &mut rows, &runs_path, s, sim, o, events, false)?;
            report.lifts = rows.len();
            if !finished {
                break StopReason::Stopped;
            }
        }
        round += 1;
    };
    report.lifts = rows.len();
    report.status = "stopped".into();
    report.stop_words = Some(stop.words(s));
    let validate =
        o.validate > 0 && !matches!(stop, StopReason::Stopped | StopReason::OutOfRange { .. });
    report.stop = Some(stop);
    if validate && let Some(x) = report.solution() {
        report.validation = validate_at(s, sim, out, o, events, x, &rows)?;
        if report.validation.is_none() {
            report.stop = Some(StopReason::Stopped);
            report.stop_words = Some(StopReason::Stopped.words(s));
        }
    }
    write_report(out, &report)?;
    Ok(report)
}

/// Runs the validation heaps at `x` (resumable in `out/validation.csv`); None when stopped.
fn validate_at(
    s: &Settings,
    sim: &dyn HeapSimulator,
    out: &Path,
    o: &RunOptions<'_>,
    events: &(dyn Fn(CalibrationEvent) + Sync),
    x: f64,
    rows: &[LiftRow],
) -> Result<Option<Validation>, CalibrationError> {
    let path: PathBuf = out.join("validation.csv");
    let mut done = read_lifts(&path, &s.factor)?;
    // Heaps of an earlier solution are not this one's.
    done.retain(|r| r.x == x);
    let todo: Vec<(usize, PlannedLift, usize)> = (1..=o.validate)
        .filter(|k| !done.iter().any(|r| r.replicate == *k))
        .map(|k| {
            (
                k,
                PlannedLift {
                    level: 0,
                    x,
                    replicate: k,
                },
                0,
            )
        })
        .collect();
    if !run_lifts(todo, &mut done, &path, s, sim, o, events, true)? {
        return Ok(None);
    }
    let angles: Vec<f64> = done.iter().map(|r| r.heap.summary.angle_deg).collect();
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    let f = fit(s, &observations(rows))?;
    let half_width = s.tolerance * f.summary.slope_deg_per_unit.abs();
    let samples: Vec<HeapSample> = done.iter().map(|r| r.heap.sample()).collect();
    Ok(Some(Validation {
        x,
        mean_deg: mean,
        relative_error: (mean - s.target_deg).abs() / s.target_deg,
        angles_deg: angles,
        noise: noise_budget(&samples, half_width).ok(),
    }))
}
