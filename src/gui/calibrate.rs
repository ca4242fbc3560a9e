//! Calibrate: `repose calibrate` on the loaded preset, with Stop and Resume; the interval of the factor
//! round by round against the tolerance, every lift with the fit and the target band, the stopping reason
//! in words, and "Apply to the preset".

use std::path::PathBuf;

use eframe::egui;
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, Points};

use super::app::View;
use super::jobs::Job;
use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};
use super::workbench::{Applied, Command, Workbench, WorkbenchView};
use crate::doe::sequential::{Observation, RoundFit, Settings, fit};
use crate::experiment::calibration::{
    CalibrationEvent, LiftRow, PresetLift, Report, RunOptions, read_lifts, read_report,
    run_calibration,
};
use crate::experiment::preset::LoadedPreset;

/// What the worker sends.
enum Event {
    Lift(LiftRow),
    Round(RoundFit),
    Done(Box<Result<Report, String>>),
}

/// The form, as typed (text fields so that a half-typed number is named, not swallowed).
struct Form {
    key: String,
    name: String,
    low: String,
    high: String,
    target: String,
    target_sd: String,
    target_n: String,
    tolerance: String,
    max_lifts: String,
    jobs: String,
    validate: String,
}

impl Default for Form {
    fn default() -> Self {
        Self {
            key: "interactions.coal_coal.rolling_friction".into(),
            name: "A".into(),
            low: "0.005".into(),
            high: "0.1".into(),
            target: "31.47".into(),
            target_sd: "1.6".into(),
            target_n: "3".into(),
            tolerance: "0.005".into(),
            max_lifts: "27".into(),
            jobs: std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .min(4)
                .to_string(),
            validate: "0".into(),
        }
    }
}

/// State of the view.
pub struct CalibrateView {
    form: Form,
    /// The output folder (runs.csv, calibration.json).
    pub out: PathBuf,
    job: Option<Job<Event>>,
    /// Every lift of the calibration in the folder.
    pub lifts: Vec<LiftRow>,
    /// The fit after each round.
    pub rounds: Vec<RoundFit>,
    /// The last finished calibration's report.
    pub report: Option<Report>,
    /// The settings of the shown calibration.
    settings: Option<Settings>,
    /// What went wrong, in words.
    pub error: Option<String>,
    /// What the last Apply did.
    pub applied: Option<Applied>,
    /// The fitted curve over the range, recomputed when the lifts change.
    curve: Vec<[f64; 2]>,
    curve_lifts: usize,
    exports: ExportMessage,
}

impl Default for CalibrateView {
    fn default() -> Self {
        let out = std::env::current_dir()
            .unwrap_or_default()
            .join("calibration");
        Self {
            form: Form::default(),
            out,
            job: None,
            lifts: Vec::new(),
            rounds: Vec::new(),
            report: None,
            settings: None,
            error: None,
            applied: None,
            curve: Vec::new(),
            curve_lifts: 0,
            exports: ExportMessage::default(),
        }
    }
}

/// A form field's number, or the field named with what it holds.
fn number<T: std::str::FromStr>(text: &str, name: &str) -> Result<T, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("{name}: \"{text}\" is not a number"))
}

impl CalibrateView {
    /// Whether a calibration runs.
    pub fn running(&self) -> bool {
        self.job.as_ref().is_some_and(Job::running)
    }

    /// Takes the worker's events.
    fn take_events(&mut self) {
        let Some(job) = &self.job else { return };
        for e in job.drain() {
            match e {
                Event::Lift(r) => {
                    self.lifts.retain(|l| l.run != r.run);
                    self.lifts.push(r);
                    self.lifts.sort_by_key(|l| l.run);
                }
                Event::Round(f) => self.rounds.push(f),
                Event::Done(outcome) => match *outcome {
                    Ok(r) => self.report = Some(r),
                    Err(e) => self.error = Some(e),
                },
            }
        }
        if !job.running() {
            self.job = None;
        }
    }

