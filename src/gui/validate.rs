//! Validate: replicate runs at the current parameters against the measured angles (the paper's section 3).

use eframe::egui;
use egui_plot::{GridMark, Legend, Line, Plot, Points};

use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};

use super::app::AppState;
use super::jobs::Job;
use crate::doe::friction::spread;
use crate::experiment::preset::LoadedPreset;
use crate::experiment::replicates::{ReplicateEvent, run_replicates};

/// State of the view.
#[derive(Default)]
pub struct ValidateView {
    job: Option<Job<Result<f64, String>>>,
    /// Simulated replicate angles.
    pub simulated: Vec<f64>,
    /// The last failure.
    pub error: Option<String>,
    /// What the last plot export did.
    exports: ExportMessage,
}

impl ValidateView {
    /// Takes replicate results.
    pub fn poll(&mut self) {
        if let Some(job) = &self.job {
            for r in job.drain() {
                match r {
                    Ok(a) => self.simulated.push(a),
                    Err(e) => self.error = Some(e),
                }
            }
            if !job.running() {
                self.job = None;
            }
        }
    }

    /// Whether replicates are running.
    pub fn running(&self) -> bool {
        self.job.as_ref().is_some_and(Job::running)
    }

    /// Shows the view.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        state: &mut AppState,
        preset: &Result<LoadedPreset, String>,
        ctx: Option<egui::Context>,
    ) {
        ui.horizontal(|ui| {
            let l = ui.label("measured angles (°)");
            ui.add(egui::TextEdit::singleline(&mut state.measured_angles).desired_width(200.0))
                .labelled_by(l.id);
            let l = ui.label("replicates");
            ui.add(egui::DragValue::new(&mut state.replicates).range(1..=20))
                .labelled_by(l.id);
            let running = self.job.as_ref().is_some_and(Job::running);
            let start = super::run_button(
                ui,
                "Run replicates",
                "lifts of the current preset on common seeds, against the measured angles",
                !running,
                preset,
            );
            if running
                && ui
                    .button("Cancel")
                    .on_hover_text("stop the replicates; the finished ones stay")
                    .clicked()
                && let Some(job) = &self.job
            {
                job.cancel();
            }
            if let Some(loaded) = start {
                self.simulated.clear();
                self.error = None;
                let loaded = loaded.clone();
                let n = state.replicates;
                self.job = Some(Job::spawn("repose-validate", ctx, move |jc| {
                    let outcome = run_replicates(&loaded, n, 1, 1, Some(&jc.cancel), &|e| {
                        if let ReplicateEvent::Finished(r) = e {
                            jc.send(Ok(r.angle_deg));
                        }
                    });
                    if let Err(e) = outcome {
                        jc.send(Err(e.to_string()));
                    }
                }));
            }
            // Text, not a spinner: a spinner redraws the app every frame while the lifts run.
            if running {
                ui.label(format!(
                    "{} of {} done",
                    self.simulated.len(),
                    state.replicates
                ));
            }
        });
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        let measured: Vec<f64> = state
            .measured_angles
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        let (m, s) = (spread(&measured).ok(), spread(&self.simulated).ok());
        if let Some(m) = &m {
            ui.label(format!(
                "measured {:.2} ± {:.2}° (population SD, as the paper)",
                m.mean, m.std_population
            ));
        }
        if let Some(s) = &s {
            ui.label(format!(
                "simulated {:.2} ± {:.2}°",
                s.mean, s.std_population
            ));
        }
        if let (Some(m), Some(s)) = (&m, &s) {
            ui.heading(format!(
                "relative error {:.2} %",
                100.0 * (s.mean - m.mean).abs() / m.mean
            ));
        }
        // x: 1 for the real tests, 2 for the simulated heaps, named on the axis.
        let shown = ui.scope(|ui| {
            readable(Plot::new("validate"))
                .height(220.0)
                .legend(Legend::default())
                .x_axis_label("")
                .y_axis_label("angle of repose (°)")
                .x_grid_spacer(|_| {
                    [1.0, 2.0]
                        .map(|value| GridMark {
                            value,
                            step_size: 1.0,
                        })
                        .to_vec()
                })
                .x_axis_formatter(|mark, _| match mark.value.round() as i64 {
                    1 => "real tests".to_string(),
                    2 => "simulated heaps".to_string(),
                    _ => String::new(),
                })
                .include_x(0.5)
                .include_x(2.5)
                .allow_scroll(false)
                .show(ui, |p| {
                    let pts = |v: &[f64], x: f64| v.iter().map(|a| [x, *a]).collect::<Vec<_>>();
                    p.points(Points::new("measured", pts(&measured, 1.0)).radius(5.0));
                    p.points(Points::new("simulated", pts(&self.simulated, 2.0)).radius(5.0));
                    if let Some(m) = &m {
                        p.line(Line::new(
                            "measured mean",
                            vec![[0.7, m.mean], [1.3, m.mean]],
                        ));
                    }
                    if let Some(s) = &s {
                        p.line(Line::new(
                            "simulated mean",
                            vec![[1.7, s.mean], [2.3, s.mean]],
                        ));
                    }
                })
        });
        let plot = shown.inner;
        plot_export::menu(
            &plot.response,
            shown.response.rect,
            "validation",
            &self.exports,
            || {
                let mut csv = String::from("group,angle_deg\n");
                for a in &measured {
                    csv.push_str(&format!("real test,{a}\n"));
                }
                for a in &self.simulated {
                    csv.push_str(&format!("simulated heap,{a}\n"));
                }
                csv
            },
        );
        if let Some(m) = self.exports.get() {
            ui.label(m);
        }
    }
}
