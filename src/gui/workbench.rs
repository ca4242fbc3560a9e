//! What every view shares (rerun's `ViewerContext` in small): the persisted state, the preset being
//! edited, the lift on show, the repaint handle for background jobs, and the queue of commands a view
//! sends to the app. A view changes its own state directly and the shared state through the workbench;
//! what needs another view (show a tab, start a lift in Run, open a file in the view that reads it,
//! answer an Apply) goes through [`Command`], which the app carries out after the frame's views.

use std::fmt;
use std::path::PathBuf;

use eframe::egui;

use super::app::{AppState, Origin, View};
use super::shown_lift::ShownLift;
use crate::experiment::preset::fields::Field;
use crate::experiment::preset::text as preset_text;
use crate::experiment::preset::{LoadedPreset, Preset, PresetError};

/// What a view asks of the app (carried out after the frame's views, in the order sent).
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Set preset values by dotted key; the app answers the view `from` with what it did
    /// ([`WorkbenchView::applied`]).
    ApplyToPreset {
        /// The view that asked (and shows the answer).
        from: View,
        /// Dotted preset keys and their values, SI.
        sets: Vec<(String, f64)>,
    },
    /// Start a lift of the app's preset in Run.
    StartLift,
    /// Open a file in the view that reads it, chosen by its extension.
    Open(PathBuf),
    /// Bring a view to the front.
    Show(View),
}

/// The answer to [`Command::ApplyToPreset`].
#[derive(Clone, Debug, PartialEq)]
pub enum Applied {
    /// Every value set, and the preset is valid.
    Done(Vec<(String, f64)>),
    /// Every value set, but the preset is now refused for this reason.
    Refused(Vec<(String, f64)>, PresetError),
    /// A key that is not a number of the preset; nothing was set.
    UnknownKey(String),
}

impl Applied {
    /// Whether the answer is a failure (shown in the theme's error colour).
    pub fn failed(&self) -> bool {
        !matches!(self, Applied::Done(_))
    }

    /// Shows the answer as one line, a failure in the theme's error colour.
    pub fn show(&self, ui: &mut egui::Ui) {
        if self.failed() {
            ui.colored_label(ui.visuals().error_fg_color, self.to_string());
        } else {
            ui.label(self.to_string());
        }
    }
}

impl fmt::Display for Applied {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |sets: &[(String, f64)]| {
            sets.iter()
                .map(|(k, v)| format!("{k} = {v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            Applied::Done(sets) => write!(
                f,
                "applied {} to the preset (Parameters shows it; save it in Presets)",
                list(sets)
            ),
            Applied::Refused(sets, e) => write!(
                f,
                "applied {}, but the preset is now refused: {e}",
                list(sets)
            ),
            Applied::UnknownKey(key) => write!(f, "cannot apply {key}: not a number of the preset"),
        }
    }
}

/// A question the app asks before it discards something.
#[derive(Clone, Debug, PartialEq)]
pub enum Confirm {
    /// Replace the edited preset by this text (and its origin), then carry out these commands.
    ReplacePreset(String, Origin, Vec<Command>),
}

/// The state the views share.
pub struct Workbench {
    /// Persisted state.
    pub state: AppState,
    /// The preset parsed from `state.preset_text` (the last readable one when the text is not).
    pub preset: Preset,
    /// Why the preset is refused, if it is.
    pub preset_error: Option<PresetError>,
    /// The lift the Run and Silhouettes views show.
    pub lift: ShownLift,
    /// Repaint handle for background jobs (None in tests).
    pub repaint: Option<egui::Context>,
    /// A pending confirmation.
    pub confirm: Option<Confirm>,
    commands: Vec<Command>,
}

/// A view of the app (egui's demo `View`, over the shared [`Workbench`]).
pub trait WorkbenchView {
    /// Takes what the view's background job sent since the last frame (every view, every frame, shown
    /// or not, so a job's results are there when its view is opened).
    fn poll(&mut self, _wb: &mut Workbench) {}

    /// Lays the view out in the central panel.
    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench);

    /// The answer to this view's [`Command::ApplyToPreset`].
    fn applied(&mut self, _answer: Applied) {}
}

impl Workbench {
    /// A workbench over a persisted state: its preset parsed, or the built-in paper preset with the
    /// reason the state's text is refused.
    pub fn new(state: AppState, repaint: Option<egui::Context>) -> Self {
        let (preset, preset_error) = match Preset::parse(&state.preset_text, "preset", &[]) {
            Ok(p) => (p, None),
            Err(e) => (super::app::paper_preset(), Some(e)),
        };
        Self {
            preset,
            preset_error,
            state,
            lift: ShownLift::default(),
            repaint,
            confirm: None,
            commands: Vec::new(),
        }
    }

