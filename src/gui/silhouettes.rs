//! Silhouettes: the +X and +Z silhouettes of the shown frame, the fit band, the fitted lines, the angles.

use std::collections::BTreeMap;

use eframe::egui;
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, Points, VLine};

use super::labelled_drag;
use super::plot_axes::readable;
use super::plot_export::{self, ExportMessage};
use super::shown_lift::ShownLift;
use super::workbench::{Workbench, WorkbenchView};
use crate::experiment::formats::recording::{Frame, Header};
use crate::experiment::frame_series::FrameSeries;
use crate::experiment::heap::{
    HeapAngles, HeapImaging, frame_spheres, measure_heap, overlay_unlabelled,
};
use crate::experiment::lift::Phase;
use crate::imaging::overlay::BAND;
use crate::imaging::silhouette::{Silhouette, View};
use crate::imaging::{Band, FitBand, Side};

/// State of the view: the band and the cached pictures.
pub struct SilhouettesView {
    /// Band lower edge as a fraction of the heap height.
    pub low_fraction: f64,
    /// Band floor above the plate, m (0: none).
    pub low_m: f64,
    /// Band upper edge as a fraction of the heap height.
    pub high_fraction: f64,
    /// Use the preset's band rule.
    pub from_preset: bool,
    cache_key: Option<(usize, usize, [u64; 3], bool)>,
    textures: Vec<egui::TextureHandle>,
    /// Per view: pixel size (m), base row, heap height (m) and band of the cached measurement.
    geometry: Vec<(f64, u32, f64, Band)>,
    /// Per picture: its flanks' angles (left, right; degrees) and their mean, written over it as text
    /// (none for a frame that could not be measured).
    labels: Vec<Option<PictureLabels>>,
    /// Angles (view, side, degrees) of the paper's views in the cached measurement, or the error.
    pub angles: Result<Vec<(String, f64, f64)>, String>,
    /// Every azimuth's flanks and their mean of the cached measurement.
    pub summary: Option<HeapAngles>,
    /// The run's own band rule (from its recording), which "band of the run" shows and a drag starts from.
    pub run_band: Option<FitBand>,
    /// The recording's time series, of its first frames.
    series: FrameSeries,
    /// The angle of every frame measured so far (time, degrees), for the time-series plot.
    measured: BTreeMap<u64, (f64, f64)>,
    /// What the last plot export did.
    exports: ExportMessage,
    /// Where each picture was drawn last frame and the clip rectangle it was drawn in (the test that the
    /// whole picture shows reads it).
    pub picture_rects: Vec<(egui::Rect, egui::Rect)>,
    /// Where each picture's band lines (low, high) were drawn last frame, screen y.
    pub band_lines_y: Vec<[f32; 2]>,
}

impl Default for SilhouettesView {
    fn default() -> Self {
        Self {
            low_fraction: 0.1,
            low_m: 0.0312,
            high_fraction: 0.85,
            from_preset: true,
            cache_key: None,
            textures: Vec::new(),
            geometry: Vec::new(),
            labels: Vec::new(),
            angles: Ok(Vec::new()),
            summary: None,
            run_band: None,
            series: FrameSeries::default(),
            measured: BTreeMap::new(),
            exports: ExportMessage::default(),
            picture_rects: Vec::new(),
            band_lines_y: Vec::new(),
        }
    }
}

impl SilhouettesView {
    /// Moves the band edge of view `k` (0: +X, 1: +Z) nearer to height `h` (m above the plate) to it, as a
    /// drag on the picture does; the band becomes a manual one.
    pub fn drag_to(&mut self, k: usize, h: f64) {
        let Some(&(_, _, height_m, band)) = self.geometry.get(k) else {
            return;
        };
        if self.from_preset {
            // The manual band starts as the run's rule itself, so the edge not dragged stays put.
            self.from_preset = false;
            match self.run_band {
                Some(rule) => self.show_rule(rule),
                None => {
                    self.low_fraction = 0.0;
                    self.low_m = band.low;
                    self.high_fraction = band.high / height_m;
                }
            }
        }
        let h = h.clamp(0.0, height_m);
        if (h - band.low).abs() <= (h - band.high).abs() {
            // The low edge is max(fraction × H, floor): the floor goes to h, and the fraction only as far
            // down as it must for the edge to land there.
            let h = h.min(0.95 * self.high_fraction * height_m);
            self.low_m = h;
            self.low_fraction = self.low_fraction.min(h / height_m);
        } else {
            self.high_fraction = (h / height_m).clamp((band.low / height_m + 0.05).min(1.0), 1.0);
        }
    }

