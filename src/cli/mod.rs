//! The headless command line: one module per subcommand, each a thin shell over the library.

mod analyze;
mod bench;
mod calibrate;
mod doe;
mod export;
mod friction;
pub mod gui;
mod impact;
mod measure;
mod run;
mod slurm;
mod tilt;
mod validate;
mod verify;

use clap::{Parser, Subcommand};

/// Exit code for bad input (docs/interfaces.md).
pub const EXIT_BAD_INPUT: i32 = 2;

/// An error that is the user's input, not a failure: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Repose: DEM calibration workbench (angle of repose, Hertz–Mindlin + rolling friction, clumps).
#[derive(Debug, Parser)]
#[command(name = "repose", version, about, long_about = None)]
pub struct Cli {
    /// The headless subcommand; without one the desktop app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Headless subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// One two-body impact, for verification against closed forms.
    Impact(impact::ImpactArgs),
    /// The built-in physics verification suite.
    Verify(verify::VerifyArgs),
    /// Engine throughput on a settled bed of spheres (the LIGGGHTS benchmark bed).
    Bench(bench::BenchArgs),
    /// One bottomless-cylinder lift, imaged and measured.
    Run(run::RunArgs),
    /// The angle of repose of a heap in a photo or silhouette image.
    Measure(measure::MeasureArgs),
    /// Range analysis, regression and inverse solve of a finished design.
    Analyze(analyze::AnalyzeArgs),
    /// Static friction from inclined-plate slide angles, mu = tan(mean angle).
    Friction(friction::FrictionArgs),
    /// The inclined-plate test simulated in DEM.
    Tilt(tilt::TiltArgs),
    /// Runs every run of a design (and replicates), then analyses it.
    Doe(doe::DoeArgs),
    /// Replicate runs at given parameters against measured angles.
    Validate(validate::ValidateArgs),
    /// Sequential calibration of one parameter to a measured angle, to a tolerance.
    Calibrate(calibrate::CalibrateArgs),
    /// A design's campaign as a Slurm job array (one shard per task) and a merge job.
    Slurm(slurm::SlurmArgs),
    /// A preset's lift for another code (`repose export liggghts`).
    Export(export::ExportArgs),
    /// The desktop app (the default without a subcommand).
    Gui(gui::GuiArgs),
}

/// The `--threads` value: at least 1, all cores when not given.
pub fn thread_count(threads: Option<usize>) -> Result<usize, BadInput> {
    match threads {
        Some(0) => Err(BadInput(
            "--threads = 0 is out of range (allowed: >= 1)".into(),
        )),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)),
    }
}

/// Runs `f` on a rayon pool of `threads` workers (all cores when `None`).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> anyhow::Result<(T, usize)> {
    let n = thread_count(threads)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build()?;
    Ok((pool.install(f), n))
}

/// Prints `value` as the single JSON document on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Dispatches a parsed command line.
pub fn run(command: Command) -> anyhow::Result<i32> {
    match command {
        Command::Impact(args) => impact::run(args),
        Command::Verify(args) => verify::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Run(args) => run::run(args),
        Command::Measure(args) => measure::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Friction(args) => friction::run(args),
        Command::Tilt(args) => tilt::run(args),
        Command::Doe(args) => doe::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Slurm(args) => slurm::run(args),
        Command::Export(args) => export::run(args),
        Command::Gui(args) => gui::run(args),
    }
}
