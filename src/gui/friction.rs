//! Friction: inclined-plate angles to μ = tan α (Eq. 1), and the virtual tilt test.

use eframe::egui;
use egui_plot::{Legend, Line, Plot, Points};

use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};

use super::app::View;
use super::jobs::Job;
use super::workbench::{Applied, Command, Workbench, WorkbenchView};
use crate::doe::friction::{FrictionResult, friction_from_angles};
use crate::experiment::preset::LoadedPreset;
use crate::experiment::tilt::{TiltPair, TiltResult, TiltSetup, run_tilt};

/// State of the view.
#[derive(Default)]
pub struct FrictionView {
    job: Option<Job<(usize, Result<TiltResult, String>)>>,
    /// Virtual tilt results per pair.
    pub tilt: [Option<Result<TiltResult, String>>; 2],
    /// What the last Apply did.
    pub applied: Option<Applied>,
    /// What the last plot export did.
    exports: ExportMessage,
}

/// The preset key each pair's μ goes to.
const STATIC_FRICTION_KEYS: [&str; 2] = [
    "interactions.coal_coal.static_friction",
    "interactions.coal_steel.static_friction",
];

const PAIRS: [&str; 2] = [
    "coal–coal (on glued flat coal)",
    "coal–steel (on the stainless plate)",
];

impl FrictionView {
    /// Takes tilt results.
    fn take_results(&mut self) {
        if let Some(job) = &self.job {
            for (k, r) in job.drain() {
                self.tilt[k] = Some(r);
            }
            if !job.running() {
                self.job = None;
            }
        }
    }

    fn start_tilt(&mut self, preset: &LoadedPreset, ctx: Option<egui::Context>) {
        let preset = preset.clone();
        self.tilt = [None, None];
        self.job = Some(Job::spawn("repose-tilt", ctx, move |jc| {
            for (k, pair) in [TiltPair::CoalCoal, TiltPair::CoalSteel]
                .into_iter()
                .enumerate()
            {
                let r = TiltSetup::of_preset(&preset, pair)
                    .map_err(|e| e.to_string())
                    .and_then(|s| run_tilt(&s).map_err(|e| e.to_string()));
                jc.send((k, r));
            }
        }));
    }

    /// Shows the view: the plate angles kept in the app's state, the preset the tilt test runs.
    fn show(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        let preset = wb.runnable_preset();
        let mut apply = None;
        ui.label("Slide angles of the inclined-plate test, degrees, comma separated (the paper's section 2.1).");
        let mut results: Vec<Option<FrictionResult>> = Vec::new();
        egui::Grid::new("friction").striped(true).show(ui, |ui| {
            for h in [
                "pair",
                "angles (°)",
                "mean α (°)",
                "SD sample / population (°)",
                "μ = tan α",
                "",
            ] {
                ui.label(h);
            }
            ui.end_row();
            for (k, text) in wb.state.friction_angles.iter_mut().enumerate() {
                let l = ui.label(PAIRS[k]);
                ui.add_sized([200.0, 20.0], egui::TextEdit::singleline(text))
                    .labelled_by(l.id);
                let parsed: Result<Vec<f64>, String> = text
                    .split(',')
                    .filter(|s| !s.trim().is_empty())
                    .map(|s| {
                        s.trim().parse::<f64>().map_err(|_| {
                            format!(
                                "“{}” is not a number (slide angles in degrees, separated by commas)",
                                s.trim()
                            )
                        })
                    })
                    .collect();
                match parsed.and_then(|a| friction_from_angles(&a).map_err(|e| e.to_string()))
                {
                    Ok(r) => {
                        ui.label(format!("{:.3}", r.mean_angle_deg));
                        ui.label(format!(
                            "{:.3} / {:.3}",
                            r.std_angle_deg, r.std_angle_deg_population
                        ));
                        ui.label(egui::RichText::new(format!("{:.4}", r.mu)).strong());
                        if ui
                            .button("Apply")
                            .on_hover_text(format!(
                                "set {} = {:.4} in the preset",
                                STATIC_FRICTION_KEYS[k], r.mu
                            ))
                            .clicked()
                        {
                            apply = Some(vec![(STATIC_FRICTION_KEYS[k].to_string(), r.mu)]);
                        }
                        results.push(Some(r));
                    }
                    Err(e) => {
                        ui.colored_label(ui.visuals().error_fg_color, e);
                        results.push(None);
                    }
                }
                ui.end_row();
            }
        });
        if let Some(sets) = apply {
            wb.send(Command::ApplyToPreset {
                from: View::Friction,
                sets,
            });
        }
        if let Some(a) = &self.applied {
            a.show(ui);
        }
        let shown = ui.scope(|ui| {
            readable(Plot::new("tilt-angles"))
                .height(180.0)
                .legend(Legend::default())
                .x_axis_label("test")
                .y_axis_label("slide angle α (°)")
                .allow_scroll(false)
                .show(ui, |p| {
                    for (k, r) in results.iter().enumerate() {
                        if let Some(r) = r {
                            let pts: Vec<[f64; 2]> = r
                                .angles_deg
                                .iter()
                                .enumerate()
                                .map(|(i, a)| [i as f64 + 1.0, *a])
                                .collect();
                            p.points(Points::new(PAIRS[k], pts).radius(4.0));
                            let n = r.angles_deg.len() as f64;
                            p.line(Line::new(
                                format!("mean {}", PAIRS[k]),
                                vec![[0.5, r.mean_angle_deg], [n + 0.5, r.mean_angle_deg]],
                            ));
                        }
                    }
                })
        });
        let plot = shown.inner;
        plot_export::menu(
            &plot.response,
            shown.response.rect,
            "tilt-angles",
            &self.exports,
            || {
                let mut csv = String::from("pair,test,slide_angle_deg\n");
                for (k, r) in results.iter().enumerate() {
                    for (i, a) in r.iter().flat_map(|r| r.angles_deg.iter()).enumerate() {
                        csv.push_str(&format!("{},{},{a}\n", STATIC_FRICTION_KEYS[k], i + 1));
                    }
                }
                csv
            },
        );
        if let Some(m) = self.exports.get() {
            ui.label(m);
        }
        ui.separator();
        ui.horizontal(|ui| {
            let running = self.job.as_ref().is_some_and(Job::running);
            if let Some(p) = super::run_button(
                ui,
                "Virtual tilt test",
                "one lump of the preset's template on a plane tilted at 0.5°/s",
                !running,
                &preset,
            ) {
                self.start_tilt(p, wb.repaint.clone());
            }
            // Text, not a spinner: a spinner redraws the app every frame while the test runs.
            if running {
                ui.label("tilting…");
            }
        });
        for (k, r) in self.tilt.iter().enumerate() {
            match r {
                Some(Ok(t)) => {
                    ui.label(format!(
                        "{}: moves ({}) at {:.2}°, so μ = tan α = {:.4}; atan(μs) = {:.2}°",
                        PAIRS[k], t.motion, t.slide_angle_deg, t.mu_from_tilt, t.expected_deg
                    ));
                }
                Some(Err(e)) => {
                    ui.colored_label(ui.visuals().error_fg_color, e);
                }
                None => {}
            }
        }
    }
}

impl WorkbenchView for FrictionView {
    fn poll(&mut self, _wb: &mut Workbench) {
        self.take_results();
    }

    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        self.show(ui, wb);
    }

    fn applied(&mut self, answer: Applied) {
        self.applied = Some(answer);
    }
}
