//! The app started from a folder that is not the repository (its own test binary: the working folder
//! is the process's). Its presets and the coal template are built in; a campaign writes its base preset
//! beside its runs.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::time::{Duration, Instant};

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use repose::gui::{App, View};

#[test]
fn the_app_runs_a_campaign_when_started_elsewhere() {
    let dir = std::env::temp_dir().join(format!("repose-gui-elsewhere-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_current_dir(&dir).unwrap();
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut App| app.ui(ui), App::default());
    h.state_mut().workbench.state.view = View::Presets;
    h.run();
    h.get_by_label("Demo preset").click();
    h.run();
    h.state_mut().workbench.state.view = View::Parameters;
    h.run();
    h.get_by_label("N clumps").set_value_accesskit(12.0);
    h.get_by_label("H_cyl").set_value_accesskit(0.2);
    h.run();
    assert!(
        h.state().workbench.preset_error.is_none(),
        "{:?}",
        h.state().workbench.preset_error
    );
    let out = dir.join("campaign");
    h.state_mut().design.out = out.clone();
    h.state_mut().workbench.state.view = View::Design;
    h.run();
    h.get_by_label("Run campaign").click();
    h.run_steps(2);
    assert!(
        h.state().design.running(),
        "{:?}",
        h.state().design.campaign_message
    );
    let start = Instant::now();
    while h.state().design.runs.is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no run finished: {:?}",
            h.state().design.campaign_message
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.get_by_label("Stop campaign").click();
    while h.state().design.running() {
        assert!(
            start.elapsed() < Duration::from_secs(180),
            "the campaign did not stop"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    assert!(out.join("preset.toml").is_file());
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(
        runs.lines().count() >= 2,
        "a finished run in runs.csv: {runs}"
    );
    assert!(h.state().design.rows_source.starts_with("this campaign"));
    assert!(h.state().design.runs.response[0].is_finite());
}
