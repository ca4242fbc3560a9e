//! Design: factors and levels, the campaign with per-run progress, results, range analysis, regression,
//! the regression surface with the target iso-line, and the inverse solve. This file holds the view's
//! state and layout; `campaign.rs` runs the lifts, `analysis.rs` reads and analyses the runs (and
//! solves), `surface.rs` draws the fitted surface.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use eframe::egui::{self, Color32};
use egui_plot::{
    HLine, HoverPosition, Legend, Line, MarkerShape, Plot, PlotImage, PlotPoint, Points,
};

use super::app::View;
use super::jobs::Job;
use super::path_field::{PathField, Purpose};
use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};
use super::workbench::{Applied, Command, Workbench, WorkbenchView};
use crate::doe::analysis::{Analysis, Dataset};
use crate::doe::calibrate::{Request, SolveFor, Target, analyse, solve_into};
use crate::doe::design::DesignFile;
use crate::doe::effects::{fitted_and_residuals, main_effects};
use crate::doe::p_text;
use crate::doe::regression::TermSet;
use crate::doe::surface::{Surface, fitted_at, padded_extent};
use crate::experiment::campaign::{
    Campaign, CampaignError, CampaignEvent, RunRow, read_rows, rows_dataset, run_campaign,
};
use crate::experiment::preset::{LoadedPreset, TemplateFile};

mod analysis;
mod campaign;
mod surface;

/// What the campaign job sends.
pub enum DesignEvent {
    /// A run started.
    Started(usize, usize),
    /// A run finished.
    Finished(RunRow),
    /// The campaign ended.
    Done(Result<(), String>),
}

/// State of the view.
pub struct DesignView {
    /// The design being edited.
    pub design: Option<DesignFile>,
    /// Why the design text is refused.
    pub error: Option<String>,
    /// Levels as edited text per factor.
    pub levels_text: Vec<String>,
    /// The runs on screen (the paper's table, a loaded runs.csv, or this campaign's), with their
    /// points and replicates.
    pub runs: Dataset,
    /// The running campaign's finished rows (what `runs` shows while a campaign runs).
    campaign_rows: Vec<RunRow>,
    /// Runs started and not finished.
    pub running: Vec<(usize, usize)>,
    /// The analysis of `runs`.
    pub analysis: Option<Result<Analysis, String>>,
    /// How the last campaign ended (stopped, failed runs), if not plainly.
    pub campaign_message: Option<String>,
    /// Where `runs` come from (the paper's table, a runs.csv, this campaign): the analysis says it.
    pub rows_source: String,
    /// The runs file to load.
    pub runs_field: PathField,
    /// Regression terms.
    pub terms: TermSet,
    /// Factor solved for, and fixed values of the others.
    pub solve_for: usize,
    /// Fixed values for the inverse solve.
    pub fixed: BTreeMap<String, f64>,
    /// Result of the inverse solve.
    pub solution: Option<Result<String, String>>,
    /// The solved factor's value, when the solve succeeded.
    pub solved_value: Option<f64>,
    /// The surface's two factors.
    pub axes: (usize, usize),
    /// The real tests' standard deviation, degrees, and their number: the solved value's interval
    /// counts the target's own scatter (0: an exact target).
    pub target_sd_deg: f64,
    /// See [`DesignView::target_sd_deg`].
    pub target_tests: usize,
    /// Block the regression by replicate (common-seed campaigns).
    pub block_replicates: bool,
    /// The solved point as preset values (dotted key, value), when the solve succeeded.
    pub solved_sets: Option<Vec<(String, f64)>>,
    /// What the last Apply did.
    pub applied: Option<Applied>,
    /// What the last plot export did.
    exports: ExportMessage,
    job: Option<Job<DesignEvent>>,
    /// Where the campaign writes.
    pub out: PathBuf,
}

impl DesignView {
    /// A view over design text.
    pub fn new(text: &str) -> Self {
        let mut v = Self {
            design: None,
            error: None,
            levels_text: Vec::new(),
            runs: Dataset::default(),
            campaign_rows: Vec::new(),
            running: Vec::new(),
            analysis: None,
            campaign_message: None,
            rows_source: String::new(),
            runs_field: PathField::default(),
            terms: TermSet::Linear,
            solve_for: 0,
            fixed: BTreeMap::new(),
            solution: None,
            solved_value: None,
            axes: (0, 1),
            target_sd_deg: 0.0,
            target_tests: 1,
            block_replicates: false,
            solved_sets: None,
            applied: None,
            exports: ExportMessage::default(),
            job: None,
            out: default_campaign_dir(),
        };
        v.set_text(text);
        // Start from the paper's own results, so the analysis tables are there from the first look.
        v.load_paper_table3();
        v
    }

