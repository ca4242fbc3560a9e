//! `repose gui` (and `repose` alone): the desktop app.

use std::path::PathBuf;

use clap::Args;

/// Flags of `repose gui`.
#[derive(Debug, Args, Default)]
pub struct GuiArgs {
    /// Open the app, load the paper preset and a short demo run, save one PNG per main view into DIR, exit.
    #[arg(long, value_name = "DIR")]
    screenshot: Option<PathBuf>,
    /// Simulate the paper preset in the background for this many seconds, print the app's frame rate, exit.
    #[arg(long, value_name = "SECONDS")]
    fps_seconds: Option<f64>,
    /// With --fps-seconds: turn the camera every frame, so every frame redraws the scene.
    #[arg(long)]
    fps_orbit: bool,
    /// Run the paper preset's lift in the Run view as a user would (redrawn on its events), print its
    /// wall time and the frame rate, exit; compare with `repose run --threads 1` (the app's lift thread).
    #[arg(long)]
    time_lift: bool,
    /// With --time-lift or --fps-seconds: print the measurement as one JSON document on stdout instead
    /// of a line on stderr.
    #[arg(long)]
    json: bool,
    /// Open on the Calibrate view showing the calibration in DIR (its runs.csv and calibration.json).
    #[arg(long, value_name = "DIR")]
    calibration: Option<PathBuf>,
}

/// Runs the app.
#[cfg(feature = "gui")]
pub fn run(a: GuiArgs) -> anyhow::Result<i32> {
    let options = repose::gui::LaunchOptions {
        screenshot_dir: a.screenshot,
        fps_seconds: a.fps_seconds,
        fps_orbit: a.fps_orbit,
        time_lift: a.time_lift,
        json: a.json,
        calibration: a.calibration,
    };
    if a.json && !a.time_lift && a.fps_seconds.is_none() {
        return Err(crate::cli::BadInput(
            "--json: only with --time-lift or --fps-seconds (the app's measurements)".into(),
        )
        .into());
    }
    match repose::gui::run_app(options) {
        Ok(()) => Ok(0),
        Err(e) => {
            eprintln!("{e}");
            Ok(1)
        }
    }
}

/// Without the `gui` feature there is no app.
#[cfg(not(feature = "gui"))]
pub fn run(_a: GuiArgs) -> anyhow::Result<i32> {
    eprintln!(
        "this build has no desktop app (built without the `gui` feature); use the headless subcommands (repose --help)"
    );
    Ok(1)
}
