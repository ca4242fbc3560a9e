//! The app: the views over one shared workbench, the commands they send, the tab switch, and the
//! scripted modes (screenshots, frame-rate measurement).

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

use eframe::egui;
use serde::{Deserialize, Serialize};

use super::LaunchOptions;
use super::calibrate::CalibrateView;
use super::design::DesignView;
use super::friction::FrictionView;
use super::params::ParamsView;
use super::photo::PhotoView;
use super::presets::PresetsView;
use super::run_view::RunView;
use super::silhouettes::SilhouettesView;
use super::start::StartView;
use super::validate::ValidateView;
use super::workbench::{Command, Confirm, Workbench, WorkbenchView};
use crate::experiment::preset::{LoadedPreset, Preset};

/// The built-in presets, so the app works from any folder.
pub const PAPER_PRESET: &str = include_str!("../../presets/paper-anthracite.toml");
/// See [`PAPER_PRESET`].
pub const DEMO_PRESET: &str = include_str!("../../presets/demo-fast.toml");
/// The names the header gives the built-in presets.
pub const PAPER_NAME: &str = "built-in paper preset";
/// See [`PAPER_NAME`].
pub const DEMO_NAME: &str = "built-in demo preset";

/// Where a preset put into the app comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// A file.
    File(PathBuf),
    /// A built-in preset, by the name the header shows.
    BuiltIn(&'static str),
}

/// The main views.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum View {
    /// What the app does and where to begin.
    Start,
    /// The preset as a table.
    Parameters,
    /// Launch and scrub cylinder lifts.
    Run,
    /// Silhouettes and flank fits.
    Silhouettes,
    /// The design, its runs and analysis.
    Design,
    /// The sequential calibration of one parameter.
    Calibrate,
    /// Static friction.
    Friction,
    /// A heap photograph.
    Photo,
    /// Replicates against measured angles.
    Validate,
    /// Open and save presets.
    Presets,
}

impl View {
    /// All views in tab order.
    pub const ALL: [View; 10] = [
        View::Start,
        View::Parameters,
        View::Run,
        View::Silhouettes,
        View::Design,
        View::Calibrate,
        View::Friction,
        View::Photo,
        View::Validate,
        View::Presets,
    ];

    /// Tab label.
    pub fn label(self) -> &'static str {
        match self {
            View::Start => "Start",
            View::Parameters => "Parameters",
            View::Run => "Run",
            View::Silhouettes => "Silhouettes",
            View::Design => "Design",
            View::Calibrate => "Calibrate",
            View::Friction => "Friction",
            View::Photo => "Photo",
            View::Validate => "Validate",
            View::Presets => "Presets",
        }
    }
}

/// What is kept from one launch of the app to the next (eframe storage).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct AppState {
    /// Format version of this struct.
    pub version: u32,
    /// The open view.
    pub view: View,
    /// The preset being edited, as TOML.
    pub preset_text: String,
    /// Where it was loaded from or saved to.
    pub preset_path: Option<PathBuf>,
    /// The built-in preset it started from, when it has no file.
    pub preset_name: String,
    /// Recently used preset and design files.
    pub recent: Vec<PathBuf>,
    /// Edits not yet saved to `preset_path`.
    pub dirty: bool,
    /// The design being edited, as TOML.
    pub design_text: String,
    /// Inclined-plate angles, coal–coal and coal–steel.
    pub friction_angles: [String; 2],
    /// Measured angles for validation.
    pub measured_angles: String,
    /// Validation replicates.
    pub replicates: usize,
}

impl Default for AppState {
    fn default() -> Self {
        Self {
            version: 1,
            view: View::Start,
            preset_text: PAPER_PRESET.to_string(),
            preset_path: None,
            preset_name: PAPER_NAME.to_string(),
            recent: Vec::new(),
            dirty: false,
            design_text: include_str!("../../presets/paper-table2.toml").to_string(),
            friction_angles: ["27.5, 28.5, 28".into(), "21, 21, 20.5".into()],
            measured_angles: "31.72, 33.26, 29.37".into(),
            replicates: 3,
        }
    }
}

