//! Presets: open and save preset files with native dialogs, recent files, the built-in presets.

use std::path::PathBuf;

use eframe::egui;

use super::app::{DEMO_NAME, DEMO_PRESET, Origin, PAPER_NAME, PAPER_PRESET};
use super::path_field::{PathField, Purpose};
use super::workbench::{Workbench, WorkbenchView};

/// State of the view.
#[derive(Default)]
pub struct PresetsView {
    /// The last message (saved, refused, …).
    pub message: Option<String>,
    /// The preset to open.
    pub open_field: PathField,
    /// Where to save the preset.
    pub save_field: PathField,
}

/// A typed path made absolute against the folder the app was started in, so that a recent file opens
/// from wherever the app starts next and a message says where a file went.
fn absolute(path: PathBuf) -> PathBuf {
    std::path::absolute(&path).unwrap_or(path)
}

impl PresetsView {
    /// Opens a preset file (asking first when the preset has unsaved edits).
    pub fn open_file(&mut self, wb: &mut Workbench, path: PathBuf) {
        let path = absolute(path);
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                wb.remember(&path);
                wb.open_preset(text, Origin::File(path), Vec::new());
            }
            Err(e) => self.message = Some(format!("{}: {e}", path.display())),
        }
    }

    /// Saves the preset to `path` atomically.
    fn save_to(&mut self, wb: &mut Workbench, path: PathBuf) {
        let path = absolute(path);
        match crate::fsutil::atomic_write(&path, wb.state.preset_text.as_bytes()) {
            Ok(()) => {
                self.message = Some(format!("saved {}", path.display()));
                wb.remember(&path);
                wb.state.preset_path = Some(path);
                wb.state.dirty = false;
            }
            Err(e) => self.message = Some(format!("{}: {e}", path.display())),
        }
    }
}

impl WorkbenchView for PresetsView {
    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        show(self, wb, ui);
    }
}

/// Shows the view.
fn show(view: &mut PresetsView, wb: &mut Workbench, ui: &mut egui::Ui) {
    if let Some(p) = view.open_field.ui(
        ui,
        "preset file",
        "Open preset",
        ("TOML", &["toml"]),
        Purpose::Open,
    ) {
        view.open_file(wb, p);
    }
    let can_save = wb.preset_error.is_none();
    // The row stays where it is when the preset is refused, and says why it does not save.
    if let Some(p) =
        view.save_field
            .ui(ui, "save as", "Save as", ("TOML", &["toml"]), Purpose::Save)
    {
        match &wb.preset_error {
            None => view.save_to(wb, p),
            Some(e) => {
                view.message = Some(format!("not saved: fix the preset first ({e})"));
            }
        }
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(can_save, egui::Button::new("Save"))
            .on_disabled_hover_text("fix the flagged value first")
            .clicked()
        {
            match wb.state.preset_path.clone() {
                Some(p) => view.save_to(wb, p),
                None => {
                    view.message =
                        Some("a built-in preset has no file yet: give one under “save as”".into());
                }
            }
        }
        if ui
            .button("Paper preset")
            .on_hover_text("paper-anthracite.toml: Table 1, the calibrated friction, 0.01 m/s")
            .clicked()
        {
            wb.open_preset(
                PAPER_PRESET.to_string(),
                Origin::BuiltIn(PAPER_NAME),
                Vec::new(),
            );
        }
        if ui
            .button("Demo preset")
            .on_hover_text("demo-fast.toml: soft coal, fast lift, a run in seconds")
            .clicked()
        {
            wb.open_preset(
                DEMO_PRESET.to_string(),
                Origin::BuiltIn(DEMO_NAME),
                Vec::new(),
            );
        }
    });
    if let Some(m) = &view.message {
        ui.label(m);
    }
    ui.heading("Recent files");
    let recent = wb.state.recent.clone();
    for p in recent {
        if ui.link(p.display().to_string()).clicked() {
            view.open_file(wb, p);
        }
    }
    let heading = ui.heading("Preset text");
    // One status line whether the text is valid or not, so the editor below never moves as you type;
    // the editor's id is fixed too, so a line appearing above it cannot take its focus (and a keystroke).
    match &wb.preset_error {
        Some(e) => ui.colored_label(ui.visuals().error_fg_color, e.to_string()),
        None => ui.label(egui::RichText::new("valid preset").weak()),
    };
    let mut text = wb.state.preset_text.clone();
    let resp = egui::ScrollArea::vertical()
        .id_salt("preset-text-scroll")
        .show(ui, |ui| {
            ui.add(
                egui::TextEdit::multiline(&mut text)
                    .id_salt("preset-text-editor")
                    .code_editor()
                    .desired_width(f32::INFINITY),
            )
            .labelled_by(heading.id)
        })
        .inner;
    if resp.changed() {
        wb.set_preset_text(text);
        wb.state.dirty = true;
    }
}
