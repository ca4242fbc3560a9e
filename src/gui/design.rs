//! Design: factors and levels, the campaign with per-run progress, results, range analysis, regression,
//! the regression surface with the target iso-line, and the inverse solve.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use eframe::egui::{self, Color32};
use egui_plot::{
    HLine, HoverPosition, Legend, Line, MarkerShape, Plot, PlotImage, PlotPoint, Points,
};

use super::jobs::Job;
use super::path_field::{PathField, Purpose};
use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};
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
    /// Finished runs.
    pub rows: Vec<RunRow>,
    /// Runs started and not finished.
    pub running: Vec<(usize, usize)>,
    /// The analysis of `rows`.
    pub analysis: Option<Result<Analysis, String>>,
    /// How the last campaign ended (stopped, failed runs), if not plainly.
    pub campaign_message: Option<String>,
    /// Where `rows` come from (the paper's table, a runs.csv, this campaign): the analysis says it.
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
    /// Preset values the user asked to apply; the app takes them.
    pub pending_apply: Option<Vec<(String, f64)>>,
    /// What the last apply did.
    pub apply_message: Option<String>,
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
            rows: Vec::new(),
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
            pending_apply: None,
            apply_message: None,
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

    /// Loads finished runs from a CSV file (a campaign's runs.csv) and analyses them.
    pub fn load_runs_csv(&mut self, path: &Path) {
        match std::fs::read_to_string(path) {
            Ok(text) => self.load_runs_text(&text, &path.display().to_string()),
            Err(e) => self.analysis = Some(Err(format!("{}: {e}", path.display()))),
        }
    }

    /// Loads the paper's Table 3 (built in) and analyses it.
    pub fn load_paper_table3(&mut self) {
        self.load_runs_text(
            include_str!("../../presets/paper-table3.csv"),
            "paper Table 3",
        );
    }

    /// Loads finished runs from CSV text and analyses them.
    pub fn load_runs_text(&mut self, text: &str, name: &str) {
        let Some(d) = &self.design else { return };
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        match Dataset::from_csv_text(text, name, "angle_deg", Some(&names)) {
            Ok(data) => {
                let (runs, replicates) = run_and_replicate_columns(text);
                self.rows_source = name.to_string();
                self.rows = (0..data.response.len())
                    .map(|i| RunRow {
                        index: runs.get(i).copied().unwrap_or(i + 1),
                        replicate: replicates.get(i).copied().unwrap_or(1),
                        factors: names
                            .iter()
                            .cloned()
                            .zip(data.columns.iter().map(|c| c[i]))
                            .collect(),
                        angle_deg: data.response[i],
                        flank_sd_deg: f64::NAN,
                        paper_views_angle_deg: f64::NAN,
                        flanks_deg: Vec::new(),
                        seed: 0,
                        final_mean_omega_rad_s: f64::NAN,
                    })
                    .collect();
                self.reanalyse();
            }
            Err(e) => self.analysis = Some(Err(e.to_string())),
        }
    }

    /// Recomputes the analysis from the rows (none below three: too few for the regression).
    pub fn reanalyse(&mut self) {
        let Some(d) = &self.design else { return };
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        if self.rows.len() < 3 {
            self.analysis = None;
            self.solution = None;
            return;
        }
        let data = rows_dataset(&names, &self.rows);
        let blocks: Option<Vec<usize>> = self
            .block_replicates
            .then(|| self.rows.iter().map(|r| r.replicate).collect());
        let solve = names.get(self.solve_for).map(|name| SolveFor {
            factor: name.clone(),
            fixed: self
                .fixed
                .iter()
                .filter(|(k, _)| *k != name && names.contains(k))
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
        });
        let request = Request {
            target: Target {
                angle_deg: d.target_angle_deg,
                sd_deg: self.target_sd_deg,
                tests: self.target_tests,
            },
            terms: self.terms,
            blocks: blocks.as_deref(),
            solve,
        };
        // The analysis shows even when the solve fails, so the two steps are taken one after the other.
        let mut analysis = analyse(&data, &request);
        let previous = self.solved_value;
        self.solution = None;
        self.solved_value = None;
        self.solved_sets = None;
        if let (Ok(a), Some(s)) = (&mut analysis, &request.solve) {
            let name = &s.factor;
            let at: Vec<String> = s.fixed.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let solved = solve_into(a, &data, &request).and_then(|()| {
                match (&a.solution, &a.solution_interval) {
                    (Some(s), Some(i)) => Ok((s.clone(), i.clone())),
                    _ => Err(crate::doe::DoeError::BadInput("no solution".into())),
                }
            });
            self.solved_value = solved.as_ref().ok().map(|(s, _)| s[name]);
            self.solved_sets = solved.as_ref().ok().map(|(s, _)| {
                d.factors
                    .iter()
                    .filter_map(|f| s.get(&f.name).map(|v| (f.key.clone(), *v)))
                    .collect()
            });
            self.solution = Some(
                solved
                    .map(|(s, i)| {
                        let end = |x: f64| {
                            if x.is_finite() {
                                format!("{x:.4}")
                            } else {
                                "open".to_string()
                            }
                        };
                        format!(
                            "{name} = {:.4} (95 % interval {} … {}, with the target's SE {:.2}°) at {}",
                            s[name],
                            end(i.low),
                            end(i.high),
                            i.target_se_deg,
                            if at.is_empty() {
                                "—".to_string()
                            } else {
                                at.join(", ")
                            }
                        )
                    })
                    .map_err(|e| e.to_string()),
            );
        }
        self.analysis = Some(analysis.map_err(|e| e.to_string()));
        if self.solved_value != previous {
            // "Applied …" spoke of the solution before this one.
            self.apply_message = None;
        }
    }

    /// Whether a campaign is running.
    pub fn running(&self) -> bool {
        self.job.as_ref().is_some_and(Job::running)
    }

    /// Takes the campaign's events.
    pub fn poll(&mut self) {
        let Some(job) = &self.job else { return };
        let mut changed = false;
        for e in job.drain() {
            match e {
                DesignEvent::Started(i, r) => self.running.push((i, r)),
                DesignEvent::Finished(row) => {
                    self.running.retain(|x| *x != (row.index, row.replicate));
                    self.rows
                        .retain(|r| !(r.index == row.index && r.replicate == row.replicate));
                    self.rows.push(row);
                    self.rows.sort_by_key(|r| (r.index, r.replicate));
                    changed = true;
                }
                DesignEvent::Done(r) => {
                    self.running.clear();
                    self.campaign_message = r.err();
                }
            }
        }
        let finished = !job.running();
        if changed {
            self.reanalyse();
        }
        if finished {
            self.job = None;
        }
    }

    /// Runs the design on the app's preset: the preset (and its template file, if it has one) is
    /// written beside the design into the campaign folder, so that the folder is the whole campaign and
    /// `repose doe --design DIR/design.toml --resume` carries it on.
    fn start(&mut self, design_text: &str, preset: &LoadedPreset, ctx: Option<egui::Context>) {
        let path = self.out.join("design.toml");
        let text = design_text.to_string();
        let out = self.out.clone();
        let preset = preset.clone();
        self.rows.clear();
        self.analysis = None;
        self.solution = None;
        self.rows_source = format!("this campaign ({})", out.display());
        self.campaign_message = None;
        self.job = Some(Job::spawn("repose-campaign", ctx, move |jc| {
            let result = (|| -> Result<(), String> {
                std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
                write_base_preset(&preset, &out)?;
                let mut d: DesignFile = toml::from_str(&text).map_err(|e| e.to_string())?;
                d.base_preset = BASE_PRESET_FILE.to_string();
                let body = toml::to_string(&d).map_err(|e| e.to_string())?;
                crate::fsutil::atomic_write(&path, body.as_bytes()).map_err(|e| e.to_string())?;
                let c = Campaign::load(&path).map_err(|e| e.to_string())?;
                // A campaign run again carries on: the runs it already has are shown first.
                for r in read_rows(&out.join("runs.csv"), &c).map_err(|e| e.to_string())? {
                    jc.send(DesignEvent::Finished(r));
                }
                let threads = std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1);
                let jobs = threads.saturating_sub(1).max(1);
                run_campaign(&c, &out, jobs, 1, true, None, Some(&jc.cancel), &|e| {
                    match e {
                        CampaignEvent::Started(run) => {
                            jc.send(DesignEvent::Started(run.point, run.replicate))
                        }
                        CampaignEvent::Finished(r) => jc.send(DesignEvent::Finished(r)),
                        // The campaign's final error says how many failed and why.
                        CampaignEvent::Failed { .. } => true,
                    };
                })
                .map(|_| ())
                .map_err(|e| match e {
                    CampaignError::Stopped { finished, total } => format!(
                        "stopped on request with {finished} of {total} runs finished; they are kept in {}, and Run campaign carries on from them",
                        out.join("runs.csv").display()
                    ),
                    other => other.to_string(),
                })
            })();
            jc.send(DesignEvent::Done(result));
        }));
    }

    /// Shows the view.
    /// `preset` is the app's preset that a campaign runs (or why it cannot), `preset_name` its name.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        design_text: &mut String,
        preset: &Result<LoadedPreset, String>,
        preset_name: &str,
        ctx: Option<egui::Context>,
    ) {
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
                        self.rows.len(),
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
                    preset,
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
                self.solve_ui(&mut cols[1]);
            });
        });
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

    /// The runs on screen, one row each.
    fn runs_table(&self, ui: &mut egui::Ui, d: &DesignFile) {
        egui::Grid::new("runs").striped(true).show(ui, |ui| {
            ui.label("run");
            ui.label("rep");
            for f in &d.factors {
                ui.label(&f.name);
            }
            ui.label("θ (°)");
            ui.label("error (%)");
            ui.end_row();
            for r in &self.rows {
                ui.label(r.index.to_string());
                ui.label(r.replicate.to_string());
                for f in &d.factors {
                    ui.label(format!(
                        "{}",
                        r.factors.get(&f.name).copied().unwrap_or(f64::NAN)
                    ));
                }
                ui.label(format!("{:.2}", r.angle_deg));
                ui.label(format!(
                    "{:.2}",
                    (r.angle_deg - d.target_angle_deg).abs() / d.target_angle_deg * 100.0
                ));
                ui.end_row();
            }
        });
    }

    /// The design points' means ± SD of their replicates, the pure error and the lack of fit, as
    /// `repose analyze` prints them.
    fn points_ui(ui: &mut egui::Ui, a: &Analysis, names: &[String]) {
        if !a.points.iter().any(|p| p.n > 1) {
            return;
        }
        egui::CollapsingHeader::new(format!(
            "Design points ({}), mean ± SD of the replicates",
            a.points.len()
        ))
        .default_open(false)
        .show(ui, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("points-table")
                .max_height(RUNS_TABLE_HEIGHT)
                .show(ui, |ui| {
                    egui::Grid::new("points").striped(true).show(ui, |ui| {
                        for n in names {
                            ui.label(n);
                        }
                        for h in ["n", "mean θ (°)", "SD (°)"] {
                            ui.label(h);
                        }
                        ui.end_row();
                        for p in &a.points {
                            for v in &p.values {
                                ui.label(format!("{v}"));
                            }
                            ui.label(p.n.to_string());
                            ui.label(format!("{:.2}", p.mean));
                            ui.label(if p.sd.is_finite() {
                                format!("{:.2}", p.sd)
                            } else {
                                "–".to_string()
                            });
                            ui.end_row();
                        }
                    });
                });
        });
        if let Some(l) = &a.lack_of_fit {
            ui.label(format!(
                "pure error SD {:.2}° ({} df): the scatter of one run; lack of fit F = {:.2} ({}, {} df), p = {}{}",
                l.sd_pure_error,
                l.df_pure_error,
                l.f,
                l.df_lack_of_fit,
                l.df_pure_error,
                p_text(l.p),
                if l.p < 0.05 {
                    ": the terms miss a curve in the data, try more terms"
                } else {
                    ": the terms fit within the noise"
                }
            ));
        }
    }

    fn results_ui(&mut self, ui: &mut egui::Ui) {
        let Some(d) = self.design.clone() else { return };
        ui.label(format!(
            "Runs and analysis of: {} ({} runs{})",
            self.rows_source,
            self.rows.len(),
            if self.rows.len() < 3 {
                "; the analysis needs 3"
            } else {
                ""
            }
        ));
        if !self.rows.is_empty() {
            // A long campaign's table stays in its own scrolled box, so the analysis below it shows with
            // the plots beside it.
            egui::CollapsingHeader::new(format!("Runs ({})", self.rows.len()))
                .default_open(true)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .id_salt("runs-table")
                        .max_height(RUNS_TABLE_HEIGHT)
                        .show(ui, |ui| self.runs_table(ui, &d));
                });
        }
        let Some(analysis) = &self.analysis else {
            return;
        };
        let a = match analysis {
            Ok(a) => a.clone(),
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e);
                return;
            }
        };
        ui.heading("Range analysis")
            .on_hover_text("on the percent error against the target, as Table 3");
        egui::Grid::new("range").striped(true).show(ui, |ui| {
            ui.label("");
            for name in a.range_analysis.keys() {
                ui.label(name);
            }
            ui.end_row();
            let levels = a
                .range_analysis
                .values()
                .map(|r| r.levels.len())
                .max()
                .unwrap_or(0);
            for (label, pick) in [("K", 0), ("k", 1)] {
                for l in 0..levels {
                    ui.label(format!("{label}{}", l + 1));
                    for r in a.range_analysis.values() {
                        let v = if pick == 0 { r.K.get(l) } else { r.k.get(l) };
                        ui.label(v.map_or(String::new(), |v| format!("{v:.2}")));
                    }
                    ui.end_row();
                }
            }
            ui.label("R");
            for r in a.range_analysis.values() {
                ui.label(format!("{:.2}", r.R));
            }
            ui.end_row();
            ui.label("optimal");
            for (n, r) in &a.range_analysis {
                ui.label(format!("{n}{} ({})", r.optimal_level, r.optimal_value));
            }
            ui.end_row();
        });
        let g = &a.regression;
        ui.heading(format!(
            "Regression: R² = {:.3}, adjusted {:.3}, F = {:.2} (p = {})",
            g.r2,
            g.adj_r2,
            g.f,
            p_text(g.f_p)
        ));
        egui::Grid::new("regression").striped(true).show(ui, |ui| {
            for h in ["term", "coefficient", "std. error", "t", "p"] {
                ui.label(h);
            }
            ui.end_row();
            for t in &g.terms {
                ui.label(&t.name);
                ui.label(format!("{:.4}", t.coef));
                ui.label(format!("{:.4}", t.std_err));
                ui.label(format!("{:.3}", t.t));
                // Significant terms stand out in either theme; the rest recede.
                let sig = if t.p < 0.05 {
                    if ui.visuals().dark_mode {
                        Color32::LIGHT_GREEN
                    } else {
                        Color32::DARK_GREEN
                    }
                } else {
                    ui.visuals().weak_text_color()
                };
                ui.colored_label(sig, p_text(t.p));
                ui.end_row();
            }
        });
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        Self::points_ui(ui, &a, &names);
    }

    fn solve_ui(&mut self, ui: &mut egui::Ui) {
        let Some(d) = self.design.clone() else { return };
        let Some(Ok(a)) = self.analysis.clone() else {
            return;
        };
        ui.heading("Inverse solve");
        ui.horizontal(|ui| {
            let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
            let mut changed = false;
            egui::ComboBox::from_label("solve for")
                .selected_text(names.get(self.solve_for).cloned().unwrap_or_default())
                .show_ui(ui, |ui| {
                    for (k, n) in names.iter().enumerate() {
                        changed |= ui.selectable_value(&mut self.solve_for, k, n).changed();
                    }
                });
            for (k, n) in names.iter().enumerate() {
                if k == self.solve_for {
                    continue;
                }
                let l = ui.label(format!("{n} ="));
                let v = self.fixed.entry(n.clone()).or_insert(0.03);
                changed |= ui
                    .add(egui::DragValue::new(v).speed(0.001).max_decimals(4))
                    .labelled_by(l.id)
                    .changed();
            }
            if changed {
                self.reanalyse();
            }
        });
        ui.horizontal(|ui| {
            let mut changed = false;
            let l = ui.label("real tests: SD").on_hover_text(
                "the scatter of the measured angle: its standard error SD/√n widens the solved value's interval",
            );
            changed |= ui
                .add(
                    egui::DragValue::new(&mut self.target_sd_deg)
                        .range(0.0..=45.0)
                        .speed(0.05)
                        .suffix("°"),
                )
                .labelled_by(l.id)
                .changed();
            let l = ui.label("over");
            changed |= ui
                .add(
                    egui::DragValue::new(&mut self.target_tests)
                        .range(1..=1000)
                        .suffix(" tests"),
                )
                .labelled_by(l.id)
                .changed();
            let replicated = self.rows.iter().any(|r| r.replicate > 1);
            changed |= ui
                .add_enabled(
                    replicated,
                    egui::Checkbox::new(&mut self.block_replicates, "block by replicate"),
                )
                .on_hover_text("with common seeds, replicate r of every point shares its fill")
                .on_disabled_hover_text("the runs on screen have one replicate a point")
                .changed();
            if changed {
                self.reanalyse();
            }
        });
        match &self.solution {
            Some(Ok(s)) => {
                ui.horizontal_wrapped(|ui| {
                    ui.label(s);
                    if let Some(sets) = &self.solved_sets {
                        let what: Vec<String> =
                            sets.iter().map(|(k, v)| format!("{k} = {v:.4}")).collect();
                        if ui
                            .button("Apply to the preset")
                            .on_hover_text(format!("set {}", what.join(", ")))
                            .clicked()
                        {
                            self.pending_apply = Some(sets.clone());
                        }
                    }
                });
                if let Some(m) = &self.apply_message {
                    ui.label(m);
                }
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            None => {}
        }
        if d.factors.len() >= 2 {
            self.surface_ui(ui, &a, &d);
        }
        self.effects_ui(ui, &a, &d);
    }

    /// The main effects (mean angle at each level of each factor, ± the SD of its runs) and the residuals
    /// against the fitted angle, for the runs on screen.
    fn effects_ui(&self, ui: &mut egui::Ui, a: &Analysis, d: &DesignFile) {
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        let data = rows_dataset(&names, &self.rows);
        let effects = main_effects(&data);
        let residuals = fitted_and_residuals(&data, &a.regression);
        let width = ((ui.available_width() - ui.spacing().item_spacing.x) / 2.0).max(200.0);
        let height = (0.7 * width).clamp(200.0, 380.0);
        let (lo, hi) = effects
            .iter()
            .flatten()
            .map(|l| (l.mean - l.sd.max(0.0), l.mean + l.sd.max(0.0)))
            .chain([(d.target_angle_deg, d.target_angle_deg)])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (l, h)| {
                (a.min(l), b.max(h))
            });
        let (r_lo, r_hi) = residuals
            .iter()
            .fold((0.0f64, 0.0f64), |(a, b), r| (a.min(r[1]), b.max(r[1])));
        ui.horizontal(|ui| {
            let shown = ui.scope(|ui| {
                readable(Plot::new("main-effects"))
                    .width(width)
                    .height(height)
                    .legend(Legend::default().position(egui_plot::Corner::LeftTop))
                    // Room above the data for the legend, so it covers no point.
                    .include_y(hi + LEGEND_HEADROOM * (hi - lo).max(1.0))
                    .include_y(lo)
                    .x_axis_label("factor level")
                    .y_axis_label("mean θ (°)")
                    .allow_scroll(false)
                    .show(ui, |p| {
                        for (k, (name, levels)) in names.iter().zip(&effects).enumerate() {
                            // One colour per factor for its line, points and SD bars (one legend entry).
                            let colour = FACTOR_COLOURS[k % FACTOR_COLOURS.len()];
                            let means: Vec<[f64; 2]> =
                                levels.iter().map(|l| [l.level, l.mean]).collect();
                            p.line(Line::new(name.as_str(), means.clone()).color(colour));
                            p.points(Points::new(name.as_str(), means).radius(4.0).color(colour));
                            for l in levels.iter().filter(|l| l.sd.is_finite()) {
                                p.line(
                                    Line::new(
                                        name.as_str(),
                                        vec![[l.level, l.mean - l.sd], [l.level, l.mean + l.sd]],
                                    )
                                    .color(colour),
                                );
                            }
                        }
                        p.hline(HLine::new("target θ", d.target_angle_deg));
                    })
            });
            let plot = shown.inner;
            plot_export::menu(
                &plot.response,
                shown.response.rect,
                "main-effects",
                &self.exports,
                || {
                    let mut csv = String::from("factor,level,runs,mean_angle_deg,sd_deg\n");
                    for (name, levels) in names.iter().zip(&effects) {
                        for l in levels {
                            csv.push_str(&format!(
                                "{name},{},{},{},{}\n",
                                l.level, l.n, l.mean, l.sd
                            ));
                        }
                    }
                    csv
                },
            );
            let shown = ui.scope(|ui| {
                readable(Plot::new("residuals"))
                    .width(width)
                    .height(height)
                    .legend(Legend::default().position(egui_plot::Corner::LeftTop))
                    .include_y(r_hi + LEGEND_HEADROOM * (r_hi - r_lo).max(1.0))
                    .include_y(r_lo)
                    .x_axis_label("fitted θ (°)")
                    .y_axis_label("observed − fitted (°)")
                    .allow_scroll(false)
                    .show(ui, |p| {
                        p.points(Points::new("runs", residuals.clone()).radius(4.0));
                        p.hline(HLine::new("zero", 0.0));
                    })
            });
            let plot = shown.inner;
            plot_export::menu(
                &plot.response,
                shown.response.rect,
                "residuals",
                &self.exports,
                || {
                    plot_export::csv_of(
                        &["fitted_deg", "residual_deg"],
                        residuals.iter().map(|r| r.to_vec()),
                    )
                },
            );
        });
        if let Some(m) = self.exports.get() {
            ui.label(m);
        }
    }

    /// The fitted angle over two factors (others at their fixed values) as a heat map with a colour bar,
    /// the target's iso-line, the runs and the solved point, in egui_plot (axes, ticks, hover read-out).
    /// The extent follows the runs on screen.
    fn surface_ui(&mut self, ui: &mut egui::Ui, a: &Analysis, d: &DesignFile) {
        let (ia, ib) = self.axes;
        if ia >= d.factors.len() || ib >= d.factors.len() || ia == ib {
            self.axes = (0, 1);
            return;
        }
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        let (na, nb) = (&names[ia], &names[ib]);
        let extent = |k: usize| {
            let name = &names[k];
            padded_extent(
                self.rows
                    .iter()
                    .filter_map(|r| r.factors.get(name).copied()),
            )
            .or_else(|| padded_extent(d.factors[k].levels.iter().copied()))
            .unwrap_or((0.0, 1.0))
        };
        let surface = Surface::fitted(
            &a.regression,
            &names,
            ia,
            ib,
            extent(ia),
            extent(ib),
            &self.fixed,
            SURFACE_CELLS,
        );
        ui.heading(format!("Fitted θ over {na} and {nb}"));
        // The key in words rather than a legend: in a factorial every corner of the plot holds a run.
        ui.label(format!(
            "white line: the target {:.2}° · black dots: the runs · yellow diamond: the solution · hover for the fitted θ",
            d.target_angle_deg
        ));
        let (lo, hi) = surface.range;
        let texture = surface_texture(ui.ctx(), &surface);
        let colour_bar = colour_bar_texture(ui.ctx());
        let regression = a.regression.clone();
        let fixed = self.fixed.clone();
        let hover_names = names.clone();
        let (label_a, label_b) = (na.clone(), nb.clone());
        let value_at =
            move |u: f64, v: f64| fitted_at(&regression, &hover_names, (ia, u), (ib, v), &fixed);
        let solved = self.solved_point(&names, ia, ib);
        let bar_width = 70.0;
        let width = (ui.available_width() - bar_width - 2.0 * ui.spacing().item_spacing.x)
            .clamp(240.0, 900.0);
        let height = (0.72 * width).clamp(200.0, 520.0);
        let exports = &self.exports;
        let grid = &surface;
        ui.horizontal(|ui| {
            let shown = ui.scope(|ui| {
                readable(Plot::new("surface"))
                    .width(width)
                    .height(height)
                    .x_axis_label(na.as_str())
                    .y_axis_label(nb.as_str())
                    .allow_drag(false)
                    .allow_scroll(false)
                    .label_formatter(move |hover| {
                        let p = match hover {
                            HoverPosition::NearDataPoint { position, .. }
                            | HoverPosition::Elsewhere { position } => *position,
                        };
                        Some(format!(
                            "{label_a} {:.4}, {label_b} {:.4}\nfitted θ {:.2}°",
                            p.x,
                            p.y,
                            value_at(p.x, p.y)
                        ))
                    })
                    .show(ui, |p| {
                        let (cx, cy) = (
                            0.5 * (surface.x.0 + surface.x.1),
                            0.5 * (surface.y.0 + surface.y.1),
                        );
                        let size = egui::vec2(
                            (surface.x.1 - surface.x.0) as f32,
                            (surface.y.1 - surface.y.0) as f32,
                        );
                        p.image(PlotImage::new(
                            "fitted θ",
                            texture.id(),
                            PlotPoint::new(cx, cy),
                            size,
                        ));
                        // One legend entry: egui_plot groups items of the same name.
                        for [a, b] in surface.iso_line(d.target_angle_deg) {
                            p.line(
                                Line::new("target θ", vec![a, b])
                                    .color(Color32::WHITE)
                                    .width(2.0),
                            );
                        }
                        let runs: Vec<[f64; 2]> = self
                            .rows
                            .iter()
                            .filter_map(|r| Some([*r.factors.get(na)?, *r.factors.get(nb)?]))
                            .collect();
                        p.points(
                            Points::new("runs", runs)
                                .radius(4.0)
                                .color(Color32::BLACK)
                                .shape(MarkerShape::Circle),
                        );
                        if let Some(at) = solved {
                            p.points(
                                Points::new("solved", vec![at])
                                    .radius(7.0)
                                    .color(Color32::YELLOW)
                                    .shape(MarkerShape::Diamond),
                            );
                        }
                    })
            });
            plot_export::menu(
                &shown.inner.response,
                shown.response.rect,
                "fitted-surface",
                exports,
                || {
                    let n = grid.n.max(1) as f64;
                    let mut csv = format!("{na},{nb},fitted_angle_deg\n");
                    for (j, row) in grid.values.iter().enumerate() {
                        for (i, v) in row.iter().enumerate() {
                            let x = grid.x.0 + (grid.x.1 - grid.x.0) * i as f64 / n;
                            let y = grid.y.0 + (grid.y.1 - grid.y.0) * j as f64 / n;
                            csv.push_str(&format!("{x},{y},{v}\n"));
                        }
                    }
                    csv
                },
            );
            readable(Plot::new("surface-colour-bar"))
                .width(bar_width)
                .height(height)
                .show_x(false)
                .y_axis_label("θ (°)")
                .allow_drag(false)
                .allow_scroll(false)
                .allow_zoom(false)
                .show_axes([false, true])
                .include_y(lo)
                .include_y(hi)
                .show(ui, |p| {
                    p.image(PlotImage::new(
                        "colour scale",
                        colour_bar.id(),
                        PlotPoint::new(0.5, 0.5 * (lo + hi)),
                        egui::vec2(1.0, (hi - lo).max(1e-9) as f32),
                    ));
                });
        });
    }

    /// The solved value as a point on the surface's axes, when the solved factor is one of them and the
    /// other is held at its fixed value.
    fn solved_point(&self, names: &[String], ia: usize, ib: usize) -> Option<[f64; 2]> {
        let value = self.solved_value?;
        let other = |k: usize| self.fixed.get(&names[k]).copied();
        match self.solve_for {
            k if k == ia => Some([value, other(ib)?]),
            k if k == ib => Some([other(ia)?, value]),
            _ => None,
        }
    }
}