/// The workbench: the shared state and one value per view.
pub struct App {
    /// What the views share (the persisted state, the preset, the shown lift, the command queue).
    pub workbench: Workbench,
    /// See [`StartView`].
    pub start: StartView,
    /// See [`ParamsView`].
    pub params: ParamsView,
    /// See [`RunView`].
    pub run: RunView,
    /// See [`SilhouettesView`].
    pub silhouettes: SilhouettesView,
    /// See [`DesignView`].
    pub design: DesignView,
    /// See [`CalibrateView`].
    pub calibrate: CalibrateView,
    /// See [`FrictionView`].
    pub friction: FrictionView,
    /// See [`PhotoView`].
    pub photo: PhotoView,
    /// See [`ValidateView`].
    pub validate: ValidateView,
    /// See [`PresetsView`].
    pub presets: PresetsView,
    /// The frame the pending confirmation was first shown in (the click that asked for it must not
    /// also dismiss it).
    confirm_shown_at: Option<u64>,
    launch: LaunchOptions,
    script: Option<Script>,
    frame_times: Vec<f64>,
    last_frame: Option<Instant>,
    /// When the frames of the last second were drawn (the status bar's redraw rate).
    recent_frames: std::collections::VecDeque<Instant>,
}

enum ScriptStep {
    WaitRun,
    Show(usize, u32),
    Waiting(usize, Receiver<std::sync::Arc<egui::ColorImage>>),
    Done,
}

struct Script {
    step: ScriptStep,
    started: Instant,
    /// Frames drawn since the lift's thread was first seen finished: its last events are taken by
    /// the next frame's poll, so the measurement waits one frame before it reads the result.
    frames_since_lift_ended: u32,
}

impl Default for App {
    fn default() -> Self {
        Self::new(AppState::default(), None)
    }
}

impl App {
    /// An app over a state; `ctx` lets background jobs repaint.
    pub fn new(state: AppState, ctx: Option<egui::Context>) -> Self {
        Self::with_launch(state, LaunchOptions::default(), ctx)
    }

    /// An app started with launch options.
    pub fn with_launch(state: AppState, launch: LaunchOptions, ctx: Option<egui::Context>) -> Self {
        let design = DesignView::new(&state.design_text);
        let mut app = Self {
            workbench: Workbench::new(state, ctx),
            start: StartView,
            params: ParamsView,
            run: RunView::default(),
            silhouettes: SilhouettesView::default(),
            design,
            calibrate: CalibrateView::default(),
            friction: FrictionView::default(),
            photo: PhotoView::default(),
            validate: ValidateView::default(),
            presets: PresetsView::default(),
            confirm_shown_at: None,
            launch,
            script: None,
            frame_times: Vec::new(),
            recent_frames: std::collections::VecDeque::new(),
            last_frame: None,
        };
        let wb = &mut app.workbench;
        if app.launch.screenshot_dir.is_some() {
            // The demo preset's lift (seconds) gives the Run and Silhouettes views something to show.
            wb.replace_preset(PAPER_PRESET.to_string(), Origin::BuiltIn(PAPER_NAME));
            if let Ok(demo) = Preset::parse(DEMO_PRESET, "demo-fast.toml", &[]) {
                let repaint = wb.repaint.clone();
                app.run
                    .start(&LoadedPreset::in_memory(demo, None), &mut wb.lift, repaint);
            }
            app.script = Some(Script {
                step: ScriptStep::WaitRun,
                started: Instant::now(),
                frames_since_lift_ended: 0,
            });
        } else if app.launch.fps_seconds.is_some() || app.launch.time_lift {
            wb.send(Command::StartLift);
            wb.state.view = View::Run;
            app.script = Some(Script {
                step: ScriptStep::Done,
                started: Instant::now(),
                frames_since_lift_ended: 0,
            });
        }
        if let Some(dir) = app.launch.calibration.clone() {
            app.calibrate.open(&dir);
            if app.launch.screenshot_dir.is_none() {
                app.workbench.state.view = View::Calibrate;
            }
        }
        app.run_commands();
        app
    }

    /// The view in tab `v` and the workbench, borrowed together.
    fn view_and_workbench(&mut self, v: View) -> (&mut dyn WorkbenchView, &mut Workbench) {
        let view: &mut dyn WorkbenchView = match v {
            View::Start => &mut self.start,
            View::Parameters => &mut self.params,
            View::Run => &mut self.run,
            View::Silhouettes => &mut self.silhouettes,
            View::Design => &mut self.design,
            View::Calibrate => &mut self.calibrate,
            View::Friction => &mut self.friction,
            View::Photo => &mut self.photo,
            View::Validate => &mut self.validate,
            View::Presets => &mut self.presets,
        };
        (view, &mut self.workbench)
    }

