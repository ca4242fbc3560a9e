//! `repose run`: one bottomless-cylinder lift, imaged and measured.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::{BadInput, print_json, with_threads};
use repose::experiment::formats::column::read_preset_column;
use repose::experiment::lift::{LiftOptions, Progress, RunError};
use repose::experiment::preset::Preset;
use repose::experiment::run::{RunFailure, run_and_measure_with};

/// Flags of `repose run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The preset (TOML).
    #[arg(long)]
    preset: PathBuf,
    /// Override a preset key, `KEY=VALUE` with a dotted key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Seed (overrides numerics.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder for result.json, overlays and the recording.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Start the lift from this filled column instead of the factory's fill: a LIGGGHTS dump with
    /// `id x y z radius` of the preset's clumps (an exported deck's `post/filled.dump`, or the
    /// `column.dump` a run with `--out` writes when its lift starts).
    #[arg(long)]
    column: Option<PathBuf>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// A progress bar on stderr when it is a terminal, otherwise nothing.
pub fn progress_bar() -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(1000);
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {msg} (ETA {eta})",
        ) {
            bar.set_style(style);
        }
        bar
    })
}

/// Shows one lift progress report on the bar.
pub fn show(bar: &Option<ProgressBar>, p: &Progress) {
    if let Some(bar) = bar {
        bar.set_position((p.fraction * 1000.0) as u64);
        bar.set_message(format!(
            "{} t = {:.2} s, {} clumps ({} off the plate), rim {:.3} m",
            p.phase.name(),
            p.sim_time_s,
            p.clumps,
            p.removed,
            p.rim_z_m
        ));
    }
}

/// Runs the subcommand.
pub fn run(a: RunArgs) -> anyhow::Result<i32> {
    let mut sets = a.sets.clone();
    if let Some(seed) = a.seed {
        sets.push(format!("numerics.seed={seed}"));
    }
    let preset = Preset::load(&a.preset, &sets).map_err(|e| BadInput(e.to_string()))?;
    let column = match &a.column {
        Some(path) => Some(read_preset_column(&preset, path).map_err(|e| BadInput(e.to_string()))?),
        None => None,
    };
    let bar = progress_bar();
    let out = a.out.clone();
    let (result, threads) = with_threads(a.threads, || {
        let options = LiftOptions {
            column,
            ..LiftOptions::default()
        };
        run_and_measure_with(
            &preset,
            out.as_deref(),
            a.threads.unwrap_or(0),
            options,
            &mut |p| show(&bar, p),
        )
    })?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let mut result = result.map_err(|e| match e {
        RunFailure::Run(RunError::Failed(m)) if m.contains("template") => {
            anyhow::Error::new(BadInput(m))
        }
        other => other.into(),
    })?;
    result.threads = threads;
    if a.json {
        print_json(&result)?;
    } else {
        for f in &result.flanks {
            println!(
                "view {} {:<5} slope {:+.4}  angle {:6.2}°  r² {:.3}",
                f.view,
                format!("{:?}", f.side).to_lowercase(),
                f.slope,
                f.angle_deg,
                f.r2
            );
        }
        println!(
            "angle of repose {:.2}° (mean of {} flanks over {} azimuths, flank SD {:.2}°); the paper's +X/+Z views above: {:.2}°",
            result.angle_deg,
            result.azimuth_flanks.len(),
            result.azimuths,
            result.flank_sd_deg,
            result.paper_views_angle_deg
        );
        for s in &result.skipped_views {
            println!("left out: azimuth {:.1}°: {}", s.azimuth_deg, s.reason);
        }
        println!(
            "{} clumps ({} spheres, {} off the plate), {} steps of {:.3e} s = {:.2} s simulated, {:.1} s wall, {} thread(s)",
            result.clumps,
            result.spheres,
            result.removed,
            result.steps,
            result.dt_s,
            result.sim_time_s,
            result.wall_time_s,
            result.threads
        );
        for f in &result.files {
            println!("wrote {}", f.display());
        }
    }
    Ok(0)
}
