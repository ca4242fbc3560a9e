//! `repose validate`: replicate runs at given parameters against measured angles.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::run::{progress_bar, show};
use super::{BadInput, print_json, with_threads};
use repose::doe::friction::{Spread, spread};
use repose::experiment::campaign::run_seed;
use repose::experiment::preset::Preset;
use repose::experiment::run::run_and_measure;

/// Flags of `repose validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The preset with the calibrated parameters.
    #[arg(long)]
    preset: PathBuf,
    /// Override a preset key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Number of simulated replicates.
    #[arg(long, default_value_t = 3)]
    replicates: usize,
    /// Measured angles of the real test, degrees, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    measured: Vec<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Side {
    angles_deg: Vec<f64>,
    mean: f64,
    /// Population SD (as the paper reports).
    std: f64,
    std_sample: f64,
}

#[derive(Serialize)]
struct ValidateResult {
    simulated: Side,
    measured: Side,
    relative_error: f64,
    seeds: Vec<u64>,
}

fn side(angles: Vec<f64>, s: Spread) -> Side {
    Side {
        angles_deg: angles,
        mean: s.mean,
        std: s.std_population,
        std_sample: s.std,
    }
}

/// Runs the subcommand.
pub fn run(a: ValidateArgs) -> anyhow::Result<i32> {
    if a.replicates == 0 || a.replicates > 1000 {
        return Err(BadInput(format!(
            "--replicates = {} is out of range (allowed: 1..=1000)",
            a.replicates
        ))
        .into());
    }
    let measured = spread(&a.measured).map_err(|e| BadInput(format!("--measured: {e}")))?;
    if let Some(m) = a.measured.iter().find(|m| !(**m > 0.0 && **m < 90.0)) {
        return Err(BadInput(format!(
            "--measured: {m} is out of range (allowed: 0 < angle < 90)"
        ))
        .into());
    }
    let base = Preset::load(&a.preset, &a.sets).map_err(|e| BadInput(e.to_string()))?;
    let bar = progress_bar();
    let mut angles = Vec::new();
    let mut seeds = Vec::new();
    for k in 1..=a.replicates {
        let mut preset = base.clone();
        preset.preset.numerics.seed = run_seed(base.preset.numerics.seed, 0, k);
        seeds.push(preset.preset.numerics.seed);
        let (r, _) = with_threads(a.threads, || {
            run_and_measure(&preset, None, 0, None, &mut |p| show(&bar, p))
        })?;
        let r = r?;
        eprintln!("replicate {k}: {:.2}°", r.angle_deg);
        angles.push(r.angle_deg);
    }
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let sim = spread(&angles)?;
    let result = ValidateResult {
        relative_error: (sim.mean - measured.mean).abs() / measured.mean,
        simulated: side(angles, sim),
        measured: side(a.measured.clone(), measured),
        seeds,
    };
    if a.json {
        print_json(&result)?;
    } else {
        println!(
            "simulated {:.2} ± {:.2}° {:?}",
            result.simulated.mean, result.simulated.std, result.simulated.angles_deg
        );
        println!(
            "measured  {:.2} ± {:.2}° {:?}",
            result.measured.mean, result.measured.std, result.measured.angles_deg
        );
        println!(
            "relative error {:.2} % (SDs are population SDs, as the paper gives them)",
            100.0 * result.relative_error
        );
    }
    Ok(0)
}
