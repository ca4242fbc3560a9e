//! The Design view's analysis: finished runs read or received, the range analysis and regression, the
//! design points with their replicates, the inverse solve and the main effects.

use super::*;

impl DesignView {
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
            include_str!("../../../presets/paper-table3.csv"),
            "paper Table 3",
        );
    }

    /// Loads finished runs from CSV text and analyses them.
    pub fn load_runs_text(&mut self, text: &str, name: &str) {
        let Some(d) = &self.design else { return };
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        let read = Dataset::from_csv_text(text, name, "angle_deg", Some(&names));
        match read {
            Ok(data) => {
                self.rows_source = name.to_string();
                self.runs = data;
                self.reanalyse();
            }
            Err(e) => self.analysis = Some(Err(e.to_string())),
        }
    }

    /// The runs on screen over the design's factors `names` (NaN for a factor the runs lack), labels
    /// kept.
    pub(super) fn runs_of(&self, names: &[String]) -> Dataset {
        let n = self.runs.len();
        Dataset {
            factors: names.to_vec(),
            columns: (names.iter())
                .map(|name| {
                    self.runs
                        .column(name)
                        .map_or_else(|| vec![f64::NAN; n], <[f64]>::to_vec)
                })
                .collect(),
            response: self.runs.response.clone(),
            labels: self.runs.labels.clone(),
        }
    }

    /// The design's factor names (none without a valid design).
    pub(super) fn factor_names(&self) -> Vec<String> {
        (self.design.iter())
            .flat_map(|d| d.factors.iter().map(|f| f.name.clone()))
            .collect()
    }

    /// Recomputes the analysis from the runs (none below three: too few for the regression).
    pub fn reanalyse(&mut self) {
        let Some(d) = &self.design else { return };
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        if self.runs.len() < 3 {
            self.analysis = None;
            self.solution = None;
            return;
        }
        let data = self.runs_of(&names);
        let blocks: Option<Vec<usize>> = self
            .block_replicates
            .then(|| (0..data.len()).map(|i| data.replicate_of(i)).collect());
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
            self.applied = None;
        }
    }

    /// The design points' means ± SD of their replicates, the pure error and the lack of fit, as
    /// `repose analyze` prints them.
    pub(super) fn points_ui(ui: &mut egui::Ui, a: &Analysis, names: &[String]) {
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

    pub(super) fn results_ui(&mut self, ui: &mut egui::Ui) {
        let Some(d) = self.design.clone() else { return };
        ui.label(format!(
            "Runs and analysis of: {} ({} runs{})",
            self.rows_source,
            self.runs.len(),
            if self.runs.len() < 3 {
                "; the analysis needs 3"
            } else {
                ""
            }
        ));
        if !self.runs.is_empty() {
            // A long campaign's table stays in its own scrolled box, so the analysis below it shows with
            // the plots beside it.
            egui::CollapsingHeader::new(format!("Runs ({})", self.runs.len()))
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

    /// The inverse solve's inputs and answer; returns the preset values to apply when Apply was clicked.
    pub(super) fn solve_ui(&mut self, ui: &mut egui::Ui) -> Option<Vec<(String, f64)>> {
        let d = self.design.clone()?;
        let Some(Ok(a)) = self.analysis.clone() else {
            return None;
        };
        let mut apply = None;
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
            let replicated = self.runs.replicated();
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
                            apply = Some(sets.clone());
                        }
                    }
                });
                if let Some(a) = &self.applied {
                    a.show(ui);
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
        apply
    }

    /// The main effects (mean angle at each level of each factor, ± the SD of its runs) and the residuals
    /// against the fitted angle, for the runs on screen.
    pub(super) fn effects_ui(&self, ui: &mut egui::Ui, a: &Analysis, d: &DesignFile) {
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        let data = self.runs_of(&names);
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
}

/// The factors' colours in the main-effects plot.
const FACTOR_COLOURS: [Color32; 4] = [
    Color32::from_rgb(230, 140, 40),
    Color32::from_rgb(80, 160, 230),
    Color32::from_rgb(120, 200, 100),
    Color32::from_rgb(200, 100, 200),
];