/// The factors' colours in the main-effects plot.
const FACTOR_COLOURS: [Color32; 4] = [
    Color32::from_rgb(230, 140, 40),
    Color32::from_rgb(80, 160, 230),
    Color32::from_rgb(120, 200, 100),
    Color32::from_rgb(200, 100, 200),
];

/// Cells per side of the fitted surface.
const SURFACE_CELLS: usize = 60;

/// The colour of a value at fraction `t` (0 = lowest, 1 = highest) of the range: blue to red through a
/// The runs table's and the points table's height before they scroll, points.
const RUNS_TABLE_HEIGHT: f32 = 220.0;

/// The space left above a plot's data for its legend, as a fraction of the data's span.
const LEGEND_HEADROOM: f64 = 0.45;

/// muted green, readable beside the white iso-line and the black run markers.
fn scale_colour(t: f64) -> Color32 {
    let t = t.clamp(0.0, 1.0);
    Color32::from_rgb(
        (40.0 + 215.0 * t) as u8,
        (60.0 + 100.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (220.0 * (1.0 - t) + 20.0) as u8,
    )
}

/// The surface as a texture, its first row at the top (highest y).
fn surface_texture(ctx: &egui::Context, s: &Surface) -> egui::TextureHandle {
    let n = s.n + 1;
    let (lo, hi) = s.range;
    let pixels: Vec<Color32> = (0..n)
        .rev()
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .map(|(i, j)| scale_colour((s.values[j][i] - lo) / (hi - lo).max(1e-12)))
        .collect();
    let image = egui::ColorImage::new([n, n], pixels);
    ctx.load_texture("design-surface", image, egui::TextureOptions::LINEAR)
}

/// The colour bar's gradient, highest value at the top.
fn colour_bar_texture(ctx: &egui::Context) -> egui::TextureHandle {
    let n = 64;
    let pixels: Vec<Color32> = (0..n)
        .rev()
        .map(|k| scale_colour(k as f64 / (n - 1) as f64))
        .collect();
    let image = egui::ColorImage::new([1, n], pixels);
    ctx.load_texture("design-colour-bar", image, egui::TextureOptions::LINEAR)
}

/// The name of the base preset inside an app campaign's folder.
const BASE_PRESET_FILE: &str = "preset.toml";

/// Where the app's campaigns go unless changed: the app's data folder, never the working directory.
fn default_campaign_dir() -> PathBuf {
    eframe::storage_dir("Repose")
        .unwrap_or_else(std::env::temp_dir)
        .join("campaign")
}

/// Writes `preset` as the campaign's base preset into `dir`, with its template file beside it when the
/// template is a file (a built-in one needs none).
fn write_base_preset(preset: &LoadedPreset, dir: &Path) -> Result<(), String> {
    let text = toml::to_string_pretty(&preset.preset).map_err(|e| e.to_string())?;
    crate::fsutil::atomic_write(&dir.join(BASE_PRESET_FILE), text.as_bytes())
        .map_err(|e| e.to_string())?;
    let name = &preset.preset.particles.template;
    if let Some(file) = TemplateFile::locate(name, preset.dir.as_deref()) {
        let body = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        crate::fsutil::atomic_write(&dir.join(format!("{name}.toml")), &body)
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The `run` and `replicate` columns of a runs table, if it has them (a campaign's runs.csv does; the
/// paper's Table 3 has only `run`), line by line.
fn run_and_replicate_columns(text: &str) -> (Vec<usize>, Vec<usize>) {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let Some(header) = lines.next() else {
        return (Vec::new(), Vec::new());
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |name: &str| names.iter().position(|n| *n == name);
    let (run, replicate) = (column("run"), column("replicate"));
    let mut runs = Vec::new();
    let mut replicates = Vec::new();
    for line in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = |k: Option<usize>| k.and_then(|k| cells.get(k)?.parse::<usize>().ok());
        if let Some(r) = cell(run) {
            runs.push(r);
        }
        if let Some(r) = cell(replicate) {
            replicates.push(r);
        }
    }
    (runs, replicates)
}
