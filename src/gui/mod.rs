//! The desktop workbench: one module per view; every number comes from the same library calls as the CLI.

mod app;
mod calibrate;
mod design;
mod friction;
mod jobs;
mod params;
mod path_field;
mod photo;
mod plot_axes;
mod plot_export;
mod presets;
mod run_view;
mod scene;
mod shown_lift;
mod silhouettes;
mod start;
mod validate;
mod workbench;

pub use app::{App, AppState, View};
pub use shown_lift::ShownLift;
pub use workbench::{Applied, Command, Confirm, Workbench, WorkbenchView};

use std::path::PathBuf;

/// A number field with its label (linked for screen readers and tests): `value` kept in `range`, moving
/// by `speed` per dragged pixel.
fn labelled_drag(
    ui: &mut eframe::egui::Ui,
    label: &str,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    speed: f64,
) -> eframe::egui::Response {
    let l = ui.label(label);
    ui.add(
        eframe::egui::DragValue::new(value)
            .range(range)
            .speed(speed),
    )
    .labelled_by(l.id)
}

/// A button that runs the app's preset: enabled only when `enabled` and the preset is valid, and when the
/// preset is not, the reason (the field and its allowed range) beside it. Returns the preset when clicked.
fn run_button<'a>(
    ui: &mut eframe::egui::Ui,
    label: &str,
    hover: &str,
    enabled: bool,
    preset: &'a Result<crate::experiment::preset::LoadedPreset, String>,
) -> Option<&'a crate::experiment::preset::LoadedPreset> {
    let clicked = ui
        .add_enabled(enabled && preset.is_ok(), eframe::egui::Button::new(label))
        .on_hover_text(hover)
        .clicked();
    match preset {
        Ok(p) => clicked.then_some(p),
        Err(why) => {
            ui.colored_label(ui.visuals().error_fg_color, format!("cannot run: {why}"));
            None
        }
    }
}

/// How the app is started.
#[derive(Clone, Debug, Default)]
pub struct LaunchOptions {
    /// Save one PNG per main view into this folder, then exit.
    pub screenshot_dir: Option<PathBuf>,
    /// Simulate the paper preset in the background for this many seconds, print the frame rate, then exit.
    pub fps_seconds: Option<f64>,
    /// During the frame-rate measurement, turn the camera every frame (the worst case).
    pub fps_orbit: bool,
    /// Run the paper preset's lift with the app's own repaint policy, print its wall time, then exit.
    pub time_lift: bool,
    /// Print the measurement of `time_lift` or `fps_seconds` as one JSON document on stdout.
    pub json: bool,
    /// Show the calibration in this folder in the Calibrate view.
    pub calibration: Option<PathBuf>,
}

/// Errors of the desktop app.
#[derive(Debug, thiserror::Error)]
pub enum GuiError {
    /// No display to open a window on.
    #[error(
        "no display: the desktop app needs X11 or Wayland ({0}). Use the headless subcommands instead: \
         repose run, measure, doe, analyze, friction, tilt, validate, verify, bench (see repose --help), \
         or run the app under `xvfb-run -a repose`"
    )]
    NoDisplay(String),
    /// The window system failed otherwise.
    #[error("the desktop app failed: {0}")]
    Failed(String),
}

/// Opens the app window and runs it until it is closed.
pub fn run_app(options: LaunchOptions) -> Result<(), GuiError> {
    let no_display = std::env::var_os("DISPLAY").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && std::env::var_os("WAYLAND_SOCKET").is_none();
    if no_display {
        return Err(GuiError::NoDisplay(
            "neither DISPLAY nor WAYLAND_DISPLAY is set".into(),
        ));
    }
    let scripted =
        options.screenshot_dir.is_some() || options.fps_seconds.is_some() || options.time_lift;
    // The window fills the screen (a projector's or a 1920 × 1080 one) unless a script needs the
    // reproducible 1280 × 800 of the screenshots and timings.
    let native = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([800.0, 500.0])
            .with_maximized(!scripted)
            .with_title("Repose"),
        ..Default::default()
    };
    eframe::run_native(
        "Repose",
        native,
        Box::new(move |cc| {
            let state = cc
                .storage
                .and_then(|s| eframe::get_value::<AppState>(s, eframe::APP_KEY));
            // Scripted runs start from a clean state so screenshots are reproducible.
            let state = if scripted { None } else { state };
            Ok(Box::new(App::with_launch(
                state.unwrap_or_default(),
                options,
                Some(cc.egui_ctx.clone()),
            )))
        }),
    )
    .map_err(|e| {
        let m = e.to_string();
        if m.contains("DISPLAY") || m.contains("WAYLAND") {
            GuiError::NoDisplay(m)
        } else {
            GuiError::Failed(m)
        }
    })
}
