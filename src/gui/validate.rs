//! Validate: replicate runs at the current parameters against the measured angles (the paper's section 3).

use eframe::egui;
use egui_plot::{GridMark, Legend, Line, Plot, Points};

use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};

use super::app::DEMO_NAME;
use super::jobs::Job;
use super::workbench::{Workbench, WorkbenchView};
use crate::doe::friction::spread;
use crate::experiment::replicates::{ReplicateEvent, ReplicateRun};
use crate::experiment::validation::{
    ValidationReport, ValidationRequest, parse_angles, report, validate,
};

/// The noise budget's target half-width the view reports against, degrees (`repose validate`'s
/// default).
const HALF_WIDTH_DEG: f64 = 0.5;

/// State of the view.
#[derive(Default)]
pub struct ValidateView {
    job: Option<Job<Result<ReplicateRun, String>>>,
    /// The finished replicates.
    pub runs: Vec<ReplicateRun>,
    /// The last failure.
    pub error: Option<String>,
    /// What the last plot export did.
    exports: ExportMessage,
}

impl ValidateView {
    /// Takes replicate results.
    fn take_results(&mut self) {
        if let Some(job) = &self.job {
            for r in job.drain() {
                match r {
                    Ok(r) => self.runs.push(r),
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
    fn show(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        let preset = wb.runnable_preset();
        let ctx = wb.repaint.clone();
        let state = &mut wb.state;
        if state.preset_path.is_none() && state.preset_name == DEMO_NAME {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "The demo preset (soft coal, a fast fill and lift) shows the method in seconds; it is not calibrated against the real test, so its error against the measured angles says nothing about a calibration. Use the paper preset, or your own, to validate.",
            );
        }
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
                &preset,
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
                self.runs.clear();
                self.error = None;
                let request =
                    parse_angles(&state.measured_angles).map(|measured_deg| ValidationRequest {
                        measured_deg,
                        replicates: state.replicates,
                        half_width_deg: HALF_WIDTH_DEG,
                    });
                // The same check as `repose validate`: nothing runs that the view shows as invalid.
                match request.and_then(|r| r.check().map(|()| r)) {
                    Err(e) => self.error = Some(format!("not run: {e}")),
                    Ok(request) => {
                        let loaded = loaded.clone();
                        self.job = Some(Job::spawn("repose-validate", ctx, move |jc| {
                            let events = |e: ReplicateEvent| {
                                if let ReplicateEvent::Finished(r) = e {
                                    jc.send(Ok(r.clone()));
                                }
                            };
                            if let Err(e) =
                                validate(&loaded, &request, (1, 1), Some(&jc.cancel), &events)
                            {
                                jc.send(Err(e.to_string()));
                            }
                        }));
                    }
                }
            }
            // Text, not a spinner: a spinner redraws the app every frame while the lifts run.
            if running {
                ui.label(format!("{} of {} done", self.runs.len(), state.replicates));
            }
        });
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        // The typed angles are all numbers or the view says which is not (none is left out).
        let measured = match parse_angles(&state.measured_angles) {
            Ok(m) => m,
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                Vec::new()
            }
        };
        let simulated: Vec<f64> = self.runs.iter().map(|r| r.heap.summary.angle_deg).collect();
        // None until there is a measured angle and a finished replicate.
        if let Ok(r) = &report(&measured, self.runs.clone(), HALF_WIDTH_DEG) {
            report_lines(ui, r);
        }
        let mean = |v: &[f64]| spread(v).ok().map(|s| s.mean);
        let (m, s) = (mean(&measured), mean(&simulated));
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
                    p.points(Points::new("simulated", pts(&simulated, 2.0)).radius(5.0));
                    if let Some(m) = m {
                        p.line(Line::new("measured mean", vec![[0.7, m], [1.3, m]]));
                    }
                    if let Some(s) = s {
                        p.line(Line::new("simulated mean", vec![[1.7, s], [2.3, s]]));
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
                for a in &simulated {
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

/// The report's lines, as `repose validate` prints them.
fn report_lines(ui: &mut egui::Ui, r: &ValidationReport) {
    ui.label(format!(
        "measured {:.2} ± {:.2}° (population SD, as the paper)",
        r.measured.mean, r.measured.std
    ));
    ui.label(format!(
        "simulated {:.2} ± {:.2}° (every azimuth; the paper's +X/+Z views: {:.2} ± {:.2}°)",
        r.simulated.mean,
        r.simulated.std,
        r.simulated_paper_views.mean,
        r.simulated_paper_views.std
    ));
    ui.heading(format!("relative error {:.2} %", 100.0 * r.relative_error));
    if let Some(n) = &r.noise {
        ui.label(format!(
            "between heaps SD {:.2}°, within a heap {:.2}° over {} flanks; {} replicates for a 95 % \
             half-width of {:.2}° on the mean",
            n.between_heap_sd_deg,
            n.within_heap_sd_deg,
            n.flanks_per_heap,
            n.replicates_needed,
            n.half_width_deg
        ));
    }
}

impl WorkbenchView for ValidateView {
    fn poll(&mut self, _wb: &mut Workbench) {
        self.take_results();
    }

    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        self.show(ui, wb);
    }
}
