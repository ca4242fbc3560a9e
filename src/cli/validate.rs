//! `repose validate`: replicate runs at given parameters against measured angles.

use std::path::PathBuf;

use super::{BadInput, print_json, thread_count};
use clap::Args;
use repose::experiment::preset::Preset;
use repose::experiment::replicates::ReplicateEvent;
use repose::experiment::validation::{
    MAX_REPLICATES, ValidationProblem, ValidationRequest, validate,
};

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
    /// Lifts run at the same time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Worker threads in all, shared by the jobs (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// The wanted 95 % half-width of the simulated mean angle, degrees: the noise budget says how many
    /// replicates reach it (for ±ΔA on a factor, pass ΔA times the slope dθ/dA).
    #[arg(long, default_value_t = 0.5)]
    half_width_deg: f64,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(a: ValidateArgs) -> anyhow::Result<i32> {
    if a.jobs == 0 || a.jobs > 64 {
        return Err(BadInput(format!("--jobs = {} (allowed: 1..=64)", a.jobs)).into());
    }
    let request = ValidationRequest {
        measured_deg: a.measured.clone(),
        replicates: a.replicates,
        half_width_deg: a.half_width_deg,
    };
    request.check().map_err(flag_words)?;
    let base = Preset::load(&a.preset, &a.sets).map_err(|e| BadInput(e.to_string()))?;
    let threads = thread_count(a.threads)?;
    let per_job = (threads / a.jobs).max(1);
    let result = validate(&base, &request, (a.jobs, per_job), None, &|e| {
        if let ReplicateEvent::Finished(r) = e {
            eprintln!(
                "replicate {}: {:.2}° (flank SD {:.2}°)",
                r.replicate, r.heap.summary.angle_deg, r.heap.summary.flank_sd_deg
            );
        }
    })?;
    if a.json {
        print_json(&result)?;
    } else {
        println!(
            "simulated {:.2} ± {:.2}° {:?} (every azimuth; the paper's +X/+Z views: {:.2} ± {:.2}°)",
            result.simulated.mean,
            result.simulated.std,
            result.simulated.angles_deg,
            result.simulated_paper_views.mean,
            result.simulated_paper_views.std
        );
        println!(
            "measured  {:.2} ± {:.2}° {:?}",
            result.measured.mean, result.measured.std, result.measured.angles_deg
        );
        println!(
            "relative error {:.2} % (SDs are population SDs, as the paper gives them)",
            100.0 * result.relative_error
        );
        if let Some(n) = &result.noise {
            println!(
                "noise: between heaps SD {:.2}° (paper views {:.2}°); within a heap SD {:.2}° over {} flanks (paper's four flanks {:.2}°)",
                n.between_heap_sd_deg,
                n.between_heap_sd_paper_views_deg,
                n.within_heap_sd_deg,
                n.flanks_per_heap,
                n.within_heap_sd_paper_views_deg
            );
            println!(
                "replicates for a 95 % half-width of {:.2}° on the mean: {} (paper views only: {})",
                n.half_width_deg, n.replicates_needed, n.replicates_needed_paper_views
            );
        }
    }
    Ok(0)
}

/// A request's problem in the words of this subcommand's flags.
fn flag_words(p: ValidationProblem) -> anyhow::Error {
    BadInput(match p {
        ValidationProblem::NoMeasured => "--measured: at least one angle is needed".into(),
        ValidationProblem::NotANumber(s) => format!("--measured: {s:?} is not a number"),
        ValidationProblem::MeasuredOutOfRange(m) => {
            format!("--measured: {m} is out of range (allowed: 0 < angle < 90)")
        }
        ValidationProblem::Replicates(n) => {
            format!("--replicates = {n} is out of range (allowed: 1..={MAX_REPLICATES})")
        }
        ValidationProblem::HalfWidth(h) => format!("--half-width-deg = {h} (allowed: > 0)"),
    })
    .into()
}