    /// Carries out the queued commands (and any they queue), in the order sent.
    pub fn run_commands(&mut self) {
        loop {
            let commands = self.workbench.take_commands();
            if commands.is_empty() {
                return;
            }
            for c in commands {
                self.run_command(c);
            }
        }
    }

    fn run_command(&mut self, command: Command) {
        let wb = &mut self.workbench;
        match command {
            Command::ApplyToPreset { from, sets } => {
                let (view, wb) = self.view_and_workbench(from);
                view.applied(wb.apply(&sets));
            }
            Command::StartLift => match wb.runnable_preset() {
                Ok(p) => {
                    let repaint = wb.repaint.clone();
                    self.run.start(&p, &mut wb.lift, repaint);
                }
                // The Run view shows why (its button is disabled with the reason beside it).
                Err(e) => self.run.result = Some(Err(format!("not run: {e}"))),
            },
            Command::Open(path) => self.open_dropped(path),
            Command::Show(v) => wb.state.view = v,
        }
    }

    /// Opens a file dropped on the window in the view that reads it, chosen by its extension: a photo,
    /// a preset, a recording or a runs table.
    pub fn open_dropped(&mut self, path: PathBuf) {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let wb = &mut self.workbench;
        match ext.as_str() {
            "png" | "jpg" | "jpeg" => {
                self.photo.open_field.text = path.display().to_string();
                self.photo.measure(path);
                wb.state.view = View::Photo;
            }
            "toml" => {
                self.presets.open_file(wb, path);
                wb.state.view = View::Presets;
            }
            "rpr" => {
                if let Err(e) = self.run.open(path, &mut wb.lift) {
                    self.run.result = Some(Err(e));
                }
                wb.state.view = View::Run;
            }
            "csv" => {
                self.design.load_runs_csv(&path);
                wb.state.view = View::Design;
            }
            _ => {
                self.presets.message = Some(format!(
                    "{}: not a file Repose opens (photos .png/.jpg, presets .toml, recordings .rpr, runs .csv)",
                    path.display()
                ));
                wb.state.view = View::Presets;
            }
        }
    }

    /// Mean frame rate over the frames seen so far, fps.
    pub fn frame_rate(&self) -> f64 {
        let n = self.frame_times.len();
        if n < 2 {
            return 0.0;
        }
        let total: f64 = self.frame_times.iter().sum();
        n as f64 / total
    }

    /// Redraws a second over the last second's frames: what the view shows while a lift runs (the app
    /// draws nothing while idle, so a mean over every frame since launch would count the idle time).
    /// None with fewer than two frames in that second.
    pub fn redraws_per_s(&self) -> Option<f64> {
        let (first, last) = (self.recent_frames.front()?, self.recent_frames.back()?);
        let span = (*last - *first).as_secs_f64();
        (self.recent_frames.len() >= 2 && span > 0.0)
            .then(|| (self.recent_frames.len() - 1) as f64 / span)
    }

