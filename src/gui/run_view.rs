//! Run: launch a cylinder lift in the background, watch it, scrub the recorded frames.

use std::path::PathBuf;
use std::time::Instant;

use eframe::egui;

use super::jobs::Job;
use super::path_field::{PathField, Purpose};
use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};
use super::scene::{self, Camera, ColourBy, SceneCache};
use super::shown_lift::ShownLift;
use super::workbench::{Workbench, WorkbenchView};
use crate::experiment::formats::recording::Recording;
use crate::experiment::heap::{HeapImaging, apex_profile, frame_spheres};
use crate::experiment::lift::{FrameEvent, LiftOptions, Phase, Progress};
use crate::experiment::preset::LoadedPreset;
use crate::experiment::run::{HeapSummary, RunResult, run_and_measure_with};
use crate::imaging::silhouette::View;

/// What the lift job sends.
pub enum RunEvent {
    /// A progress report.
    Progress(Progress),
    /// A header or frame of the recording.
    Frame(FrameEvent),
    /// The end (boxed: a result is large beside the other events).
    Done(Box<Result<RunResult, String>>),
}

/// State of the Run view.
pub struct RunView {
    job: Option<Job<RunEvent>>,
    /// The recording to open.
    pub recording_field: PathField,
    playing: bool,
    speed: f32,
    play_clock: f64,
    camera: Camera,
    colour: ColourBy,
    /// The last progress report.
    pub progress: Option<Progress>,
    started: Option<Instant>,
    /// The last result.
    pub result: Option<Result<RunResult, String>>,
    /// Where an opened recording came from.
    pub opened: Option<PathBuf>,
    scene_cache: SceneCache,
    /// The lifts finished since the app started, to compare.
    pub finished_runs: Vec<FinishedRun>,
    /// What the running lift is of (rolling frictions and seed), for its row in `finished_runs`.
    running_of: Option<(f64, f64, u64)>,
    /// Where "Save picture" writes the 3D view.
    pub picture_field: PathField,
    /// What the last "Save picture" did.
    pub picture_message: Option<String>,
    /// What the last plot export did.
    exports: ExportMessage,
}

/// A lift finished since the app started.
#[derive(Clone, Debug)]
pub struct FinishedRun {
    /// Its number among them, from 1.
    pub number: usize,
    /// Coal–coal and coal–steel rolling friction, and the seed.
    pub of: (f64, f64, u64),
    /// The heap.
    pub heap: HeapSummary,
    /// The final heap's +X profile (across, up; m, apex at 0), when it could be measured.
    pub profile: Option<Vec<(f64, f64)>>,
}

impl Default for RunView {
    fn default() -> Self {
        Self {
            job: None,
            recording_field: PathField::default(),
            playing: false,
            speed: 1.0,
            play_clock: 0.0,
            camera: Camera::default(),
            colour: ColourBy::Speed,
            progress: None,
            started: None,
            result: None,
            opened: None,
            scene_cache: SceneCache::default(),
            finished_runs: Vec::new(),
            running_of: None,
            picture_field: PathField::default(),
            picture_message: None,
            exports: ExportMessage::default(),
        }
    }
}

