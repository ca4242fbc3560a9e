//! Photo: the angle of repose of a real heap photograph.

use std::path::PathBuf;

use eframe::egui;

use super::labelled_drag;
use super::path_field::{PathField, Purpose};
use super::workbench::{Workbench, WorkbenchView};
use crate::imaging::overlay;
use crate::imaging::photo::{PhotoMeasurement, PhotoOptions, decode_gray, load_gray, measure_gray};
use crate::imaging::profile::Frame;

/// The sample the view offers: a rendered side view of a simulated heap (paper preset, seed 1), standing
/// in for a photograph (`examples/sample_photo.rs` made it; assets/samples/README.md).
const SAMPLE: &[u8] = include_bytes!("../../assets/samples/simulated-heap.png");

/// Where the shown photo came from.
#[derive(Clone, Debug, PartialEq)]
pub enum PhotoSource {
    /// A file.
    File(PathBuf),
    /// The sample shipped with the app.
    Sample,
}

/// State of the view.
#[derive(Default)]
pub struct PhotoView {
    /// The photo.
    pub source: Option<PhotoSource>,
    /// Its measurement or the refusal.
    pub result: Option<Result<PhotoMeasurement, String>>,
    overlay: Option<image::RgbImage>,
    texture: Option<egui::TextureHandle>,
    /// Band settings.
    pub options: PhotoOptions,
    /// The photo's path field.
    pub open_field: PathField,
    /// The saved overlay's path field.
    pub save_field: PathField,
}

impl PhotoView {
    /// Measures the photo at `path`.
    pub fn measure(&mut self, path: PathBuf) {
        self.measure_source(PhotoSource::File(path));
    }

    /// Measures the photo from `source`.
    pub fn measure_source(&mut self, source: PhotoSource) {
        self.texture = None;
        self.overlay = None;
        let gray = match &source {
            PhotoSource::File(path) => load_gray(path),
            PhotoSource::Sample => decode_gray(SAMPLE, "the sample"),
        };
        let r = gray.and_then(|g| measure_gray(&g, self.options));
        self.result = Some(match r {
            Ok((m, smooth)) => {
                let frame = Frame {
                    u0: 0.0,
                    scale: 1.0,
                    base_row: m.base_row,
                };
                self.overlay = Some(overlay::draw(&smooth, frame, &m.measurement));
                Ok(m)
            }
            Err(e) => Err(e.to_string()),
        });
        self.source = Some(source);
    }

    /// Writes the overlay as a PNG to `path`; says what happened.
    fn save_overlay(&self, path: &std::path::Path) -> String {
        let Some(img) = &self.overlay else {
            return "no overlay yet".into();
        };
        let mut png = Vec::new();
        let written = img
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| e.to_string())
            .and_then(|()| crate::fsutil::atomic_write(path, &png).map_err(|e| e.to_string()));
        match written {
            Ok(()) => format!("saved {}", path.display()),
            Err(e) => format!("{}: {e}", path.display()),
        }
    }

    /// Shows the view.
    fn show(&mut self, ui: &mut egui::Ui) {
        if let Some(p) = self.open_field.ui(
            ui,
            "photo",
            "Open photo",
            ("image", &["png", "jpg", "jpeg"]),
            Purpose::Open,
        ) {
            self.measure(p);
        }
        if ui
            .button("Open the sample")
            .on_hover_text(
                "a rendered side view of a simulated heap (paper preset, seed 1), standing in for a photograph",
            )
            .clicked()
        {
            self.measure_source(PhotoSource::Sample);
        }
        if self.source == Some(PhotoSource::Sample) {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "The sample is rendered from a simulated heap (paper preset, seed 1), not photographed: it shows the method, not a measured coal.",
            );
        }
        ui.horizontal(|ui| {
            let o = &mut self.options;
            let a = labelled_drag(ui, "band low", &mut o.band.low_fraction, 0.0..=0.8, 0.005);
            let b = labelled_drag(ui, "band high", &mut o.band.high_fraction, 0.1..=1.0, 0.005);
            if (a.changed() || b.changed())
                && self.options.band.check().is_ok()
                && let Some(source) = self.source.clone()
            {
                self.measure_source(source);
            }
        });
        if self.overlay.is_some()
            && let Some(p) = self.save_field.ui(
                ui,
                "overlay",
                "Save overlay",
                ("PNG", &["png"]),
                Purpose::Save,
            )
        {
            self.save_field.message = Some(self.save_overlay(&p));
        }
        match &self.result {
            None => {
                ui.label("Open a photograph of a heap on its plate (PNG or JPEG): grey levels, Otsu threshold, the heap as the largest blob on the base line, least-squares flanks.");
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            Some(Ok(m)) => {
                ui.heading(format!(
                    "θ = {:.2}°, the mean of this photo's two flanks",
                    m.measurement.angle_deg
                ));
                ui.label(format!(
                    "flanks {} · Otsu threshold {} · heap {} than the background · base row {}{}",
                    m.measurement
                        .flanks
                        .iter()
                        .map(|f| format!("{:.2}°", f.angle_deg))
                        .collect::<Vec<_>>()
                        .join(", "),
                    m.threshold,
                    if m.heap_is_dark { "darker" } else { "lighter" },
                    m.base_row,
                    if m.plate_found { " (plate found)" } else { "" }
                ));
            }
        }
        if self.texture.is_none()
            && let Some(img) = &self.overlay
        {
            let ci = egui::ColorImage::from_rgb(
                [img.width() as usize, img.height() as usize],
                img.as_raw(),
            );
            self.texture = Some(
                ui.ctx()
                    .load_texture("photo", ci, egui::TextureOptions::LINEAR),
            );
        }
        if let Some(t) = &self.texture {
            let size = t.size_vec2();
            let w = ui.available_width().min(size.x);
            ui.image((t.id(), egui::vec2(w, w * size.y / size.x)));
        }
    }
}

impl WorkbenchView for PhotoView {
    fn ui(&mut self, ui: &mut egui::Ui, _wb: &mut Workbench) {
        self.show(ui);
    }
}