    /// The frame selector: a slider over the recording's frames, the shown frame's time and phase.
    fn frame_selector_ui(&mut self, ui: &mut egui::Ui, lift: &mut ShownLift) {
        let n = lift.frames.len();
        if let Some(header) = &lift.header {
            // Frames only arrive at the end while a lift runs; other frames (a new lift, another
            // recording) start the series and the measured angles again.
            let k = self.series.len();
            let same = k <= n
                && (k == 0
                    || lift.frames[k - 1].time_s.to_bits() == self.series.time_s[k - 1].to_bits());
            if !same {
                self.series = FrameSeries::default();
                self.measured.clear();
            }
            self.series.extend(header, &lift.frames);
        }
        ui.horizontal(|ui| {
            let l = ui.label("frame");
            let mut k = lift.frame;
            if ui
                .add(egui::Slider::new(&mut k, 0..=n - 1))
                .labelled_by(l.id)
                .changed()
            {
                lift.frame = k;
                lift.follow = false;
            }
            if let Some(f) = lift.frames.get(lift.frame) {
                let phase = Phase::from_code(f.phase).map_or("?", Phase::name);
                ui.label(format!("t = {:.2} s, {phase}", f.time_s));
            }
            if ui.button("last").clicked() {
                lift.select_last_frame();
            }
        });
    }

    /// The recording's time series (heap top, mean clump speed, and the angle of every frame measured so
    /// far with the run's band), the shown frame marked, one plot above the other.
    fn time_series_ui(&self, ui: &mut egui::Ui, now: f64) {
        let s = &self.series;
        if s.is_empty() {
            return;
        }
        let line = |name: &str, v: &[f64], scale: f64| {
            Line::new(
                name.to_string(),
                s.time_s
                    .iter()
                    .zip(v)
                    .map(|(t, y)| [*t, y * scale])
                    .collect::<PlotPoints<'_>>(),
            )
        };
        let exports = &self.exports;
        let measured = &self.measured;
        let shown = ui.scope(|ui| {
            readable(Plot::new("heap-top-and-speed"))
                .height(PLOT_HEIGHT)
                .legend(Legend::default())
                .x_axis_label("time (s)")
                .y_axis_label("mm, mm/s")
                .allow_scroll(false)
                .show(ui, |p| {
                    p.line(line("heap top (mm)", &s.top_m, 1e3));
                    p.line(line("mean clump speed (mm/s)", &s.mean_speed_m_s, 1e3));
                    p.vline(VLine::new("shown frame", now));
                })
        });
        let plot = shown.inner;
        plot_export::menu(
            &plot.response,
            shown.response.rect,
            "heap-over-time",
            exports,
            || {
                plot_export::csv_of(
                    &["time_s", "heap_top_m", "mean_clump_speed_m_s"],
                    (0..s.time_s.len()).map(|k| vec![s.time_s[k], s.top_m[k], s.mean_speed_m_s[k]]),
                )
            },
        );
        let shown = ui.scope(|ui| {
            readable(Plot::new("angle-over-time"))
                .height(PLOT_HEIGHT)
                .legend(Legend::default())
                .x_axis_label("time (s)")
                .y_axis_label("θ (°)")
                .include_x(s.time_s.first().copied().unwrap_or(0.0))
                .include_x(s.time_s.last().copied().unwrap_or(1.0))
                .allow_scroll(false)
                .show(ui, |p| {
                    let pts: PlotPoints<'_> = measured.values().map(|&(t, a)| [t, a]).collect();
                    p.points(Points::new("frames measured", pts).radius(3.0));
                    p.vline(VLine::new("shown frame", now));
                })
        });
        let plot = shown.inner;
        plot_export::menu(
            &plot.response,
            shown.response.rect,
            "angle-over-time",
            exports,
            || {
                plot_export::csv_of(
                    &["time_s", "angle_deg"],
                    measured.values().map(|&(t, a)| vec![t, a]),
                )
            },
        );
    }