    /// The settings the form describes, every bad field named at once.
    fn settings(&self) -> Result<(Settings, String, usize, usize), String> {
        let f = &self.form;
        let mut errors = Vec::new();
        let mut take = |r: Result<f64, String>| r.map_err(|e| errors.push(e)).unwrap_or(f64::NAN);
        let low = take(number(&f.low, "low"));
        let high = take(number(&f.high, "high"));
        let target = take(number(&f.target, "target angle"));
        let sd = take(number(&f.target_sd, "target SD"));
        let tolerance = take(number(&f.tolerance, "tolerance"));
        let mut whole = |text: &str, name: &str| {
            number::<usize>(text, name)
                .map_err(|e| errors.push(e))
                .unwrap_or(0)
        };
        let tests = whole(&f.target_n, "real tests");
        let max_lifts = whole(&f.max_lifts, "lift budget");
        let jobs = whole(&f.jobs, "lifts at once");
        let validate = whole(&f.validate, "validation heaps");
        if !errors.is_empty() {
            return Err(errors.join("; "));
        }
        let key = f.key.trim().to_string();
        let s = Settings {
            factor: if f.name.trim().is_empty() {
                key.clone()
            } else {
                f.name.trim().to_string()
            },
            low,
            high,
            levels: 9,
            target_deg: target,
            target_sd_deg: sd,
            target_tests: tests,
            tolerance,
            max_lifts,
            batch: jobs,
        };
        s.check().map_err(|e| e.to_string())?;
        if !(1..=64).contains(&jobs) {
            return Err(format!("lifts at once = {jobs} (allowed: 1..=64)"));
        }
        Ok((s, key, jobs, validate))
    }