    /// Lays out the whole app.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now = Instant::now();
        self.recent_frames.push_back(now);
        while self
            .recent_frames
            .front()
            .is_some_and(|t| (now - *t).as_secs_f64() > 1.0)
        {
            self.recent_frames.pop_front();
        }
        if let Some(last) = self.last_frame {
            self.frame_times.push((now - last).as_secs_f64());
            if self.frame_times.len() > 600 && self.launch.fps_seconds.is_none() {
                self.frame_times.drain(..300);
            }
        }
        self.last_frame = Some(now);
        for v in View::ALL {
            let (view, wb) = self.view_and_workbench(v);
            view.poll(wb);
        }
        let dropped: Vec<PathBuf> = ui.ctx().input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            self.workbench.send(Command::Open(path));
        }
        self.run_commands();

        let style = ui.style().clone();
        egui::Panel::top("tabs")
            .frame(unfilled(egui::Frame::side_top_panel(&style)))
            .show(ui, |ui| {
                // Wrapped, so that at a projector's zoom the tabs take two lines rather than run off.
                ui.horizontal_wrapped(|ui| {
                    ui.heading("Repose");
                    ui.separator();
                    let wb = &mut self.workbench;
                    for v in View::ALL {
                        ui.selectable_value(&mut wb.state.view, v, v.label());
                    }
                    ui.separator();
                    let name = wb.preset_name();
                    ui.label(format!(
                        "{}{}",
                        name,
                        if wb.state.dirty { " (edited)" } else { "" }
                    ));
                    ui.separator();
                    // Dark, light or the system's; a projector in a lit room reads light better.
                    ui.label("theme");
                    let mut theme = ui.options(|o| o.theme_preference);
                    for (choice, name) in [
                        (egui::ThemePreference::System, "system"),
                        (egui::ThemePreference::Dark, "dark"),
                        (egui::ThemePreference::Light, "light"),
                    ] {
                        ui.selectable_value(&mut theme, choice, name);
                    }
                    ui.ctx().set_theme(theme);
                });
            });
        egui::Panel::bottom("status")
            .frame(unfilled(egui::Frame::side_top_panel(&style)))
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label(self.run.status_line());
                    ui.separator();
                    let rate = match self.redraws_per_s() {
                        Some(r) => format!("{r:.0} redraws/s"),
                        None => "idle".to_string(),
                    };
                    ui.label(rate).on_hover_text(
                        "frames drawn in the last second: the app draws only when something changes",
                    );
                });
            });
        let shown = self.workbench.state.view;
        egui::CentralPanel::default()
            .frame(unfilled(egui::Frame::central_panel(&style)))
            .show(ui, |ui| {
                let (view, wb) = self.view_and_workbench(shown);
                view.ui(ui, wb);
            });
        self.run_commands();
        self.confirm_ui(ui);
        self.script_step(ui);
        // Only the frame-rate measurement draws continuously; a running job asks for its own repaints
        // (`jobs::JobContext::send`), at most about ten a second.
        if self.launch.fps_seconds.is_some() {
            ui.ctx().request_repaint();
        }
    }

    fn confirm_ui(&mut self, ui: &mut egui::Ui) {
        let wb = &mut self.workbench;
        let Some(Confirm::ReplacePreset(..)) = &wb.confirm else {
            self.confirm_shown_at = None;
            return;
        };
        let frame = ui.ctx().cumulative_frame_nr();
        let first_frame = *self.confirm_shown_at.get_or_insert(frame) == frame;
        let mut answer = None;
        // A modal: the rest of the app takes no clicks until it is answered (a click meant for a
        // button under a floating window would otherwise land on the window, or the other way round).
        let shown =
            egui::Modal::new(egui::Id::unique("discard-unsaved-edits")).show(ui.ctx(), |ui| {
                ui.heading("Discard unsaved edits?");
                ui.label("The preset has edits that are not saved. Replace it anyway?");
                ui.horizontal(|ui| {
                    if ui.button("Discard edits").clicked() {
                        answer = Some(true);
                    }
                    if ui.button("Keep editing").clicked() {
                        answer = Some(false);
                    }
                });
            });
        // Escape or a click on the backdrop keeps the edits.
        if answer.is_none() && !first_frame && shown.should_close() {
            answer = Some(false);
        }
        match answer {
            Some(true) => {
                if let Some(Confirm::ReplacePreset(text, origin, then)) = wb.confirm.take() {
                    wb.replace_preset(text, origin);
                    for c in then {
                        wb.send(c);
                    }
                    self.run_commands();
                }
            }
            Some(false) => wb.confirm = None,
            None => {}
        }
    }

    /// Screenshot and frame-rate scripts.
    fn script_step(&mut self, ui: &mut egui::Ui) {
        let Some(script) = self.script.as_mut() else {
            return;
        };
        let ctx = ui.ctx().clone();
        if self.launch.time_lift {
            if !self.run.running() && script.frames_since_lift_ended == 0 {
                script.frames_since_lift_ended = 1;
                ctx.request_repaint();
            } else if !self.run.running() {
                let elapsed_s = script.started.elapsed().as_secs_f64();
                let n = self.frame_times.len();
                if self.launch.json {
                    let result = self.run.result.as_ref();
                    let lift = result.and_then(|r| r.as_ref().ok());
                    print_json(&serde_json::json!({
                        "measurement": "time_lift",
                        "ok": lift.is_some(),
                        "error": result.and_then(|r| r.as_ref().err()),
                        "angle_deg": lift.map(|r| r.angle_deg),
                        "clumps": lift.map(|r| r.clumps),
                        "steps": lift.map(|r| r.steps),
                        "lift_wall_time_s": lift.map(|r| r.wall_time_s),
                        "elapsed_s": elapsed_s,
                        "frames_drawn": n,
                        "mean_fps": self.frame_rate(),
                    }));
                } else {
                    eprintln!(
                        "lift in the app: {} ({n} frames drawn, {:.1} fps mean over {elapsed_s:.0} s)",
                        self.run.status_line(),
                        self.frame_rate(),
                    );
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                self.script = None;
            }
            return;
        }
        if let Some(seconds) = self.launch.fps_seconds {
            // The worst case: the camera turns every frame, so the scene is redrawn every frame.
            if self.launch.fps_orbit {
                self.run.orbit(0.01);
            }
            if script.started.elapsed().as_secs_f64() >= seconds {
                let n = self.frame_times.len();
                let fps = self.frame_rate();
                let worst = self.frame_times.iter().copied().fold(0.0, f64::max);
                if self.launch.json {
                    print_json(&serde_json::json!({
                        "measurement": "frame_rate",
                        "seconds": seconds,
                        "orbit": self.launch.fps_orbit,
                        "frames": n,
                        "mean_fps": fps,
                        "slowest_frame_ms": worst * 1e3,
                    }));
                } else {
                    eprintln!(
                        "frame rate over {seconds:.0} s while simulating: {fps:.1} fps mean ({n} frames, slowest {:.0} ms); {}",
                        worst * 1e3,
                        self.run.status_line()
                    );
                }
                self.run.cancel();
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                self.script = None;
            }
            return;
        }
        let Some(dir) = self.launch.screenshot_dir.clone() else {
            return;
        };
        ctx.request_repaint();
        match &mut script.step {
            ScriptStep::WaitRun => {
                let timed_out = script.started.elapsed().as_secs() > 300;
                if !self.run.running() || timed_out {
                    self.workbench.lift.select_last_frame();
                    script.step = ScriptStep::Show(0, 0);
                }
            }
            ScriptStep::Show(k, frames) => {
                self.workbench.state.view = View::ALL[*k];
                *frames += 1;
                // Let the view settle for a few frames (textures, layout) before the shot.
                if *frames >= 4 {
                    let (tx, rx) = channel();
                    ctx.request_screenshot(move |img| {
                        let _ = tx.send(img);
                    });
                    script.step = ScriptStep::Waiting(*k, rx);
                }
            }
            ScriptStep::Waiting(k, rx) => {
                if let Ok(img) = rx.try_recv() {
                    let name =
                        format!("{:02}-{}.png", *k + 1, View::ALL[*k].label().to_lowercase());
                    let path = dir.join(name);
                    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let _ = std::fs::create_dir_all(&dir);
                    let mut png = Vec::new();
                    let ok =
                        image::RgbaImage::from_raw(img.size[0] as u32, img.size[1] as u32, bytes)
                            .map(|i| {
                                i.write_to(
                                    &mut std::io::Cursor::new(&mut png),
                                    image::ImageFormat::Png,
                                )
                                .is_ok()
                            })
                            .unwrap_or(false);
                    if ok && crate::fsutil::atomic_write(&path, &png).is_ok() {
                        eprintln!("wrote {}", path.display());
                    } else {
                        eprintln!("could not write {}", path.display());
                    }
                    let next = *k + 1;
                    script.step = if next < View::ALL.len() {
                        ScriptStep::Show(next, 0)
                    } else {
                        ScriptStep::Done
                    };
                }
            }
            ScriptStep::Done => {
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                self.script = None;
            }
        }
    }
}