    /// Puts a band rule into the fields.
    fn show_rule(&mut self, rule: FitBand) {
        self.low_fraction = rule.low_fraction;
        self.low_m = rule.floor;
        self.high_fraction = rule.high_fraction;
    }

    /// Shows the view: the band and the frame on top; the two pictures, the result, fitted to the space
    /// left at any window size and zoom (never scrolled); the numbers and plots in a panel beside them.
    fn show(&mut self, ui: &mut egui::Ui, lift: &mut ShownLift) {
        // "Band of the run" shows the run's rule in the fields, so ticking it again leaves nothing stale.
        self.run_band = lift
            .header
            .as_ref()
            .map(|h| HeapImaging::of_recording(h).band);
        if let (true, Some(rule)) = (self.from_preset, self.run_band) {
            self.show_rule(rule);
        }
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut self.from_preset, "band of the run")
                .on_hover_text(
                    "the run's own rule, from its recording: max(0.1 H, 1.2 d_max) to 0.85 H by default, see [imaging]",
                );
            ui.add_enabled_ui(!self.from_preset, |ui| {
                labelled_drag(
                    ui,
                    "low (fraction of H)",
                    &mut self.low_fraction,
                    0.0..=0.9,
                    0.005,
                );
                labelled_drag(ui, "floor (m)", &mut self.low_m, 0.0..=0.2, 0.0005);
                labelled_drag(
                    ui,
                    "high (fraction of H)",
                    &mut self.high_fraction,
                    0.05..=1.0,
                    0.005,
                );
            });
        });
        if self.high_fraction <= self.low_fraction {
            self.high_fraction = (self.low_fraction + 0.05).min(1.0);
        }
        self.picture_rects.clear();
        self.band_lines_y.clear();
        if lift.frames.is_empty() {
            ui.label("No frame yet: run a lift or open a recording in the Run view.");
            return;
        }
        self.frame_selector_ui(ui, lift);
        let (Some(header), Some(frame)) = (&lift.header, lift.frames.get(lift.frame)) else {
            return;
        };
        self.measure_shown_frame(ui.ctx(), lift.frame, lift.frames.len(), header, frame);
        let now = frame.time_s;
        if let (Ok(a), Some(g)) = (&self.angles, &self.summary)
            && !a.is_empty()
        {
            let mean = a.iter().map(|x| x.1).sum::<f64>() / a.len() as f64;
            ui.heading(format!(
                "θ = {:.2}° ± {:.2}° (flank SD) over {} flanks at t = {now:.2} s; the paper's +X/+Z views: {mean:.2}°",
                g.angle_deg,
                g.flank_sd_deg,
                g.azimuth_flanks.len(),
            ))
            .on_hover_text(
                "θ = atan|k| (Eq. 11): the mean of every flank of every azimuth ([imaging] azimuths); the paper's angle is the mean of the four flanks seen from +X and +Z",
            );
        }
        if let Err(e) = &self.angles {
            ui.colored_label(ui.visuals().error_fg_color, format!("no measurement: {e}"));
        }
        let details_width = (0.36 * ui.available_width()).clamp(220.0, 520.0);
        egui::Panel::right("silhouette-details")
            .resizable(true)
            .default_size(details_width)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.details_ui(ui, now));
            });
        self.pictures_ui(ui);
    }

    /// Measures the shown frame with the band in the fields, unless it is the one measured last.
    fn measure_shown_frame(
        &mut self,
        ctx: &egui::Context,
        shown: usize,
        frames: usize,
        header: &Header,
        frame: &Frame,
    ) {
        let key = (
            shown,
            frames,
            [
                self.low_fraction.to_bits(),
                self.low_m.to_bits(),
                self.high_fraction.to_bits(),
            ],
            self.from_preset,
        );
        if self.cache_key != Some(key) {
            self.cache_key = Some(key);
            let mut imaging = HeapImaging::of_recording(header);
            if !self.from_preset {
                imaging.band = FitBand {
                    low_fraction: self.low_fraction,
                    floor: self.low_m,
                    high_fraction: self.high_fraction,
                };
            }
            let spheres = frame_spheres(frame, header);
            match measure_heap(&spheres, &imaging) {
                Ok(heap) => {
                    let angles = heap.angles();
                    if self.from_preset {
                        self.measured
                            .insert(frame.time_s.to_bits(), (frame.time_s, angles.angle_deg));
                    }
                    self.summary = Some(angles);
                    let views = heap.paper_views();
                    self.geometry = views
                        .iter()
                        .map(|v| {
                            (
                                v.silhouette.pixel_m,
                                v.silhouette.image.height() - 1,
                                v.measurement.height,
                                v.measurement.band,
                            )
                        })
                        .collect();
                    self.textures = views
                        .iter()
                        .map(|v| texture(ctx, v.view, &overlay_unlabelled(v)))
                        .collect();
                    self.labels = views
                        .iter()
                        .map(|v| {
                            let m = &v.measurement;
                            Some(PictureLabels {
                                flanks: m.flanks.iter().map(|f| (f.side, f.angle_deg)).collect(),
                                mean_deg: m.angle_deg,
                            })
                        })
                        .collect();
                    self.angles = Ok(views
                        .iter()
                        .flat_map(|v| {
                            v.measurement.flanks.iter().map(|f| {
                                (
                                    format!("{} {:?}", v.view.name(), f.side).to_lowercase(),
                                    f.angle_deg,
                                    f.r2,
                                )
                            })
                        })
                        .collect());
                }
                Err(e) => {
                    // The frame still shows: a heap inside the cylinder, or a few lumps, has no flanks
                    // to fit but a silhouette to look at.
                    self.summary = None;
                    self.geometry.clear();
                    self.textures = [View::X, View::Z]
                        .into_iter()
                        .map(|view| {
                            let s = Silhouette::of_spheres(
                                &spheres,
                                view,
                                imaging.pixel_m,
                                imaging.half_width_m,
                            );
                            let grey = image::DynamicImage::ImageLuma8(s.image).to_rgb8();
                            texture(ctx, view, &grey)
                        })
                        .collect();
                    self.labels = vec![None; self.textures.len()];
                    self.angles = Err(e.to_string());
                }
            }
        }
    }

    /// The numbers and plots beside the pictures: the flank angles of the paper's views with their fits'
    /// R², every azimuth's flanks, and the recording's time series.
    fn details_ui(&self, ui: &mut egui::Ui, now: f64) {
        if let Ok(a) = &self.angles
            && !a.is_empty()
        {
            egui::Grid::new("angles").striped(true).show(ui, |ui| {
                ui.label("flank");
                ui.label("θ (°)");
                ui.label("R²");
                ui.end_row();
                for (name, deg, r2) in a {
                    ui.label(name);
                    ui.label(format!("{deg:.2}"));
                    if *r2 < POOR_FIT_R2 {
                        ui.colored_label(
                            ui.visuals().warn_fg_color,
                            format!("{r2:.3}: not a straight flank, check the band and the frame"),
                        );
                    } else {
                        ui.label(format!("{r2:.3}"));
                    }
                    ui.end_row();
                }
            });
        }
        if let Some(g) = &self.summary {
            azimuth_plot(ui, g, &self.exports);
        }
        self.time_series_ui(ui, now);
        if let Some(m) = self.exports.get() {
            ui.label(m);
        }
    }

    /// The two pictures, each whole: one above the other or side by side, whichever shows them larger in
    /// the space left; a band line dragged up or down moves that edge of the band.
    fn pictures_ui(&mut self, ui: &mut egui::Ui) {
        let sizes: Vec<egui::Vec2> = self.textures.iter().map(|t| t.size_vec2()).collect();
        if sizes.is_empty() {
            return;
        }
        let label_h = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
        let gap = ui.spacing().item_spacing;
        let avail = ui.available_size();
        let n = sizes.len() as f32;
        let (sum_w, sum_h) = sizes
            .iter()
            .fold((0.0, 0.0), |(w, h), s| (w + s.x, h + s.y));
        let max_w = sizes.iter().fold(0.0_f32, |m, s| m.max(s.x));
        let max_h = sizes.iter().fold(0.0_f32, |m, s| m.max(s.y));
        let stacked = ((avail.x / max_w).min((avail.y - n * (label_h + gap.y)) / sum_h)).max(0.0);
        let beside = (((avail.x - (n - 1.0) * gap.x) / sum_w)
            .min((avail.y - label_h - gap.y) / max_h))
        .max(0.0);
        let scale = stacked.max(beside).min(MAX_PICTURE_SCALE);
        let layout = if beside > stacked {
            egui::Layout::left_to_right(egui::Align::Min)
        } else {
            egui::Layout::top_down(egui::Align::Min)
        };
        let mut dragged_to: Option<(usize, f64)> = None;
        ui.with_layout(layout, |ui| {
            for (k, (t, name)) in self.textures.iter().zip(["+X", "+Z"]).enumerate() {
                ui.vertical(|ui| {
                    ui.label(format!("from {name}: drag a band line to move it"))
                        .on_hover_text(
                            "this view's two flanks and their mean; the heap's θ above is the mean over every azimuth",
                        );
                    let size = t.size_vec2();
                    let resp = ui.add(
                        egui::Image::new((t.id(), size * scale)).sense(egui::Sense::drag()),
                    );
                    self.picture_rects.push((resp.rect, ui.clip_rect()));
                    if let Some(&(pixel_m, base_row, _, band)) = self.geometry.get(k) {
                        // Drawn over the picture two points thick, as the handles a drag moves: they
                        // stay as visible at any size and zoom as the angles written beside them.
                        let [r, g, b] = BAND.0;
                        let stroke = egui::Stroke::new(2.0, egui::Color32::from_rgb(r, g, b));
                        let painter = ui.painter_at(resp.rect);
                        let y_of = |h: f64| {
                            let row = f64::from(base_row) + 0.5 - h / pixel_m;
                            resp.rect.top() + (row as f32) / size.y * resp.rect.height()
                        };
                        let ys = [y_of(band.low), y_of(band.high)];
                        for y in ys {
                            painter.hline(resp.rect.x_range(), y, stroke);
                        }
                        self.band_lines_y.push(ys);
                    }
                    if let Some(Some(l)) = self.labels.get(k) {
                        write_angles(ui, resp.rect, &l.flanks, l.mean_deg, name);
                    }
                    if let (true, Some(pos), Some(g)) = (
                        resp.dragged(),
                        resp.interact_pointer_pos(),
                        self.geometry.get(k),
                    ) {
                        let row = f64::from((pos.y - resp.rect.top()) / resp.rect.height() * size.y);
                        dragged_to = Some((k, (f64::from(g.1) + 0.5 - row) * g.0));
                    }
                });
            }
        });
        if let Some((k, h)) = dragged_to {
            self.drag_to(k, h);
        }
    }
}