    /// Shows the calibration in `dir` (its settings in the form, its lifts, rounds and stop) without
    /// running anything.
    pub fn open(&mut self, dir: &std::path::Path) {
        self.error = None;
        let opened = read_report(dir).and_then(|r| {
            let lifts = read_lifts(&dir.join("runs.csv"), &r.settings.factor)?;
            Ok((r, lifts))
        });
        match opened {
            Ok((r, lifts)) => {
                let s = &r.settings;
                self.form = Form {
                    key: r.key.clone().unwrap_or_else(|| s.factor.clone()),
                    name: s.factor.clone(),
                    low: s.low.to_string(),
                    high: s.high.to_string(),
                    target: s.target_deg.to_string(),
                    target_sd: s.target_sd_deg.to_string(),
                    target_n: s.target_tests.to_string(),
                    tolerance: s.tolerance.to_string(),
                    max_lifts: s.max_lifts.to_string(),
                    jobs: s.batch.to_string(),
                    validate: r
                        .validation
                        .as_ref()
                        .map_or(0, |v| v.angles_deg.len())
                        .to_string(),
                };
                self.out = dir.to_path_buf();
                self.settings = Some(s.clone());
                self.rounds = r.rounds.clone();
                self.lifts = lifts;
                self.report = Some(r);
                self.curve_lifts = usize::MAX;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn start(&mut self, preset: &LoadedPreset, resume: bool, ctx: Option<egui::Context>) {
        self.error = None;
        self.report = None;
        self.rounds.clear();
        let (settings, key, jobs, validate) = match self.settings() {
            Ok(v) => v,
            Err(e) => {
                self.error = Some(e);
                return;
            }
        };
        let sim = match PresetLift::new(preset.clone(), &key, settings.low, settings.high) {
            Ok(s) => s,
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        let runs = self.out.join("runs.csv");
        self.lifts = match read_lifts(&runs, &settings.factor) {
            Ok(l) => l,
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        if !self.lifts.is_empty() && !resume {
            self.error = Some(format!(
                "{} already holds {} lifts: Resume carries that calibration on, or choose another folder",
                runs.display(),
                self.lifts.len()
            ));
            return;
        }
        self.settings = Some(settings.clone());
        let out = self.out.clone();
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        self.job = Some(Job::spawn("repose-calibrate", ctx, move |jc| {
            let options = RunOptions {
                jobs,
                threads_per_job: (cores / jobs).max(1),
                resume,
                validate,
                key: Some(key),
                cancel: Some(&jc.cancel),
            };
            let outcome = run_calibration(&settings, &sim, &out, &options, &|e| match e {
                CalibrationEvent::Finished(r) => {
                    jc.send(Event::Lift(r));
                }
                CalibrationEvent::Round(f) => {
                    jc.send(Event::Round(f));
                }
                CalibrationEvent::Started { .. } | CalibrationEvent::Validated(_) => {}
            });
            jc.send(Event::Done(Box::new(outcome.map_err(|e| e.to_string()))));
        }));
    }

    /// Shows the view over the app's preset (or why it cannot run).
    fn show(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        let preset = wb.runnable_preset();
        egui::ScrollArea::vertical().show(ui, |ui| {
            self.form_ui(ui, &preset, wb.repaint.clone());
            if let Some(sets) = self.status_ui(ui) {
                wb.send(Command::ApplyToPreset {
                    from: View::Calibrate,
                    sets,
                });
            }
            self.plots_ui(ui);
        });
    }

    fn form_ui(
        &mut self,
        ui: &mut egui::Ui,
        preset: &Result<LoadedPreset, String>,
        ctx: Option<egui::Context>,
    ) {
        let running = self.running();
        let field = |ui: &mut egui::Ui, label: &str, text: &mut String, width: f32| {
            let l = ui.label(label);
            ui.add_enabled(
                !running,
                egui::TextEdit::singleline(text).desired_width(width),
            )
            .labelled_by(l.id);
        };
        let f = &mut self.form;
        ui.horizontal_wrapped(|ui| {
            field(ui, "factor key", &mut f.key, 260.0);
            field(ui, "name", &mut f.name, 40.0);
            field(ui, "low", &mut f.low, 60.0);
            field(ui, "high", &mut f.high, 60.0);
            field(ui, "tolerance ±", &mut f.tolerance, 60.0);
        });
        ui.horizontal_wrapped(|ui| {
            field(ui, "target angle (°)", &mut f.target, 60.0);
            field(ui, "target SD (°)", &mut f.target_sd, 50.0);
            field(ui, "real tests", &mut f.target_n, 40.0);
            field(ui, "lift budget", &mut f.max_lifts, 40.0);
            field(ui, "lifts at once", &mut f.jobs, 30.0);
            field(ui, "validation heaps", &mut f.validate, 30.0);
        });
        ui.horizontal_wrapped(|ui| {
            let l = ui.label("folder");
            let mut text = self.out.display().to_string();
            if ui
                .add_enabled(
                    !running,
                    egui::TextEdit::singleline(&mut text).desired_width(420.0),
                )
                .labelled_by(l.id)
                .changed()
            {
                self.out = PathBuf::from(text);
            }
            let start = super::run_button(
                ui,
                "Start calibration",
                "lifts of the loaded preset, placed round by round where they narrow the interval most, until it is within the tolerance",
                !running,
                preset,
            );
            if let Some(p) = start {
                self.start(&p.clone(), false, ctx.clone());
            }
            if preset.is_ok()
                && ui
                    .add_enabled(!running, egui::Button::new("Resume"))
                    .on_hover_text("carry on the calibration in the folder with the same settings")
                    .clicked()
                && let Ok(p) = preset
            {
                self.start(&p.clone(), true, ctx.clone());
            }
            if ui
                .add_enabled(!running, egui::Button::new("Open"))
                .on_hover_text("show the calibration in the folder (its settings, lifts and fits) without running anything")
                .clicked()
            {
                let dir = self.out.clone();
                self.open(&dir);
            }
            if running
                && ui
                    .button("Stop calibration")
                    .on_hover_text("stop the running lifts; the finished ones stay in runs.csv, Resume carries on")
                    .clicked()
                && let Some(job) = &self.job
            {
                job.cancel();
            }
        });
    }

    /// The calibration's state in words; returns the preset values to apply when Apply was clicked.
    fn status_ui(&mut self, ui: &mut egui::Ui) -> Option<Vec<(String, f64)>> {
        let error_colour = ui.visuals().error_fg_color;
        if let Some(e) = &self.error {
            ui.colored_label(error_colour, e);
        }
        let factor = self
            .settings
            .as_ref()
            .map_or("the factor".to_string(), |s| s.factor.clone());
        if self.running() {
            ui.label(format!(
                "running: {} lifts finished, {} rounds fitted",
                self.lifts.len(),
                self.rounds.len()
            ));
        }
        if let Some(r) = &self.report
            && let Some(words) = &r.stop_words
        {
            ui.heading(words);
        }
        if let Some(last) = self.rounds.last() {
            let interval = match (last.low, last.high) {
                (Some(a), Some(b)) => format!("95 % interval {a:.4} … {b:.4}"),
                _ => "the interval is still open".to_string(),
            };
            let value = last
                .solution
                .map_or("not reached".into(), |x| format!("{x:.4}"));
            ui.label(format!(
                "{factor} = {value}, {interval} (Fieller, the real tests' scatter counted), {} lifts, {} fit, slope {:.1}°/unit, heap SD {:.2}°",
                last.lifts, last.terms, last.slope_deg_per_unit, last.sigma_deg
            ));
            if let Some(share) = last.target_share {
                ui.label(format!(
                    "the real tests' scatter is {:.0} % of the interval's variance (at 90 % more lifts cannot help)",
                    100.0 * share
                ));
            }
        }
        if let Some(v) = self.report.as_ref().and_then(|r| r.validation.as_ref()) {
            ui.label(format!(
                "validation at {:.4}: {:.2}° over {} heaps, relative error {:.2} %",
                v.x,
                v.mean_deg,
                v.angles_deg.len(),
                100.0 * v.relative_error
            ));
        }
        let solution = self.rounds.last().and_then(|r| r.solution);
        let key = self.form.key.trim().to_string();
        let mut apply = None;
        ui.horizontal(|ui| {
            let can = solution.is_some() && !self.running();
            let b = ui
                .add_enabled(can, egui::Button::new("Apply to the preset"))
                .on_hover_text("write the solved value into the loaded preset");
            if !can {
                ui.label(if self.running() {
                    "(when the calibration has stopped)"
                } else {
                    "(no solved value yet)"
                });
            }
            if b.clicked()
                && let Some(x) = solution
            {
                apply = Some(vec![(key, x)]);
            }
            if let Some(a) = &self.applied {
                a.show(ui);
            }
        });
        apply
    }

    fn refresh_curve(&mut self) {
        if self.curve_lifts == self.lifts.len() {
            return;
        }
        self.curve_lifts = self.lifts.len();
        self.curve.clear();
        let Some(s) = &self.settings else { return };
        let obs: Vec<Observation> = self
            .lifts
            .iter()
            .map(|l| Observation {
                x: l.x,
                angle_deg: l.heap.summary.angle_deg,
            })
            .collect();
        if let Ok(f) = fit(s, &obs) {
            self.curve = (0..=60)
                .map(|i| {
                    let x = s.low + (s.high - s.low) * i as f64 / 60.0;
                    [x, f.regression.predict(&[x]).0]
                })
                .collect();
        }
    }

    fn plots_ui(&mut self, ui: &mut egui::Ui) {
        self.refresh_curve();
        let Some(s) = self.settings.clone() else {
            ui.label(
                "Fill in the factor, its range and the measured angle, then Start calibration.",
            );
            return;
        };
        let width = (ui.available_width() / 2.0 - 8.0).max(200.0);
        let height = (ui.available_height() - 20.0).clamp(220.0, 420.0);
        ui.horizontal_top(|ui| {
            ui.vertical(|ui| {
                ui.label(format!(
                    "{} round by round: solution and 95 % interval",
                    s.factor
                ));
                let shown = ui.scope(|ui| {
                    readable(Plot::new("calibrate-convergence"))
                        .width(width)
                        .height(height)
                        .legend(Legend::default().position(egui_plot::Corner::RightTop))
                        .x_axis_label("lifts")
                        .y_axis_label(s.factor.clone())
                        .show(ui, |p| {
                            let pts: Vec<[f64; 2]> = self
                                .rounds
                                .iter()
                                .filter_map(|r| r.solution.map(|x| [r.lifts as f64, x]))
                                .collect();
                            for r in &self.rounds {
                                if let (Some(a), Some(b)) = (r.low, r.high) {
                                    p.line(Line::new(
                                        "",
                                        PlotPoints::from(vec![
                                            [r.lifts as f64, a],
                                            [r.lifts as f64, b],
                                        ]),
                                    ));
                                }
                            }
                            p.points(Points::new("solution", pts.clone()).radius(4.0));
                            if let Some(x) = pts.last().map(|p| p[1]) {
                                p.hline(HLine::new("± tolerance", x + s.tolerance));
                                p.hline(HLine::new("± tolerance", x - s.tolerance));
                            }
                        })
                });
                let rounds = &self.rounds;
                plot_export::menu(
                    &shown.inner.response,
                    shown.response.rect,
                    "calibration-convergence",
                    &self.exports,
                    || {
                        let mut csv = String::from("lifts,solution,low,high\n");
                        let cell = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
                        for r in rounds {
                            csv.push_str(&format!(
                                "{},{},{},{}\n",
                                r.lifts,
                                cell(r.solution),
                                cell(r.low),
                                cell(r.high)
                            ));
                        }
                        csv
                    },
                );
            });
            ui.vertical(|ui| {
                ui.label("every lift, the fit and the target ± its SD");
                let shown = ui.scope(|ui| {
                    readable(Plot::new("calibrate-response"))
                        .width(width)
                        .height(height)
                        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
                        .x_axis_label(s.factor.clone())
                        .y_axis_label("angle of repose (°)")
                        .show(ui, |p| {
                            let pts: Vec<[f64; 2]> = self
                                .lifts
                                .iter()
                                .map(|l| [l.x, l.heap.summary.angle_deg])
                                .collect();
                            p.points(Points::new("lifts", pts).radius(3.0));
                            if !self.curve.is_empty() {
                                p.line(Line::new("fit", PlotPoints::from(self.curve.clone())));
                            }
                            p.hline(HLine::new("target", s.target_deg));
                            if s.target_sd_deg > 0.0 {
                                p.hline(HLine::new("target ± SD", s.target_deg + s.target_sd_deg));
                                p.hline(HLine::new("target ± SD", s.target_deg - s.target_sd_deg));
                            }
                        })
                });
                let lifts = &self.lifts;
                plot_export::menu(
                    &shown.inner.response,
                    shown.response.rect,
                    "calibration-lifts",
                    &self.exports,
                    || {
                        let mut csv = format!("run,{},angle_deg\n", s.factor);
                        for l in lifts {
                            csv.push_str(&format!(
                                "{},{},{}\n",
                                l.run, l.x, l.heap.summary.angle_deg
                            ));
                        }
                        csv
                    },
                );
            });
        });
        if let Some(m) = self.exports.get() {
            ui.label(m);
        }
    }
}

impl WorkbenchView for CalibrateView {
    fn poll(&mut self, _wb: &mut Workbench) {
        self.take_events();
    }

    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        self.show(ui, wb);
    }

    fn applied(&mut self, answer: Applied) {
        self.applied = Some(answer);
    }
}