    /// Queues a command for the app.
    pub fn send(&mut self, command: Command) {
        self.commands.push(command);
    }

    /// The queued commands, in the order sent (the queue is left empty).
    pub fn take_commands(&mut self) -> Vec<Command> {
        std::mem::take(&mut self.commands)
    }

    /// Parses edited preset text; keeps the last readable preset when it cannot be read.
    pub fn set_preset_text(&mut self, text: String) {
        // A readable text's numbers are shown even when one is out of range (the table flags it); a text
        // that cannot be read leaves the last readable preset, which Parameters then shows locked.
        match Preset::read_unchecked(&text, "preset", &[]) {
            Ok(p) => {
                self.preset_error = p.validate("preset").err();
                self.preset = p;
            }
            Err(e) => self.preset_error = Some(e),
        }
        self.state.preset_text = text;
    }

    /// Whether the preset text cannot be read at all (the table then shows the last readable preset).
    pub fn preset_text_unreadable(&self) -> bool {
        matches!(
            self.preset_error,
            Some(PresetError::Malformed { .. } | PresetError::Unreadable { .. })
        )
    }

    /// Replaces the preset (no question asked).
    pub fn replace_preset(&mut self, text: String, origin: Origin) {
        self.set_preset_text(text);
        match origin {
            Origin::File(path) => self.state.preset_path = Some(path),
            Origin::BuiltIn(name) => {
                self.state.preset_path = None;
                self.state.preset_name = name.to_string();
            }
        }
        self.state.dirty = false;
    }

    /// Replaces the preset and then carries out `then`, asking first when there are unsaved edits (a
    /// "keep editing" answer drops `then` too).
    pub fn open_preset(&mut self, text: String, origin: Origin, then: Vec<Command>) {
        if self.state.dirty {
            self.confirm = Some(Confirm::ReplacePreset(text, origin, then));
        } else {
            self.replace_preset(text, origin);
            self.commands.extend(then);
        }
    }

    /// The name of the preset in the app: its file, or the built-in it started from.
    pub fn preset_name(&self) -> String {
        self.state.preset_path.as_ref().map_or_else(
            || self.state.preset_name.clone(),
            |p| p.display().to_string(),
        )
    }

    /// The app's preset ready to run (templates found beside its file, else built in), or why it cannot
    /// run: the field that is out of range, as the preset check names it.
    pub fn runnable_preset(&self) -> Result<LoadedPreset, String> {
        if let Some(e) = &self.preset_error {
            return Err(e.to_string());
        }
        Ok(LoadedPreset::in_memory(
            self.preset.clone(),
            self.state.preset_path.as_deref(),
        ))
    }

    /// Sets preset values by dotted key (the Apply buttons): all of them, or none when a key is not a
    /// number of the preset.
    pub fn apply(&mut self, sets: &[(String, f64)]) -> Applied {
        let mut fields = Vec::with_capacity(sets.len());
        for (key, value) in sets {
            match Field::named(key) {
                Some(field) => fields.push((field, *value)),
                None => return Applied::UnknownKey(key.clone()),
            }
        }
        for (field, value) in fields {
            field.set(&mut self.preset, value);
        }
        self.preset_edited();
        match &self.preset_error {
            Some(e) => Applied::Refused(sets.to_vec(), e.clone()),
            None => Applied::Done(sets.to_vec()),
        }
    }

    /// Writes the edited preset struct back to the text (after a table edit).
    pub fn preset_edited(&mut self) {
        self.preset_error = self.preset.validate("preset").err();
        // The text keeps its comments and spellings; only a text that cannot be read (the table is then
        // locked, so this is a fallback) is written afresh.
        let text = preset_text::with_values_of(&self.state.preset_text, &self.preset)
            .or_else(|_| toml::to_string_pretty(&self.preset));
        if let Ok(text) = text {
            self.state.preset_text = text;
        }
        self.state.dirty = true;
    }

    /// Puts a path at the head of the recent files (ten kept).
    pub fn remember(&mut self, path: &PathBuf) {
        self.state.recent.retain(|p| p != path);
        self.state.recent.insert(0, path.clone());
        self.state.recent.truncate(10);
    }
}