/// The largest magnification of a picture's pixels (beyond it a small heap's pixels only get coarser).
const MAX_PICTURE_SCALE: f32 = 4.0;

/// Height of each plot beside the pictures, points.
const PLOT_HEIGHT: f32 = 150.0;

/// The angles written over one picture.
#[derive(Clone)]
struct PictureLabels {
    /// Each flank's side and angle, degrees.
    flanks: Vec<(Side, f64)>,
    /// Their mean, degrees.
    mean_deg: f64,
}

/// A picture as a texture of the view's name: pixels kept sharp when enlarged, and averaged (mipmapped)
/// when the picture is shown smaller than its pixels, so its one-pixel lines (boundary, band, fits) fade
/// rather than vanish between sampled rows.
fn texture(ctx: &egui::Context, view: View, img: &image::RgbImage) -> egui::TextureHandle {
    let ci =
        egui::ColorImage::from_rgb([img.width() as usize, img.height() as usize], img.as_raw());
    let options = egui::TextureOptions {
        magnification: egui::TextureFilter::Nearest,
        minification: egui::TextureFilter::Linear,
        mipmap_mode: Some(egui::TextureFilter::Linear),
        ..egui::TextureOptions::NEAREST
    };
    ctx.load_texture(format!("silhouette-{}", view.name()), ci, options)
}

