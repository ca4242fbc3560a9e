//! Start here: what Repose does, one click to a first lift, what each tab is for, and the keys.

use eframe::egui;

use super::app::{DEMO_NAME, DEMO_PRESET, Origin, View};
use super::workbench::{Command, Workbench, WorkbenchView};

/// What each tab is for, in tab order after this one.
const TABS: [(&str, &str); 8] = [
    (
        "Parameters",
        "the preset as a table: materials, friction, particles, cylinder, contact model, imaging",
    ),
    (
        "Run",
        "launch a lift of the preset and scrub through it in 3D",
    ),
    (
        "Silhouettes",
        "the heap seen from every azimuth, the fitted flanks and their angles",
    ),
    (
        "Design",
        "the factors and levels, a campaign of replicates, range analysis, regression, the inverse solve",
    ),
    (
        "Friction",
        "static friction from inclined-plate angles (μ = tan α) and the virtual tilt test",
    ),
    ("Photo", "the angle of a real heap from a photograph"),
    (
        "Validate",
        "replicates at the calibrated values against the measured angles",
    ),
    (
        "Presets",
        "open, save and switch presets (the paper's and a fast demo are built in)",
    ),
];

/// The keys of the Run view and the app.
const KEYS: [(&str, &str); 5] = [
    ("space", "play or pause the lift"),
    ("Left / Right", "one frame back or on"),
    ("Home / End", "first or last frame"),
    (
        "Ctrl + / Ctrl −",
        "larger or smaller text and widgets (for a projector); Ctrl 0 resets",
    ),
    (
        "drop a file",
        "photos, presets, recordings and runs.csv open in their view",
    ),
];

/// The first view: what the app does, a first lift, the tabs and the keys.
#[derive(Default)]
pub struct StartView;

impl WorkbenchView for StartView {
    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        show(wb, ui);
    }
}

/// Shows the view.
fn show(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.heading("Start here");
    ui.label(
        "Repose calibrates the rolling friction of a bulk material from an angle-of-repose test: it \
         simulates the bottomless-cylinder lift in DEM, measures the heap from many sides, and fits the \
         design of experiments that finds the friction which reproduces the real heap's angle.",
    );
    ui.add_space(8.0);
    if ui
        .button("Run a first lift (the demo preset, seconds)")
        .on_hover_text("loads the built-in demo preset, opens Run and starts its lift")
        .clicked()
    {
        // With unsaved edits the app asks first, and runs the lift once they are discarded.
        wb.open_preset(
            DEMO_PRESET.to_string(),
            Origin::BuiltIn(DEMO_NAME),
            vec![Command::StartLift, Command::Show(View::Run)],
        );
    }
    ui.label(format!(
        "The preset in the app now: {}. The paper preset runs the full 330-clump lift at 0.01 m/s, a few \
         minutes. One heap's angle scatters by a few degrees, so compare parameter sets with replicates \
         (Design, Validate).",
        wb.preset_name()
    ));
    ui.add_space(8.0);
    egui::Grid::new("tabs-help").striped(true).show(ui, |ui| {
        // The tab names end in a colon: the tabs above keep their labels to themselves.
        for (tab, what) in TABS {
            ui.strong(format!("{tab}:"));
            ui.label(what);
            ui.end_row();
        }
    });
    ui.add_space(8.0);
    ui.strong("Keys");
    egui::Grid::new("keys-help").show(ui, |ui| {
        for (key, what) in KEYS {
            ui.monospace(key);
            ui.label(what);
            ui.end_row();
        }
    });
}
