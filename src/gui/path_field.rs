//! A file chosen by typing its path or with the desktop's file picker. Where no picker can open (no
//! portal, no desktop session), the typed path still works, and a picker that returns nothing says so
//! instead of doing nothing.

use std::path::PathBuf;

use eframe::egui;

/// The state of one path field.
#[derive(Default)]
pub struct PathField {
    /// The typed (or picked) path.
    pub text: String,
    /// What happened last, when it needs saying.
    pub message: Option<String>,
    /// The path an empty field saves to (shown as its hint), when there is a sensible one.
    pub fallback: Option<PathBuf>,
}

/// What the file is for: picking one to read, or naming one to write.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Open an existing file.
    Open,
    /// Save to a (possibly new) file.
    Save,
}

impl PathField {
    /// Shows `label` (the field's accessible name), the path field, "Browse…" and the `action` button.
    /// Returns the path when the action is asked for: the button or Enter in the field, or a file picked.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        label: &str,
        action: &str,
        filter: (&str, &[&str]),
        purpose: Purpose,
    ) -> Option<PathBuf> {
        let mut chosen = None;
        let hint = match &self.fallback {
            Some(p) => format!("empty: {}", p.display()),
            None => "type a path, or Browse…".to_string(),
        };
        ui.horizontal(|ui| {
            let l = ui.label(label);
            let field = ui
                .add(
                    egui::TextEdit::singleline(&mut self.text)
                        .hint_text(hint)
                        .desired_width(260.0),
                )
                .labelled_by(l.id);
            let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui
                .button("Browse…")
                .on_hover_text("the desktop's file picker")
                .clicked()
            {
                let dialog = rfd::FileDialog::new().add_filter(filter.0, filter.1);
                let picked = match purpose {
                    Purpose::Open => dialog.pick_file(),
                    Purpose::Save => dialog.save_file(),
                };
                match picked {
                    Some(p) => {
                        self.text = p.display().to_string();
                        self.message = None;
                        chosen = Some(p);
                    }
                    None => {
                        self.message = Some(
                            "no file was chosen; if no file picker opened (none on this desktop), \
                             type the path in the field"
                                .into(),
                        );
                    }
                }
            }
            if (ui.button(action).clicked() || entered) && chosen.is_none() {
                if self.text.trim().is_empty() {
                    match &self.fallback {
                        Some(p) => {
                            self.message = None;
                            chosen = Some(p.clone());
                        }
                        None => self.message = Some("type a path first".into()),
                    }
                } else {
                    self.message = None;
                    chosen = Some(PathBuf::from(self.text.trim()));
                }
            }
        });
        if let Some(m) = &self.message {
            ui.colored_label(ui.visuals().warn_fg_color, m);
        }
        chosen
    }
}
