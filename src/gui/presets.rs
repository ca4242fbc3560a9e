//! Presets: open and save preset files with native dialogs, recent files, the built-in presets.

use std::path::PathBuf;

use eframe::egui;

use super::app::{App, DEMO_NAME, DEMO_PRESET, Origin, PAPER_NAME, PAPER_PRESET};
use super::path_field::{PathField, Purpose};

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

fn remember(app: &mut App, path: &PathBuf) {
    app.state.recent.retain(|p| p != path);
    app.state.recent.insert(0, path.clone());
    app.state.recent.truncate(10);
}

/// A typed path made absolute against the folder the app was started in, so that a recent file opens
/// from wherever the app starts next and a message says where a file went.
fn absolute(path: PathBuf) -> PathBuf {
    std::path::absolute(&path).unwrap_or(path)
}

/// Opens a preset file.
pub fn open_file(app: &mut App, path: PathBuf) {
    let path = absolute(path);
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            remember(app, &path);
            app.open_preset(text, Origin::File(path));
        }
        Err(e) => app.presets.message = Some(format!("{}: {e}", path.display())),
    }
}

/// Saves the preset to `path` atomically.
pub fn save_to(app: &mut App, path: PathBuf) {
    let path = absolute(path);
    match crate::fsutil::atomic_write(&path, app.state.preset_text.as_bytes()) {
        Ok(()) => {
            app.presets.message = Some(format!("saved {}", path.display()));
            remember(app, &path);
            app.state.preset_path = Some(path);
            app.state.dirty = false;
        }
        Err(e) => app.presets.message = Some(format!("{}: {e}", path.display())),
    }
}

/// Shows the view.
pub fn ui(app: &mut App, ui: &mut egui::Ui) {
    if let Some(p) = app.presets.open_field.ui(
        ui,
        "preset file",
        "Open preset",
        ("TOML", &["toml"]),
        Purpose::Open,
    ) {
        open_file(app, p);
    }
    let can_save = app.preset_error.is_none();
    // The row stays where it is when the preset is refused, and says why it does not save.
    if let Some(p) =
        app.presets
            .save_field
            .ui(ui, "save as", "Save as", ("TOML", &["toml"]), Purpose::Save)
    {
        match &app.preset_error {
            None => save_to(app, p),
            Some(e) => {
                app.presets.message = Some(format!("not saved: fix the preset first ({e})"));
            }
        }
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(can_save, egui::Button::new("Save"))
            .on_disabled_hover_text("fix the flagged value first")
            .clicked()
        {
            match app.state.preset_path.clone() {
                Some(p) => save_to(app, p),
                None => {
                    app.presets.message =
                        Some("a built-in preset has no file yet: give one under “save as”".into());
                }
            }
        }
        if ui
            .button("Paper preset")
            .on_hover_text("paper-anthracite.toml: Table 1, the calibrated friction, 0.01 m/s")
            .clicked()
        {
            app.open_preset(PAPER_PRESET.to_string(), Origin::BuiltIn(PAPER_NAME));
        }
        if ui
            .button("Demo preset")
            .on_hover_text("demo-fast.toml: soft coal, fast lift, a run in seconds")
            .clicked()
        {
            app.open_preset(DEMO_PRESET.to_string(), Origin::BuiltIn(DEMO_NAME));
        }
    });
    if let Some(m) = &app.presets.message {
        ui.label(m);
    }
    ui.heading("Recent files");
    let recent = app.state.recent.clone();
    for p in recent {
        if ui.link(p.display().to_string()).clicked() {
            open_file(app, p);
        }
    }
    let heading = ui.heading("Preset text");
    // One status line whether the text is valid or not, so the editor below never moves as you type;
    // the editor's id is fixed too, so a line appearing above it cannot take its focus (and a keystroke).
    match &app.preset_error {
        Some(e) => ui.colored_label(ui.visuals().error_fg_color, e.to_string()),
        None => ui.label(egui::RichText::new("valid preset").weak()),
    };
    let mut text = app.state.preset_text.clone();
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
        app.set_preset_text(text);
        app.state.dirty = true;
    }
}