    fn set_text(&mut self, text: &str) {
        match DesignFile::parse(text, "design") {
            Ok(d) => {
                self.levels_text = d
                    .factors
                    .iter()
                    .map(|f| {
                        f.levels
                            .iter()
                            .map(|l| l.to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .collect();
                for f in &d.factors {
                    self.fixed
                        .entry(f.name.clone())
                        .or_insert(f.levels[f.levels.len() / 2]);
                }
                self.design = Some(d);
                self.error = None;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Shows the view.
    /// `preset` is the app's preset that a campaign runs (or why it cannot), `preset_name` its name.
    fn show(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        let (preset, preset_name) = (wb.runnable_preset(), wb.preset_name());
        let ctx = wb.repaint.clone();
        let design_text = &mut wb.state.design_text;
        let mut apply = None;
        egui::ScrollArea::vertical().show(ui, |ui| {
            self.factors_ui(ui, design_text);
            ui.horizontal(|ui| {
                if self.running() {
                    if ui
                        .button("Stop campaign")
                        .on_hover_text("stop the running lifts; the finished runs stay in runs.csv")
                        .clicked()
                        && let Some(j) = &self.job
                    {
                        j.cancel();
                    }
                    let total = self
                        .design
                        .as_ref()
                        .and_then(|d| d.points().ok().map(|p| p.len() * d.replicates.max(1)));
                    let now: Vec<String> = self
                        .running
                        .iter()
                        .map(|(i, r)| format!("run {i} replicate {r}"))
                        .collect();
                    ui.label(format!(
                        "{} of {} finished; running {}",
                        self.campaign_rows.len(),
                        total.map_or("?".to_string(), |t| t.to_string()),
                        now.join(", ")
                    ));
                } else if let Some(p) = super::run_button(
                    ui,
                    "Run campaign",
                    &format!(
                        "every run of the design on {}, into {}/runs.csv (resumes)",
                        preset_name,
                        self.out.display()
                    ),
                    self.design.is_some(),
                    &preset,
                ) {
                    self.start(design_text, p, ctx);
                }
                if ui
                    .button("Load paper Table 3")
                    .on_hover_text("the nine simulated angles the paper prints")
                    .clicked()
                {
                    self.load_paper_table3();
                }
                egui::ComboBox::from_label("terms")
                    .selected_text(format!("{:?}", self.terms))
                    .show_ui(ui, |ui| {
                        for t in [
                            TermSet::Linear,
                            TermSet::Interaction,
                            TermSet::Quadratic,
                            TermSet::Full,
                        ] {
                            if ui
                                .selectable_value(&mut self.terms, t, format!("{t:?}"))
                                .changed()
                            {
                                self.reanalyse();
                            }
                        }
                    });
            });
            ui.horizontal(|ui| {
                let l = ui.label("campaign folder");
                let mut text = self.out.display().to_string();
                if ui
                    .add_enabled(
                        !self.running(),
                        egui::TextEdit::singleline(&mut text).desired_width(480.0),
                    )
                    .on_hover_text("the design, its base preset and runs.csv go here; Run campaign carries on a campaign already in it")
                    .labelled_by(l.id)
                    .changed()
                {
                    self.out = PathBuf::from(text);
                }
            });
            if let Some(p) = self.runs_field.ui(
                ui,
                "runs file",
                "Load runs.csv",
                ("CSV", &["csv"]),
                Purpose::Open,
            ) {
                self.load_runs_csv(&p);
            }
            if let Some(m) = &self.campaign_message {
                ui.colored_label(ui.visuals().warn_fg_color, m);
            }
            ui.columns(2, |cols| {
                self.results_ui(&mut cols[0]);
                apply = self.solve_ui(&mut cols[1]);
            });
        });
        if let Some(sets) = apply {
            wb.send(Command::ApplyToPreset {
                from: View::Design,
                sets,
            });
        }
    }

    fn factors_ui(&mut self, ui: &mut egui::Ui, design_text: &mut String) {
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        let Some(d) = &mut self.design else { return };
        let mut changed = false;
        for (f, text) in d.factors.iter_mut().zip(self.levels_text.iter_mut()) {
            ui.horizontal(|ui| {
                ui.label(format!("factor {}", f.name));
                let l = ui.label("key");
                changed |= ui
                    .add(egui::TextEdit::singleline(&mut f.key).desired_width(300.0))
                    .labelled_by(l.id)
                    .changed();
                let l = ui.label("levels");
                if ui
                    .add(egui::TextEdit::singleline(text).desired_width(180.0))
                    .labelled_by(l.id)
                    .changed()
                {
                    let parsed: Result<Vec<f64>, _> =
                        text.split(',').map(|s| s.trim().parse::<f64>()).collect();
                    if let Ok(levels) = parsed {
                        f.levels = levels;
                        changed = true;
                    }
                }
            });
        }
        ui.horizontal(|ui| {
            egui::ComboBox::from_label("array")
                .selected_text(d.array.clone())
                .show_ui(ui, |ui| {
                    for a in ["full-factorial", "L4", "L9", "L16", "L27"] {
                        changed |= ui
                            .selectable_value(&mut d.array, a.to_string(), a)
                            .changed();
                    }
                });
            let l = ui.label("replicates");
            changed |= ui
                .add(egui::DragValue::new(&mut d.replicates).range(1..=50))
                .labelled_by(l.id)
                .changed();
            let l = ui
                .label("target θ (°)")
                .on_hover_text("the measured angle of the real test (paper: 31.47°)");
            changed |= ui
                .add(
                    egui::DragValue::new(&mut d.target_angle_deg)
                        .range(1.0..=80.0)
                        .speed(0.01),
                )
                .labelled_by(l.id)
                .changed();
            match d.points() {
                Ok(p) => ui.label(format!(
                    "{} design points × {} = {} runs",
                    p.len(),
                    d.replicates,
                    p.len() * d.replicates
                )),
                Err(e) => ui.colored_label(ui.visuals().error_fg_color, e.to_string()),
            };
        });
        if changed {
            if let Ok(t) = toml::to_string(&*d) {
                *design_text = t;
            }
            self.reanalyse();
        }
    }
}

/// The runs table's and the points table's height before they scroll, points.
const RUNS_TABLE_HEIGHT: f32 = 220.0;

/// The space left above a plot's data for its legend, as a fraction of the data's span.
const LEGEND_HEADROOM: f64 = 0.45;

/// The name of the base preset inside an app campaign's folder.
const BASE_PRESET_FILE: &str = "preset.toml";

/// Where the app's campaigns go unless changed: the app's data folder, never the working directory.
fn default_campaign_dir() -> PathBuf {
    eframe::storage_dir("Repose")
        .unwrap_or_else(std::env::temp_dir)
        .join("campaign")
}

impl WorkbenchView for DesignView {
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