/// The angles as text over a picture: each flank's at its top corner, the mean at the top centre (as
/// the saved overlays have them), in the app's font at any zoom.
fn write_angles(
    ui: &egui::Ui,
    rect: egui::Rect,
    flanks: &[(Side, f64)],
    mean_deg: f64,
    view: &str,
) {
    let painter = ui.painter_at(rect);
    let size = (rect.height() / 14.0).clamp(12.0, 28.0);
    let font = egui::FontId::proportional(size);
    let backdrop = egui::Color32::from_black_alpha(170);
    let write = |at: egui::Pos2, align: egui::Align2, text: String, font: egui::FontId| {
        let galley = painter.layout_no_wrap(text, font, egui::Color32::WHITE);
        let r = align.anchor_size(at, galley.size());
        painter.rect_filled(r.expand(3.0), 3.0, backdrop);
        painter.galley(r.min, galley, egui::Color32::WHITE);
    };
    let inset = egui::vec2(6.0, 6.0);
    for &(side, deg) in flanks {
        let (at, align) = match side {
            Side::Left => (rect.left_top() + inset, egui::Align2::LEFT_TOP),
            Side::Right => (
                rect.right_top() + egui::vec2(-inset.x, inset.y),
                egui::Align2::RIGHT_TOP,
            ),
        };
        write(at, align, format!("{deg:.2}°"), font.clone());
    }
    write(
        rect.center_top() + egui::vec2(0.0, inset.y),
        egui::Align2::CENTER_TOP,
        format!("{view} view {mean_deg:.2}°"),
        egui::FontId::proportional(1.3 * size),
    );
}