/// One JSON document on stdout (what `repose gui --json` prints for a measurement).
fn print_json(value: &serde_json::Value) {
    match serde_json::to_string_pretty(value) {
        Ok(text) => println!("{text}"),
        Err(e) => eprintln!("could not write the measurement as JSON: {e}"),
    }
}

/// A panel's frame without its fill: the window is cleared to the panel colour ([`App::clear_color`]),
/// so a filled panel only shades every pixel under it a second time. On a software GL (llvmpipe under
/// Xvfb, as in CI and on lecture-room machines) a full-window layer costs milliseconds of CPU a frame.
fn unfilled(frame: egui::Frame) -> egui::Frame {
    frame.fill(egui::Color32::TRANSPARENT)
}

/// The built-in paper preset (it always parses, a test checks it; the panic is only its type-level
/// fallback).
pub(super) fn paper_preset() -> Preset {
    Preset::parse(PAPER_PRESET, "paper-anthracite.toml", &[])
        .unwrap_or_else(|_| panic!("the built-in paper preset must parse"))
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        App::ui(self, ui);
    }

    /// The panels' colour: the panels themselves are not filled (see [`unfilled`]).
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.workbench.state);
    }

    /// The state is a few kilobytes: saved every few seconds, an app that is killed loses at most
    /// the last few seconds' edits (eframe's default is 30 s).
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(3)
    }
}
