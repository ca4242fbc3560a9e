//! The Design view's fitted surface: the regression over two factors as a heat map with its colour bar,
//! the target's iso-line, the runs and the solved point.

use super::*;

impl DesignView {
    /// The fitted angle over two factors (others at their fixed values) as a heat map with a colour bar,
    /// the target's iso-line, the runs and the solved point, in egui_plot (axes, ticks, hover read-out).
    /// The extent follows the runs on screen.
    pub(super) fn surface_ui(&mut self, ui: &mut egui::Ui, a: &Analysis, d: &DesignFile) {
        let (ia, ib) = self.axes;
        if ia >= d.factors.len() || ib >= d.factors.len() || ia == ib {
            self.axes = (0, 1);
            return;
        }
        let names: Vec<String> = d.factors.iter().map(|f| f.name.clone()).collect();
        let (na, nb) = (&names[ia], &names[ib]);
        let extent = |k: usize| {
            let name = &names[k];
            padded_extent(self.runs.column(name).into_iter().flatten().copied())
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
                        let runs: Vec<[f64; 2]> = match (self.runs.column(na), self.runs.column(nb))
                        {
                            (Some(x), Some(y)) => x.iter().zip(y).map(|(&x, &y)| [x, y]).collect(),
                            _ => Vec::new(),
                        };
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
    pub(super) fn solved_point(&self, names: &[String], ia: usize, ib: usize) -> Option<[f64; 2]> {
        let value = self.solved_value?;
        let other = |k: usize| self.fixed.get(&names[k]).copied();
        match self.solve_for {
            k if k == ia => Some([value, other(ib)?]),
            k if k == ib => Some([other(ia)?, value]),
            _ => None,
        }
    }
}

/// Cells per side of the fitted surface.
const SURFACE_CELLS: usize = 60;

/// The colour of a value at fraction `t` (0 = lowest, 1 = highest) of the range: blue to red through a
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
