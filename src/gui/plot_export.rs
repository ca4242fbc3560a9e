//! Any plot's data as CSV and its picture as PNG, from the plot's context menu (right click): copy the
//! CSV, or save both into the app's export folder, which the view then names.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use eframe::egui;

/// Where the exports go: `Repose exports` in the user's home folder, where a file manager shows it (the
/// app's own data folder is hidden), never the working directory; the app's data folder without a home.
pub fn export_dir() -> PathBuf {
    match std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        Some(home) => PathBuf::from(home).join("Repose exports"),
        None => eframe::storage_dir("Repose")
            .unwrap_or_else(std::env::temp_dir)
            .join("exports"),
    }
}

/// What the last export said, shared with the screenshot callback that writes the PNG.
#[derive(Clone, Default)]
pub struct ExportMessage(Arc<Mutex<Option<String>>>);

impl ExportMessage {
    fn set(&self, m: String) {
        if let Ok(mut slot) = self.0.lock() {
            *slot = Some(m);
        }
    }

    /// The last message, if any.
    pub fn get(&self) -> Option<String> {
        self.0.lock().ok().and_then(|m| m.clone())
    }
}

/// Adds the export menu to a plot's response. `picture` is the part of the window the PNG shows (the
/// plot with its axes), `name` names the files (`name.csv`, `name.png`), `csv` makes the data (a header
/// line, then one row per point).
pub fn menu(
    response: &egui::Response,
    picture: egui::Rect,
    name: &str,
    message: &ExportMessage,
    csv: impl FnOnce() -> String,
) {
    let mut csv = Some(csv);
    response.context_menu(|ui| {
        let mut data = || csv.take().map(|f| f()).unwrap_or_default();
        if ui.button("Copy data as CSV").clicked() {
            ui.ctx().copy_text(data());
            message.set(format!("copied the data of {name} as CSV"));
            ui.close();
        }
        if ui.button("Save data (CSV) and picture (PNG)").clicked() {
            let dir = export_dir();
            let csv_path = dir.join(format!("{name}.csv"));
            let png_path = dir.join(format!("{name}.png"));
            let saved = std::fs::create_dir_all(&dir)
                .and_then(|()| crate::fsutil::atomic_write(&csv_path, data().as_bytes()));
            match saved {
                Ok(()) => {
                    message.set(format!("saved {}", csv_path.display()));
                    save_picture(ui.ctx(), picture, png_path, message.clone());
                }
                Err(e) => message.set(format!("could not save {}: {e}", csv_path.display())),
            }
            ui.close();
        }
    });
}

/// Asks for a screenshot of the window and writes the part under `rect` to `path` when it comes.
fn save_picture(ctx: &egui::Context, rect: egui::Rect, path: PathBuf, message: ExportMessage) {
    let ppp = ctx.pixels_per_point();
    let repaint = ctx.clone();
    ctx.request_screenshot(move |img| {
        let m = match crop_png(&img, rect, ppp, &path) {
            Ok(()) => format!(
                "saved {} and its picture {}",
                path.with_extension("csv").display(),
                path.display()
            ),
            Err(e) => format!("could not save the picture {}: {e}", path.display()),
        };
        message.set(m);
        repaint.request_repaint();
    });
}

fn crop_png(img: &egui::ColorImage, rect: egui::Rect, ppp: f32, path: &Path) -> Result<(), String> {
    let [w, h] = img.size;
    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let full = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
        .ok_or_else(|| "the screenshot's size does not match its pixels".to_string())?;
    let x0 = ((rect.left() * ppp).max(0.0) as u32).min(w as u32);
    let y0 = ((rect.top() * ppp).max(0.0) as u32).min(h as u32);
    let x1 = ((rect.right() * ppp).ceil() as u32).clamp(x0, w as u32);
    let y1 = ((rect.bottom() * ppp).ceil() as u32).clamp(y0, h as u32);
    let part = image::imageops::crop_imm(&full, x0, y0, x1 - x0, y1 - y0).to_image();
    let mut png = std::io::Cursor::new(Vec::new());
    part.write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    crate::fsutil::atomic_write(path, png.get_ref()).map_err(|e| e.to_string())
}

/// CSV text from a header and rows of numbers.
pub fn csv_of(header: &[&str], rows: impl IntoIterator<Item = Vec<f64>>) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable as _;

    use super::*;

    /// The menu on a plot-like widget: "Copy data as CSV" puts the CSV on the clipboard, "Save" writes
    /// it into the export folder and says where (the PNG needs a renderer's screenshot, which the test
    /// harness has not).
    #[test]
    fn the_menu_copies_and_saves_the_data() {
        let message = ExportMessage::default();
        let shown = message.clone();
        let name = format!("test-export-{}", std::process::id());
        let plot_name = name.clone();
        let mut h = Harness::new_ui(move |ui| {
            let r = ui.add(egui::Label::new("a plot").sense(egui::Sense::click()));
            menu(&r, r.rect, &plot_name, &shown, || {
                csv_of(&["x"], [vec![1.5]])
            });
        });
        h.get_by_label("a plot").click_secondary();
        h.run();
        h.get_by_label("Copy data as CSV").click();
        h.step();
        let copied = h
            .output()
            .platform_output
            .commands
            .iter()
            .any(|c| matches!(c, egui::OutputCommand::CopyText(t) if t == "x\n1.5\n"));
        assert!(copied, "{:?}", h.output().platform_output.commands);
        h.get_by_label("a plot").click_secondary();
        h.run();
        h.get_by_label("Save data (CSV) and picture (PNG)").click();
        h.run();
        let csv = export_dir().join(format!("{name}.csv"));
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), "x\n1.5\n");
        assert!(message.get().unwrap().contains(&csv.display().to_string()));
        std::fs::remove_file(&csv).ok();
    }

    #[test]
    fn csv_rows_keep_every_digit() {
        let text = csv_of(&["x", "y"], [vec![0.1, 1.0 / 3.0], vec![2.0, -0.5]]);
        assert_eq!(text, "x,y\n0.1,0.3333333333333333\n2,-0.5\n");
    }
}
