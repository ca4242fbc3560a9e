//! `repose calibrate`: the sequential calibration of one preset key against a measured angle.

use std::path::PathBuf;

use clap::Args;

use super::{BadInput, print_json, thread_count};
use repose::doe::sequential::Settings;
use repose::experiment::calibration::{
    CalibrationError, CalibrationEvent, PresetLift, Report, RunOptions, run_calibration,
};
use repose::experiment::preset::Preset;

/// Flags of `repose calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The preset every other parameter comes from.
    #[arg(long)]
    preset: PathBuf,
    /// Override a preset key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// The free parameter and its range, KEY=LOW:HIGH (e.g. interactions.coal_coal.rolling_friction=0.005:0.1).
    #[arg(long, value_name = "KEY=LOW:HIGH")]
    factor: String,
    /// The factor's column name in runs.csv (default: the key).
    #[arg(long)]
    name: Option<String>,
    /// The measured angle of repose (mean of the real tests), degrees.
    #[arg(long)]
    target: f64,
    /// SD of the real tests, degrees (0: an exactly known target).
    #[arg(long, default_value_t = 0.0)]
    target_sd: f64,
    /// Number of real tests.
    #[arg(long, default_value_t = 1)]
    target_n: usize,
    /// Stop when the 95 % interval of the factor is within ± this.
    #[arg(long)]
    tolerance: f64,
    /// The lift budget.
    #[arg(long, default_value_t = 40)]
    max_lifts: usize,
    /// Values the factor may take across its range, ends included.
    #[arg(long, default_value_t = 9)]
    levels: usize,
    /// Lifts at the same time (one round places this many).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Worker threads in all, shared by the jobs (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder for runs.csv and calibration.json.
    #[arg(long)]
    out: PathBuf,
    /// Continue the calibration in --out.
    #[arg(long)]
    resume: bool,
    /// Heaps to run at the solution afterwards, with the relative error and the noise budget.
    #[arg(long, default_value_t = 0)]
    validate: usize,
    /// Print calibration.json on stdout.
    #[arg(long)]
    json: bool,
}

fn bad(e: CalibrationError) -> anyhow::Error {
    match e {
        CalibrationError::BadInput(m) => BadInput(m).into(),
        other => other.into(),
    }
}

/// Parses KEY=LOW:HIGH.
fn parse_factor(s: &str) -> Result<(String, f64, f64), BadInput> {
    let bad = || {
        BadInput(format!(
            "--factor {s}: expected KEY=LOW:HIGH, e.g. interactions.coal_coal.rolling_friction=0.005:0.1"
        ))
    };
    let (key, range) = s.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    Ok((key.trim().to_string(), lo, hi))
}

/// Runs the subcommand.
pub fn run(a: CalibrateArgs) -> anyhow::Result<i32> {
    if a.jobs == 0 || a.jobs > 64 {
        return Err(BadInput(format!("--jobs = {} (allowed: 1..=64)", a.jobs)).into());
    }
    if a.validate > 1000 {
        return Err(BadInput(format!("--validate = {} (allowed: 0..=1000)", a.validate)).into());
    }
    let (key, low, high) = parse_factor(&a.factor)?;
    let settings = Settings {
        factor: a.name.clone().unwrap_or_else(|| key.clone()),
        low,
        high,
        levels: a.levels,
        target_deg: a.target,
        target_sd_deg: a.target_sd,
        target_tests: a.target_n,
        tolerance: a.tolerance,
        max_lifts: a.max_lifts,
        batch: a.jobs,
    };
    settings.check().map_err(|e| BadInput(e.to_string()))?;
    let base = Preset::load(&a.preset, &a.sets).map_err(|e| BadInput(e.to_string()))?;
    let sim = PresetLift::new(base, &key, low, high).map_err(bad)?;
    let threads = thread_count(a.threads)?;
    let options = RunOptions {
        jobs: a.jobs,
        threads_per_job: (threads / a.jobs).max(1),
        resume: a.resume,
        validate: a.validate,
        key: Some(key),
        cancel: None,
    };
    let factor = settings.factor.clone();
    let report = run_calibration(&settings, &sim, &a.out, &options, &|e| match e {
        CalibrationEvent::Started { run, lift } => {
            eprintln!(
                "lift {run}: {factor} = {} replicate {}",
                lift.x, lift.replicate
            )
        }
        CalibrationEvent::Finished(r) => {
            eprintln!("lift {}: {:.2}°", r.run, r.heap.summary.angle_deg)
        }
        CalibrationEvent::Round(f) => eprintln!(
            "after {} lifts ({}): {factor} = {} ± {}",
            f.lifts,
            f.terms,
            f.solution
                .map_or("not reached".into(), |x| format!("{x:.4}")),
            f.half_width.map_or("open".into(), |h| format!("{h:.4}"))
        ),
        CalibrationEvent::Validated(r) => {
            eprintln!(
                "validation heap {}: {:.2}°",
                r.replicate, r.heap.summary.angle_deg
            )
        }
    })
    .map_err(bad)?;
    if a.json {
        print_json(&report)?;
    } else {
        print_report(&report);
    }
    Ok(0)
}

fn print_report(r: &Report) {
    let s = &r.settings;
    if let Some(words) = &r.stop_words {
        println!("{words}");
    }
    match (r.solution(), &r.interval) {
        (Some(x), Some(i)) => println!(
            "{} = {x:.4}, 95 % interval {} … {} (Fieller; the real tests' scatter counted), {} lifts",
            s.factor,
            fmt_end(i.low),
            fmt_end(i.high),
            r.lifts
        ),
        _ => println!("{}: the target is not reached, {} lifts", s.factor, r.lifts),
    }
    if let Some(f) = r.rounds.last() {
        println!(
            "fit: {} with slope {:.1}°/unit, residual SD {:.2}°, the target's share of the variance {}",
            f.terms,
            f.slope_deg_per_unit,
            f.sigma_deg,
            f.target_share
                .map_or("-".into(), |v| format!("{:.0} %", 100.0 * v))
        );
    }
    match r.lifts_for_tolerance {
        Some(n) => println!("±{} would take about {n} lifts in all", s.tolerance),
        None => println!("±{} cannot be reached by lifts alone", s.tolerance),
    }
    if let Some(v) = &r.validation {
        println!(
            "validation at {:.4}: {:.2}° over {} heaps, relative error {:.2} %",
            v.x,
            v.mean_deg,
            v.angles_deg.len(),
            100.0 * v.relative_error
        );
    }
}

fn fmt_end(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "open".into()
    }
}