impl RunView {
    /// Starts a lift of `preset` on a worker thread (one simulation thread, so the UI keeps a core),
    /// shown in `lift` as its frames come.
    pub fn start(
        &mut self,
        preset: &LoadedPreset,
        lift: &mut ShownLift,
        ctx: Option<egui::Context>,
    ) {
        self.cancel();
        lift.clear();
        self.result = None;
        self.progress = None;
        self.opened = None;
        self.started = Some(Instant::now());
        let p = &preset.preset;
        self.running_of = Some((
            p.interactions.coal_coal.rolling_friction,
            p.interactions.coal_steel.rolling_friction,
            p.numerics.seed,
        ));
        let loaded = preset.clone();
        self.job = Some(Job::spawn("repose-lift", ctx, move |jc| {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
                Ok(p) => p,
                Err(e) => {
                    jc.send(RunEvent::Done(Box::new(Err(e.to_string()))));
                    return;
                }
            };
            let result = pool.install(|| {
                let mut sink = |e: FrameEvent| {
                    jc.send(RunEvent::Frame(e));
                };
                let options = LiftOptions {
                    recording: None,
                    cancel: Some(&jc.cancel),
                    frames: Some(&mut sink),
                    ..Default::default()
                };
                run_and_measure_with(&loaded, None, 1, options, &mut |p| {
                    jc.send(RunEvent::Progress(p.clone()));
                })
            });
            jc.send(RunEvent::Done(Box::new(result.map_err(|e| e.to_string()))));
        }));
    }

    /// Turns the camera by `angle_rad`.
    pub fn orbit(&mut self, angle_rad: f32) {
        self.camera.yaw += angle_rad;
    }

    /// Where the 3-D view was drawn last: its rectangle, the plate's centre on screen, and points per
    /// metre.
    pub fn scene_shown(&self) -> Option<(egui::Rect, egui::Pos2, f32)> {
        self.scene_cache.shown
    }

    /// Stops the running lift.
    pub fn cancel(&mut self) {
        if let Some(j) = &self.job {
            j.cancel();
        }
    }

    /// True while a lift runs.
    pub fn running(&self) -> bool {
        self.job.as_ref().is_some_and(Job::running)
    }

    /// Takes the job's events into the view and the shown lift.
    fn take_events(&mut self, lift: &mut ShownLift) {
        let Some(job) = &self.job else { return };
        for e in job.drain() {
            match e {
                RunEvent::Progress(p) => self.progress = Some(p),
                RunEvent::Frame(FrameEvent::Header(h)) => lift.header = Some(h),
                RunEvent::Frame(FrameEvent::Frame(f)) => lift.push(f),
                RunEvent::Done(r) => {
                    if let (Ok(r), Some(of)) = (r.as_ref(), self.running_of.take()) {
                        let profile = match (&lift.header, lift.frames.last()) {
                            (Some(h), Some(f)) => apex_profile(
                                &frame_spheres(f, h),
                                View::X,
                                &HeapImaging::of_recording(h),
                            ),
                            _ => None,
                        };
                        self.finished_runs.push(FinishedRun {
                            number: self.finished_runs.len() + 1,
                            of,
                            heap: r.summary(),
                            profile,
                        });
                    }
                    self.result = Some(*r);
                }
            }
        }
        if !job.running() && self.result.is_some() {
            self.job = None;
        }
    }

    /// Opens a recording file into `lift` (a running lift is stopped); a file that cannot be read
    /// leaves both as they were and says why.
    pub fn open(&mut self, path: PathBuf, lift: &mut ShownLift) -> Result<(), String> {
        let rec = Recording::read(&path).map_err(|e| e.to_string())?;
        self.cancel();
        self.job = None;
        lift.load(rec.header, rec.frames);
        self.result = None;
        self.opened = Some(path);
        Ok(())
    }

    /// One line for the status bar.
    pub fn status_line(&self) -> String {
        match (&self.progress, &self.result) {
            (_, Some(Ok(r))) => format!(
                "last run: {:.2}° from {} clumps, {} steps, {:.1} s wall",
                r.angle_deg, r.clumps, r.steps, r.wall_time_s
            ),
            (_, Some(Err(e))) => format!("last run failed: {e}"),
            (Some(p), None) => {
                let eta = self.started.map(|s| {
                    let el = s.elapsed().as_secs_f64();
                    if p.fraction > 0.01 {
                        el / p.fraction - el
                    } else {
                        f64::NAN
                    }
                });
                format!(
                    "running: {} at t = {:.2} s, {} clumps, ETA {}",
                    p.phase.name(),
                    p.sim_time_s,
                    p.clumps,
                    eta.filter(|e| e.is_finite())
                        .map_or("–".into(), |e| format!("{e:.0} s"))
                )
            }
            (None, None) => "no run yet".into(),
        }
    }

    /// Shows the view over the app's preset (or why it cannot run) and the shown lift.
    fn show(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        let preset = wb.runnable_preset();
        let lift = &mut wb.lift;
        ui.horizontal(|ui| {
            if self.running() {
                if ui
                    .button("Cancel")
                    .on_hover_text("stop the lift; frames so far stay")
                    .clicked()
                {
                    self.cancel();
                }
            } else if let Some(p) = super::run_button(
                ui,
                "Run lift",
                "simulate the bottomless-cylinder lift of the current preset",
                true,
                &preset,
            ) {
                self.start(p, lift, wb.repaint.clone());
            }
            ui.separator();
            ui.label("colour by");
            ui.selectable_value(&mut self.colour, ColourBy::Speed, "speed");
            ui.selectable_value(&mut self.colour, ColourBy::Clump, "clump");
            ui.separator();
            ui.label("camera");
            for (name, camera, help) in [
                ("reset", Camera::default(), "the opening view"),
                (
                    "front",
                    Camera::front(),
                    "level, looking along +y (x across, z up)",
                ),
                (
                    "side",
                    Camera::side(),
                    "level, looking along −x (y across, z up)",
                ),
                ("top", Camera::top(), "down on the plate"),
            ] {
                if ui.button(name).on_hover_text(help).clicked() {
                    self.camera = camera;
                }
            }
        });
        if let Some(path) = self.recording_field.ui(
            ui,
            "recording",
            "Open recording",
            ("Repose recording", &["rpr"]),
            Purpose::Open,
        ) && let Err(e) = self.open(path, lift)
        {
            self.result = Some(Err(e));
        }
        if let Some(p) = &self.progress
            && self.running()
        {
            ui.add(egui::ProgressBar::new(p.fraction as f32).text(format!(
                "{} · t = {:.2} s simulated · {} clumps ({} off the plate) · rim at {:.3} m",
                p.phase.name(),
                p.sim_time_s,
                p.clumps,
                p.removed,
                p.rim_z_m
            )));
        }
        if let Some(Ok(r)) = &self.result {
            // Three numbers describe one heap; each says which it is (docs/calibration.md).
            ui.label(format!(
                "θ = {:.2}°, the heap's angle: the mean of its {} flanks seen from {} azimuths · the paper's four +X/+Z flanks {} (mean {:.2}°) · {} clumps · {} steps of {:.2e} s · {:.1} s wall",
                r.angle_deg,
                r.azimuth_flanks.len(),
                r.azimuths,
                r.flanks
                    .iter()
                    .map(|f| format!("{:.1}°", f.angle_deg))
                    .collect::<Vec<_>>()
                    .join(", "),
                r.paper_views_angle_deg,
                r.clumps,
                r.steps,
                r.dt_s,
                r.wall_time_s
            ));
        } else if let Some(Err(e)) = &self.result {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        self.finished_runs_ui(ui);
        self.timeline_ui(ui, lift);
        let (Some(header), Some(frame)) = (&lift.header, lift.frames.get(lift.frame)) else {
            ui.label("Run a lift or open a recording to see it here.");
            return;
        };
        // Without a typed path the picture goes to the export folder, named by the frame's time.
        self.picture_field.fallback =
            Some(super::plot_export::export_dir().join(format!("scene-t{:.2}s.png", frame.time_s)));
        ui.horizontal(|ui| {
            if let Some(path) = self.picture_field.ui(
                ui,
                "picture",
                "Save picture",
                ("PNG picture", &["png"]),
                Purpose::Save,
            ) {
                let saved = match path.parent() {
                    Some(dir) if !dir.as_os_str().is_empty() => {
                        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
                    }
                    _ => Ok(()),
                };
                self.picture_message = Some(
                    match saved.and_then(|()| self.scene_cache.save_png(&path)) {
                        Ok(()) => format!("saved the 3D view to {}", path.display()),
                        Err(e) => format!("could not save the picture: {e}"),
                    },
                );
            }
            if let Some(m) = &self.picture_message {
                ui.label(m);
            }
        });
        let previous = lift.frame.checked_sub(1).and_then(|k| lift.frames.get(k));
        scene::show(
            ui,
            header,
            frame,
            previous,
            &mut self.camera,
            self.colour,
            &mut self.scene_cache,
        );
    }

    /// The lifts finished since the app started: a row each, and their final +X profiles over one another.
    fn finished_runs_ui(&mut self, ui: &mut egui::Ui) {
        if self.finished_runs.is_empty() {
            return;
        }
        egui::CollapsingHeader::new(format!(
            "Runs since the app started ({})",
            self.finished_runs.len()
        ))
        .id_salt("finished-runs")
        .show(ui, |ui| {
            ui.columns(2, |cols| {
                egui::Grid::new("finished-runs-table")
                    .striped(true)
                    .show(&mut cols[0], |ui| {
                        for h in [
                            "run",
                            "μr_cc",
                            "μr_cs",
                            "seed",
                            "θ (°)",
                            "flank SD (°)",
                            "+X/+Z (°)",
                        ] {
                            ui.label(h);
                        }
                        ui.end_row();
                        for r in &self.finished_runs {
                            ui.label(r.number.to_string());
                            ui.label(format!("{}", r.of.0));
                            ui.label(format!("{}", r.of.1));
                            ui.label(r.of.2.to_string());
                            ui.label(format!("{:.2}", r.heap.angle_deg));
                            ui.label(format!("{:.2}", r.heap.flank_sd_deg));
                            ui.label(format!("{:.2}", r.heap.paper_views_angle_deg));
                            ui.end_row();
                        }
                    });
                let shown = cols[1].scope(|ui| {
                    readable(egui_plot::Plot::new("finished-profiles"))
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .data_aspect(1.0)
                        .x_axis_label("across the +X view, from the apex (mm)")
                        .y_axis_label("height (mm)")
                        .allow_scroll(false)
                        .show(ui, |p| {
                            for r in &self.finished_runs {
                                if let Some(profile) = &r.profile {
                                    let pts: egui_plot::PlotPoints<'_> =
                                        profile.iter().map(|&(u, h)| [u * 1e3, h * 1e3]).collect();
                                    p.line(egui_plot::Line::new(
                                        format!("run {}: {:.2}°", r.number, r.heap.angle_deg),
                                        pts,
                                    ));
                                }
                            }
                        })
                });
                let plot = shown.inner;
                plot_export::menu(
                    &plot.response,
                    shown.response.rect,
                    "finished-profiles",
                    &self.exports,
                    || {
                        let mut csv = String::from("run,across_m,height_m\n");
                        for r in &self.finished_runs {
                            for (u, h) in r.profile.iter().flatten() {
                                csv.push_str(&format!("{},{u},{h}\n", r.number));
                            }
                        }
                        csv
                    },
                );
                if let Some(m) = self.exports.get() {
                    cols[1].label(m);
                }
            });
        });
    }

    fn timeline_ui(&mut self, ui: &mut egui::Ui, lift: &mut ShownLift) {
        let n = lift.frames.len();
        if n == 0 {
            return;
        }
        // Keyboard: space plays/pauses, arrows step, Home/End jump (when no text field has focus).
        let typing = ui.ctx().memory(|m| m.focused().is_some());
        if !typing {
            let (space, left, right, home, end) = ui.input(|i| {
                (
                    i.key_pressed(egui::Key::Space),
                    i.key_pressed(egui::Key::ArrowLeft),
                    i.key_pressed(egui::Key::ArrowRight),
                    i.key_pressed(egui::Key::Home),
                    i.key_pressed(egui::Key::End),
                )
            });
            if home {
                lift.frame = 0;
                lift.follow = false;
            }
            if end {
                lift.frame = n - 1;
            }
            if space {
                self.playing = !self.playing;
            }
            if left {
                lift.frame = lift.frame.saturating_sub(1);
                lift.follow = false;
            }
            if right {
                lift.frame = (lift.frame + 1).min(n - 1);
            }
        }
        if self.playing {
            let dt = f64::from(ui.input(|i| i.stable_dt).min(0.1));
            self.play_clock += dt * f64::from(self.speed);
            let t_now = lift.frames[lift.frame].time_s;
            while lift.frame + 1 < n
                && lift.frames[lift.frame + 1].time_s <= t_now + self.play_clock
            {
                lift.frame += 1;
                self.play_clock = 0.0;
            }
            if lift.frame + 1 >= n && !self.running() {
                self.playing = false;
            }
            ui.ctx().request_repaint();
        }
        ui.horizontal(|ui| {
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .on_hover_text("play / pause (space)")
                .clicked()
            {
                self.playing = !self.playing;
                lift.follow = false;
            }
            let l = ui.label("speed");
            egui::ComboBox::from_id_salt("speed")
                .selected_text(format!("{}×", self.speed))
                .show_ui(ui, |ui| {
                    for s in [0.25f32, 0.5, 1.0, 2.0, 4.0, 10.0] {
                        ui.selectable_value(&mut self.speed, s, format!("{s}×"));
                    }
                })
                .response
                .labelled_by(l.id);
            let l = ui.label("frame");
            let mut k = lift.frame;
            let slider = ui
                .add(egui::Slider::new(&mut k, 0..=n - 1).text(format!(
                    "t = {:.3} s",
                    lift.frames[lift.frame.min(n - 1)].time_s
                )))
                .labelled_by(l.id);
            if slider.changed() {
                lift.frame = k;
                lift.follow = k + 1 == n;
            }
            ui.checkbox(&mut lift.follow, "follow newest");
        });
        // Phase marks under the slider.
        let (resp, painter) = ui.allocate_painter(
            egui::vec2(ui.available_width(), 14.0),
            egui::Sense::click_and_drag(),
        );
        let rect = resp.rect;
        let t0 = lift.frames[0].time_s;
        let t1 = lift.frames[n - 1].time_s.max(t0 + 1e-9);
        let colours = [
            egui::Color32::from_rgb(90, 120, 200),
            egui::Color32::from_rgb(120, 120, 120),
            egui::Color32::from_rgb(200, 140, 60),
            egui::Color32::from_rgb(90, 170, 90),
        ];
        let x_of = |t: f64| rect.left() + rect.width() * ((t - t0) / (t1 - t0)) as f32;
        let mut k = 0;
        while k < n {
            let phase = lift.frames[k].phase;
            let start = k;
            while k < n && lift.frames[k].phase == phase {
                k += 1;
            }
            let r = egui::Rect::from_min_max(
                egui::pos2(x_of(lift.frames[start].time_s), rect.top()),
                egui::pos2(x_of(lift.frames[k - 1].time_s), rect.bottom()),
            );
            painter.rect_filled(r, 0.0, colours[phase as usize % 4]);
            let name = Phase::from_code(phase).map_or("?", Phase::name);
            // The name where it fits in its stretch of the bar, else a shorter one, else none (the
            // slider's label says the shown frame's phase).
            let short = if phase == Phase::Post.code() {
                "after"
            } else {
                name
            };
            for text in [name, short] {
                let galley = painter.layout_no_wrap(
                    text.to_string(),
                    egui::FontId::proportional(10.0),
                    egui::Color32::WHITE,
                );
                if galley.size().x + 6.0 <= r.width() {
                    let at = r.left_center() + egui::vec2(3.0, -0.5 * galley.size().y);
                    painter.galley(at, galley, egui::Color32::WHITE);
                    break;
                }
            }
        }
        let x = x_of(lift.frames[lift.frame].time_s);
        painter.line_segment(
            [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
            egui::Stroke::new(2.0, egui::Color32::WHITE),
        );
        if let Some(pos) = resp.interact_pointer_pos() {
            let t =
                t0 + (t1 - t0) * f64::from(((pos.x - rect.left()) / rect.width()).clamp(0.0, 1.0));
            lift.frame = lift.frames.partition_point(|f| f.time_s < t).min(n - 1);
            lift.follow = false;
        }
    }
}

impl WorkbenchView for RunView {
    fn poll(&mut self, wb: &mut Workbench) {
        self.take_events(&mut wb.lift);
    }

    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        self.show(ui, wb);
    }
}