/// Below this R² a flank fit is flagged: the boundary in the band is not a straight slope (a heap still
/// inside the cylinder, a band off the heap, a few lumps only).
const POOR_FIT_R2: f64 = 0.5;

/// Flank angle against the azimuth of the view, one series per side, with the mean as a line.
fn azimuth_plot(ui: &mut egui::Ui, g: &HeapAngles, exports: &ExportMessage) {
    let side = |want: Side| -> PlotPoints<'static> {
        g.azimuth_flanks
            .iter()
            .filter(|f| f.side == want)
            .map(|f| [f.azimuth_deg, f.angle_deg])
            .collect()
    };
    let shown = ui.scope(|ui| {
        readable(Plot::new("flank-vs-azimuth"))
            .height(160.0)
            .legend(Legend::default())
            .x_axis_label("azimuth of the view (°)")
            .y_axis_label("flank angle (°)")
            .allow_scroll(false)
            .show(ui, |plot| {
                plot.points(Points::new("left flank", side(Side::Left)).radius(4.0));
                plot.points(Points::new("right flank", side(Side::Right)).radius(4.0));
                plot.hline(HLine::new("mean", g.angle_deg));
            })
    });
    let plot = shown.inner;
    plot_export::menu(
        &plot.response,
        shown.response.rect,
        "flank-vs-azimuth",
        exports,
        || {
            let mut csv = String::from("azimuth_deg,side,angle_deg,r2\n");
            for f in &g.azimuth_flanks {
                csv.push_str(
                    &format!("{},{:?},{},{}\n", f.azimuth_deg, f.side, f.angle_deg, f.r2)
                        .to_lowercase(),
                );
            }
            csv
        },
    );
}

impl WorkbenchView for SilhouettesView {
    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        self.show(ui, &mut wb.lift);
    }
}
