//! The app driven as a person would (egui_kittest, no renderer, no display).
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::time::{Duration, Instant};

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use repose::gui::{App, Applied, Command, View};

/// The app on its Parameters view (a first launch opens on Start).
fn harness() -> Harness<'static, App> {
    let mut h = fresh_harness();
    h.state_mut().workbench.state.view = View::Parameters;
    h.run();
    h
}

fn fresh_harness() -> Harness<'static, App> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut App| app.ui(ui), App::default())
}

fn open(h: &mut Harness<'static, App>, view: &str) {
    h.get_by_label(view).click();
    h.run();
}

/// Steps the app until `done` holds, failing with `what` after `limit`; `each` runs after every step.
fn step_until(
    h: &mut Harness<'static, App>,
    limit: Duration,
    what: &str,
    done: impl Fn(&App) -> bool,
    mut each: impl FnMut(&App),
) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(start.elapsed() < limit, "{what}");
        std::thread::sleep(Duration::from_millis(20));
        h.step();
        each(h.state());
    }
}

#[test]
fn editing_a_parameter_changes_the_preset_and_flags_bad_values() {
    let mut h = harness();
    h.get_by_label("μr_cc (A)").set_value_accesskit(0.03);
    h.run();
    assert_eq!(
        h.state()
            .workbench
            .preset
            .interactions
            .coal_coal
            .rolling_friction,
        0.03
    );
    assert!(
        h.state().workbench.state.dirty,
        "an edit marks the preset unsaved"
    );
    assert!(
        h.state()
            .workbench
            .state
            .preset_text
            .contains("rolling_friction = 0.03")
    );
    h.get_by_label("ν_coal").set_value_accesskit(0.6);
    h.run();
    let err = h
        .state()
        .workbench
        .preset_error
        .as_ref()
        .map(ToString::to_string)
        .unwrap_or_default();
    assert!(
        err.contains("materials.coal.poisson") && err.contains("0.5"),
        "{err}"
    );
    // The refusal is shown in place, next to the field.
    assert!(
        h.query_all_by_label_contains("materials.coal.poisson = 0.6")
            .next()
            .is_some()
    );
}

#[test]
fn unsaved_edits_are_not_discarded_without_asking() {
    let mut h = harness();
    h.get_by_label("μr_cc (A)").set_value_accesskit(0.02);
    h.run();
    open(&mut h, "Presets");
    h.get_by_label("Demo preset").click();
    h.run();
    assert!(
        h.query_by_label("Discard edits").is_some(),
        "the app asks first"
    );
    assert_eq!(
        h.state()
            .workbench
            .preset
            .interactions
            .coal_coal
            .rolling_friction,
        0.02
    );
    // The question is modal: a click beside it reaches no tab and only dismisses it, keeping the edits.
    h.get_by_label("Run").click();
    h.run();
    assert_eq!(
        h.state().workbench.state.view,
        View::Presets,
        "the dialog blocks the tabs"
    );
    assert!(h.query_by_label("Discard edits").is_none());
    assert_eq!(
        h.state()
            .workbench
            .preset
            .interactions
            .coal_coal
            .rolling_friction,
        0.02
    );
    h.get_by_label("Demo preset").click();
    h.run();
    h.get_by_label("Keep editing").click();
    h.run();
    assert_eq!(
        h.state()
            .workbench
            .preset
            .interactions
            .coal_coal
            .rolling_friction,
        0.02
    );
    h.get_by_label("Demo preset").click();
    h.run();
    h.get_by_label("Discard edits").click();
    h.run();
    assert_eq!(
        h.state().workbench.preset.materials.coal.shear_modulus_pa,
        2e6,
        "the demo preset is loaded"
    );
}

#[test]
fn the_first_lift_asks_about_unsaved_edits_and_then_runs() {
    let mut h = harness();
    h.get_by_label("μr_cc (A)").set_value_accesskit(0.02);
    h.run();
    open(&mut h, "Start");
    h.get_by_label("Run a first lift (the demo preset, seconds)")
        .click();
    h.run();
    assert!(h.query_by_label("Discard edits").is_some(), "asked first");
    assert!(!h.state().run.running(), "nothing runs before the answer");
    h.get_by_label("Discard edits").click();
    h.run();
    // The button's follow-up (start the lift, show Run) is carried out once the edits are discarded.
    assert_eq!(h.state().workbench.state.view, View::Run);
    assert!(h.state().run.running(), "the demo lift runs");
    assert_eq!(
        h.state().workbench.preset.materials.coal.shear_modulus_pa,
        2e6
    );
    h.state_mut().run.cancel();
}

#[test]
fn an_apply_is_answered_to_the_view_that_asked_and_sets_all_or_nothing() {
    let mut h = harness();
    let before = h.state().workbench.preset.clone();
    h.state_mut().workbench.send(Command::ApplyToPreset {
        from: View::Friction,
        sets: vec![
            ("interactions.coal_coal.static_friction".into(), 0.6),
            ("interactions.coal_coal.no_such_number".into(), 1.0),
        ],
    });
    h.run();
    assert_eq!(
        h.state().friction.applied,
        Some(Applied::UnknownKey(
            "interactions.coal_coal.no_such_number".into()
        ))
    );
    assert_eq!(h.state().workbench.preset, before, "nothing set");
    assert!(
        h.state().design.applied.is_none(),
        "only the asking view is answered"
    );
    h.state_mut().workbench.send(Command::ApplyToPreset {
        from: View::Design,
        sets: vec![("interactions.coal_coal.static_friction".into(), 0.6)],
    });
    h.run();
    assert!(matches!(&h.state().design.applied, Some(Applied::Done(s)) if s.len() == 1));
    assert_eq!(
        h.state()
            .workbench
            .preset
            .interactions
            .coal_coal
            .static_friction,
        0.6
    );
    // A value out of range is set (the table flags it) and the answer says the preset is refused.
    h.state_mut().workbench.send(Command::ApplyToPreset {
        from: View::Calibrate,
        sets: vec![("materials.coal.poisson".into(), 0.7)],
    });
    h.run();
    let answer = h.state().calibrate.applied.clone().unwrap();
    assert!(
        answer.failed() && answer.to_string().contains("poisson"),
        "{answer}"
    );
    assert!(h.state().workbench.runnable_preset().is_err());
}

#[test]
fn a_tiny_run_shows_progress_a_result_and_scrubs() {
    let mut h = harness();
    open(&mut h, "Presets");
    h.get_by_label("Demo preset").click();
    h.run();
    open(&mut h, "Parameters");
    h.get_by_label("N clumps").set_value_accesskit(12.0);
    h.get_by_label("H_cyl").set_value_accesskit(0.2);
    h.run();
    assert_eq!(h.state().workbench.preset.particles.count, 12);
    open(&mut h, "Run");
    h.get_by_label("Run lift").click();
    h.run_steps(2);
    let mut saw_progress = false;
    step_until(
        &mut h,
        Duration::from_secs(120),
        "the tiny run did not finish",
        |a| a.run.result.is_some(),
        |a| saw_progress |= a.run.progress.is_some(),
    );
    h.run_steps(3);
    assert!(saw_progress, "progress is shown while it runs");
    let result = h.state().run.result.clone().unwrap().unwrap();
    assert_eq!(result.clumps + result.removed, 12);
    // The heap's angle says what it is, beside the paper's four-flank angle with its own mean.
    let header = format!(
        "θ = {:.2}°, the heap's angle: the mean of its {} flanks seen from {} azimuths",
        result.angle_deg,
        result.azimuth_flanks.len(),
        result.azimuths
    );
    assert!(
        h.query_all_by_label_contains(&header).next().is_some()
            && h.query_all_by_label_contains(&format!(
                "(mean {:.2}°)",
                result.paper_views_angle_deg
            ))
            .next()
            .is_some(),
        "{header}"
    );
    assert!(
        h.query_all_by_label_contains("θ = ").next().is_some(),
        "the angle is shown"
    );
    let n = h.state().workbench.lift.frames.len();
    assert!(n > 10);
    assert_eq!(
        h.state().workbench.lift.frame,
        n - 1,
        "follows the newest frame"
    );
    // The list of finished runs has it, with its final +X profile to overlay.
    let runs = &h.state().run.finished_runs;
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0].heap.angle_deg, result.angle_deg);
    assert!(runs[0].profile.as_ref().is_some_and(|p| p.len() > 10));
    // "Save picture" writes the 3D view as a PNG to the typed path.
    let picture = std::env::temp_dir().join(format!("repose-gui-scene-{}.png", std::process::id()));
    std::fs::remove_file(&picture).ok();
    h.state_mut().run.picture_field.text = picture.display().to_string();
    h.run();
    h.get_by_label("Save picture").click();
    h.run();
    let png = image::open(&picture)
        .expect("a PNG of the 3D view")
        .to_rgb8();
    assert!(png.width() > 100 && png.height() > 100);
    std::fs::remove_file(&picture).ok();
    h.key_press(egui::Key::Home);
    h.run();
    assert_eq!(
        h.state().workbench.lift.frame,
        0,
        "Home goes to the first frame"
    );
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(
        h.state().workbench.lift.frame,
        1,
        "the right arrow steps one frame"
    );
    // The Silhouettes view measures the frame shown.
    h.key_press(egui::Key::End);
    h.run();
    assert_eq!(h.state().workbench.lift.frame, n - 1);
    open(&mut h, "Silhouettes");
    assert!(
        h.state()
            .silhouettes
            .angles
            .as_ref()
            .is_ok_and(|a| a.len() == 4),
        "{:?}",
        h.state().silhouettes.angles
    );
    // Its frame selector moves the frame shown; the first frame (the fill's start) has no heap to fit
    // but still shows its silhouettes.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "frame")
        .set_value_accesskit(0.0);
    h.run_steps(2);
    assert_eq!(h.state().workbench.lift.frame, 0);
    assert!(!h.state().workbench.lift.follow);
    h.get_by_label("last").click();
    h.run_steps(2);
    assert_eq!(h.state().workbench.lift.frame, n - 1);
    // Dragging the upper band line down to 55 % of the heap height makes a manual band and re-measures.
    let before = h.state().silhouettes.angles.clone();
    let height = result.heap_height_m[0];
    h.state_mut().silhouettes.drag_to(0, 0.55 * height);
    h.run_steps(2);
    assert!(!h.state().silhouettes.from_preset);
    assert!(
        (h.state().silhouettes.high_fraction - 0.55).abs() < 1e-9,
        "{}",
        h.state().silhouettes.high_fraction
    );
    assert_ne!(
        h.state().silhouettes.angles,
        before,
        "the angles follow the band"
    );
    // The edge not dragged keeps the run's rule (not a zeroed field).
    let rule = h.state().silhouettes.run_band.unwrap();
    assert_eq!(h.state().silhouettes.low_fraction, rule.low_fraction);
    assert_eq!(h.state().silhouettes.low_m, rule.floor);
    // Ticking "band of the run" again shows the run's rule in the fields and its angles again.
    h.state_mut().silhouettes.from_preset = true;
    h.run_steps(2);
    assert_eq!(h.state().silhouettes.high_fraction, rule.high_fraction);
    assert_eq!(h.state().silhouettes.angles, before);
}

#[test]
fn design_levels_edit_and_the_table_3_analysis_reads_in_the_tables() {
    let mut h = harness();
    open(&mut h, "Design");
    // The paper's Table 3 is loaded by default: the regression table shows Eq. 12 as recomputed.
    assert!(
        h.query_by_label("119.5000").is_some(),
        "A coefficient in the table"
    );
    assert!(
        h.query_by_label("24.8492").is_some(),
        "intercept in the table"
    );
    assert!(
        h.query_all_by_label_contains("A = 0.0479").next().is_some(),
        "inverse solve with B = 0.03"
    );
    let node = h.get_all_by_label("levels").next().unwrap();
    node.focus();
    node.type_text(", 0.07");
    h.run();
    assert_eq!(
        h.state().design.design.as_ref().unwrap().factors[0].levels,
        vec![0.01, 0.03, 0.05, 0.07]
    );
    assert!(
        h.state().workbench.state.design_text.contains("0.07"),
        "the edit reaches the design file text"
    );
}

#[test]
fn every_view_opens() {
    let mut h = harness();
    for v in View::ALL {
        open(&mut h, v.label());
        assert_eq!(h.state().workbench.state.view, v);
    }
}

/// The demo preset, shrunk to a lift of about a second.
fn tiny_demo(h: &mut Harness<'static, App>) {
    open(h, "Presets");
    h.get_by_label("Demo preset").click();
    h.run();
    open(h, "Parameters");
    h.get_by_label("N clumps").set_value_accesskit(12.0);
    h.get_by_label("H_cyl").set_value_accesskit(0.2);
    h.run();
}

/// The tiny demo run from the Run view, to its end.
fn tiny_lift(h: &mut Harness<'static, App>) {
    tiny_demo(h);
    open(h, "Run");
    h.get_by_label("Run lift").click();
    h.run_steps(2);
    step_until(
        h,
        Duration::from_secs(120),
        "the tiny run did not finish",
        |a| a.run.result.is_some(),
        |_| {},
    );
}

#[test]
fn the_header_names_the_loaded_preset() {
    let mut h = harness();
    assert!(h.query_by_label("built-in paper preset").is_some());
    open(&mut h, "Presets");
    h.get_by_label("Demo preset").click();
    h.run();
    assert!(h.query_by_label("built-in demo preset").is_some());
    assert!(h.query_by_label("built-in paper preset").is_none());
}

#[test]
fn an_invalid_value_blocks_every_run_and_says_which() {
    let mut h = harness();
    tiny_demo(&mut h);
    h.get_by_label("μr_cc (A)").set_value_accesskit(-1.0);
    h.run();
    assert!(h.state().workbench.preset_error.is_some(), "−1 is refused");
    for (view, button) in [
        ("Run", "Run lift"),
        ("Validate", "Run replicates"),
        ("Design", "Run campaign"),
        ("Calibrate", "Start calibration"),
        ("Friction", "Virtual tilt test"),
    ] {
        open(&mut h, view);
        h.get_by_label(button).click();
        h.run_steps(3);
        assert!(
            h.query_all_by_label_contains("cannot run:")
                .next()
                .is_some()
                && h.query_all_by_label_contains("interactions.coal_coal.rolling_friction")
                    .next()
                    .is_some(),
            "{view} says why it cannot run, naming the field"
        );
    }
    assert!(h.state().run.result.is_none() && !h.state().run.running());
    assert!(!h.state().design.running());
}

#[test]
fn the_design_campaign_runs_the_loaded_preset_and_stops_when_asked() {
    let out = std::env::temp_dir().join(format!("repose-gui-campaign-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let mut h = harness();
    tiny_demo(&mut h);
    h.state_mut().design.out = out.clone();
    open(&mut h, "Design");
    h.get_by_label("Run campaign").click();
    h.run_steps(2);
    step_until(
        &mut h,
        Duration::from_secs(120),
        "no run finished",
        |a| !a.design.runs.is_empty(),
        |_| {},
    );
    // The campaign's base preset is the loaded (demo, shrunk) preset, not the design file's.
    let base = std::fs::read_to_string(out.join("preset.toml")).unwrap();
    let base: repose::experiment::preset::Preset = toml::from_str(&base).unwrap();
    assert_eq!(base.materials.coal.shear_modulus_pa, 2e6);
    assert_eq!(base.particles.count, 12);
    h.get_by_label("Stop campaign").click();
    // One lift's cancel check comes every fraction of a simulated second: well within this.
    step_until(
        &mut h,
        Duration::from_secs(20),
        "the campaign did not stop",
        |a| !a.design.running(),
        |_| {},
    );
    h.run_steps(2);
    let finished = h.state().design.runs.len();
    assert!(finished < 27, "stopped before the end: {finished} runs");
    let message = h
        .state()
        .design
        .campaign_message
        .clone()
        .unwrap_or_default();
    assert!(message.contains("stopped on request"), "{message}");
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        finished + 1,
        "every finished run is kept"
    );
    // The message speaks of the app, not of CLI flags, and names the file.
    assert!(!message.contains("--resume"), "{message}");
    assert!(message.contains("runs.csv"), "{message}");
    // Run campaign again carries on, showing the runs it already has.
    h.get_by_label("Run campaign").click();
    h.run_steps(2);
    step_until(
        &mut h,
        Duration::from_secs(20),
        "the earlier runs are not shown",
        |a| a.design.runs.len() >= finished,
        |_| {},
    );
    h.get_by_label("Stop campaign").click();
    step_until(
        &mut h,
        Duration::from_secs(20),
        "the campaign did not stop again",
        |a| !a.design.running(),
        |_| {},
    );
    h.run_steps(2);
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), h.state().design.runs.len() + 1);
    std::fs::remove_dir_all(&out).ok();
}

/// Checks that every redraw asked for in the last frame comes from a job's events (throttled in
/// `jobs.rs`), none from a view or a spinner; returns how many came from jobs.
fn redraws_asked_by_jobs_only(h: &Harness<'static, App>) -> u32 {
    let mut from_jobs = 0;
    for cause in h.ctx.repaint_causes() {
        let cause = format!("{cause:?}");
        let from_a_job = cause.contains("src/gui/jobs.rs");
        assert!(
            from_a_job || !(cause.contains("src/gui/") || cause.contains("spinner")),
            "a redraw asked for by something other than a job's events: {cause}"
        );
        from_jobs += u32::from(from_a_job);
    }
    from_jobs
}

/// How soon the app asked to be drawn again after the last frame.
fn repaint_delay(h: &Harness<'static, App>) -> Duration {
    h.output().viewport_output[&egui::ViewportId::ROOT].repaint_delay
}

#[test]
fn the_app_redraws_only_when_something_changed() {
    let mut h = harness();
    h.run();
    h.step();
    assert!(
        repaint_delay(&h) > Duration::from_secs(1),
        "idle: no redraw asked"
    );
    // With the real context, as in the app: a running job's events ask for a redraw, throttled.
    let ctx = h.ctx.clone();
    h.state_mut().workbench.repaint = Some(ctx);
    tiny_demo(&mut h);
    h.get_by_label("N clumps").set_value_accesskit(80.0);
    h.run();
    open(&mut h, "Run");
    h.get_by_label("Run lift").click();
    h.step();
    step_until(
        &mut h,
        Duration::from_secs(120),
        "the lift did not finish",
        |a| a.run.result.is_some(),
        |_| {},
    );
    // Over a second lift, now that the first has shown its result: every redraw the app asks for comes
    // from the job's events, which ask for one within 0.1 s (`jobs::REPAINT_AFTER`, egui keeping the
    // earliest deadline, so at most about ten a second); no view asks to be drawn again at once.
    h.get_by_label("Run lift").click();
    h.step();
    let mut frames = 0u32;
    let mut from_jobs = 0u32;
    while h.state().run.running() {
        std::thread::sleep(Duration::from_millis(10));
        h.step();
        frames += 1;
        from_jobs += redraws_asked_by_jobs_only(&h);
    }
    assert!(
        frames > 10,
        "the lift ran long enough to tell: {frames} frames"
    );
    assert!(from_jobs > 0, "the lift's events ask for redraws");
}

#[test]
fn validate_replicates_redraw_only_on_their_events_and_cancel() {
    let mut h = harness();
    let ctx = h.ctx.clone();
    h.state_mut().workbench.repaint = Some(ctx);
    tiny_demo(&mut h);
    h.get_by_label("N clumps").set_value_accesskit(80.0);
    h.run();
    open(&mut h, "Validate");
    h.get_by_label("Run replicates").click();
    h.step();
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(10));
        h.step();
        redraws_asked_by_jobs_only(&h);
    }
    h.get_by_label("Cancel").click();
    h.step();
    step_until(
        &mut h,
        Duration::from_secs(20),
        "the replicates did not stop",
        |a| a.validate.runs.len() < 3 && !a.validate.running(),
        |_| {},
    );
}

/// A dark 30° cone on a light background, as a photo file.
fn cone_photo(name: &str) -> std::path::PathBuf {
    let (w, h, base) = (600u32, 300u32, 260u32);
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        let half = 250.0 - f64::from(base - y.min(base)) / 30f64.to_radians().tan();
        let inside = y < base && (f64::from(x) - 300.0).abs() < half;
        image::Luma([if inside { 40 } else { 210 }])
    });
    let path = std::env::temp_dir().join(format!("repose-gui-{name}-{}.png", std::process::id()));
    img.save(&path).unwrap();
    path
}

#[test]
fn a_typed_path_opens_a_photo_and_so_does_a_dropped_file() {
    let path = cone_photo("typed");
    let mut h = harness();
    open(&mut h, "Photo");
    h.get_by_label("photo").focus();
    h.run();
    h.get_by_label("photo")
        .type_text(&path.display().to_string());
    h.run();
    assert_eq!(h.state().photo.open_field.text, path.display().to_string());
    h.get_by_label("Open photo").click();
    h.run();
    let angle = match &h.state().photo.result {
        Some(Ok(m)) => m.measurement.angle_deg,
        other => panic!(
            "the typed path was not opened: {:?}",
            other.as_ref().map(|r| r.is_ok())
        ),
    };
    assert!((angle - 30.0).abs() < 1.5, "{angle}");
    // A path that does not exist is refused, with its name.
    h.state_mut().photo.open_field.text = "/nonexistent/heap.png".into();
    h.get_by_label("Open photo").click();
    h.run();
    assert!(matches!(&h.state().photo.result, Some(Err(e)) if e.contains("/nonexistent/heap.png")));
    // A dropped file opens in the view that reads it.
    h.state_mut().open_dropped(path.clone());
    h.run();
    assert_eq!(h.state().workbench.state.view, View::Photo);
    assert!(matches!(&h.state().photo.result, Some(Ok(_))));
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_first_launch_starts_here_and_one_click_runs_the_demo() {
    let mut h = fresh_harness();
    h.run();
    assert_eq!(h.state().workbench.state.view, View::Start);
    assert!(h.query_by_label("Start here").is_some());
    assert!(
        h.query_all_by_label_contains("Ctrl +").next().is_some(),
        "the keys are shown"
    );
    h.get_by_label("Run a first lift (the demo preset, seconds)")
        .click();
    h.run_steps(2);
    assert_eq!(h.state().workbench.state.view, View::Run);
    assert!(h.state().run.running(), "the demo lift runs");
    assert!(h.query_by_label("built-in demo preset").is_some());
    h.state_mut().run.cancel();
}

/// Every character of every text in every view is in the app's fonts: none is drawn as an empty box.
#[test]
fn every_text_in_every_view_has_its_glyphs() {
    use egui_kittest::kittest::NodeT as _;
    let mut h = harness();
    let mut missing = std::collections::BTreeSet::new();
    for v in View::ALL {
        open(&mut h, v.label());
        let labels: Vec<String> = h
            .query_all_by_label_contains("")
            .filter_map(|n| n.accesskit_node().label())
            .collect();
        h.ctx.fonts_mut(|f| {
            for label in &labels {
                for c in label.chars() {
                    if !c.is_whitespace() && !f.has_glyph(&egui::FontId::proportional(14.0), c) {
                        missing.insert((c, v.label(), label.clone()));
                    }
                }
            }
        });
    }
    // Texts that only appear after a job (the tilt result, a lift's progress), and the check itself.
    let later = "coal–coal: moves (slide) at 28.12°, so μ = tan α = 0.5341; atan(μs) = 27.92° · t = 0.1 s ± R² θ …";
    h.ctx.fonts_mut(|f| {
        let font = egui::FontId::proportional(14.0);
        assert!(!f.has_glyph(&font, '\u{FFFF}'), "the check can fail");
        for c in later.chars().filter(|c| !c.is_whitespace()) {
            if !f.has_glyph(&font, c) {
                missing.insert((c, "later", later.to_string()));
            }
        }
    });
    assert!(missing.is_empty(), "glyphs the fonts lack: {missing:?}");
}

#[test]
fn apply_writes_the_tilt_tests_mu_and_the_solved_value_into_the_preset() {
    let mut h = harness();
    // Friction: the default angles are the paper's; "Apply" on the coal–coal row sets μs = tan(mean α).
    open(&mut h, "Friction");
    let apply: Vec<_> = h.query_all_by_label("Apply").collect();
    assert_eq!(apply.len(), 2, "one Apply per pair");
    apply[0].click();
    h.run_steps(2);
    let mu = h
        .state()
        .workbench
        .preset
        .interactions
        .coal_coal
        .static_friction;
    let expected = 28f64.to_radians().tan();
    assert!(
        (mu - expected).abs() < 1e-9,
        "μs = {mu}, want tan 28° = {expected}"
    );
    assert!(
        h.state().workbench.state.dirty,
        "an applied value is an unsaved edit"
    );
    // Design: the paper's Table 3 solved for A at B = 0.03 gives 0.0479; "Apply" writes A and B.
    open(&mut h, "Design");
    h.get_by_label("Apply to the preset").click();
    h.run_steps(2);
    let p = &h.state().workbench.preset;
    let a = p.interactions.coal_coal.rolling_friction;
    assert!((a - 0.0479).abs() < 5e-4, "A = {a}");
    assert_eq!(p.interactions.coal_steel.rolling_friction, 0.03);
    assert!(
        h.query_all_by_label_contains("applied interactions.coal_coal.rolling_friction")
            .next()
            .is_some(),
        "the view says what it applied"
    );
}

#[test]
fn the_design_interval_counts_the_real_tests_scatter() {
    let mut h = harness();
    open(&mut h, "Design");
    let exact = h.state().design.solution.clone().unwrap().unwrap();
    h.get_by_label("real tests: SD").set_value_accesskit(1.6);
    h.run();
    h.get_by_label("over").set_value_accesskit(3.0);
    h.run_steps(2);
    let scattered = h.state().design.solution.clone().unwrap().unwrap();
    assert_ne!(exact, scattered, "the interval must change");
    assert!(
        scattered.contains("0.92°"),
        "target SE 1.6/√3 = 0.92°: {scattered}"
    );
}

#[test]
fn text_that_is_not_a_number_is_named_not_swallowed() {
    let mut h = harness();
    let before = h.state().workbench.preset.materials.coal.poisson;
    let field = h.get_by_label("ν_coal");
    field.focus();
    h.run();
    h.get_by_label("ν_coal").type_text("abc");
    h.run();
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(h.state().workbench.preset.materials.coal.poisson, before);
    assert!(
        h.query_all_by_label_contains("“abc” is not a number: materials.coal.poisson keeps")
            .next()
            .is_some(),
        "the refusal is said beside the field"
    );
}

/// Replaces the text of the field labelled `label`.
fn retype(h: &mut Harness<'static, App>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.run();
    h.get_by_label(label).type_text(text);
    h.run();
}

#[test]
fn calibrate_runs_the_loaded_preset_stops_resumes_and_applies() {
    let out = std::env::temp_dir().join(format!("repose-gui-calibrate-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let mut h = harness();
    tiny_demo(&mut h);
    h.state_mut().calibrate.out = out.clone();
    open(&mut h, "Calibrate");
    retype(&mut h, "low", "0.01");
    retype(&mut h, "high", "0.05");
    retype(&mut h, "target angle (°)", "20");
    retype(&mut h, "lift budget", "abc");
    h.get_by_label("Start calibration").click();
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("lift budget: \"abc\" is not a number")
            .next()
            .is_some(),
        "a bad field is named"
    );
    assert!(!h.state().calibrate.running() && !out.exists());
    retype(&mut h, "lift budget", "8");
    retype(&mut h, "lifts at once", "2");
    h.get_by_label("Start calibration").click();
    h.run_steps(2);
    step_until(
        &mut h,
        Duration::from_secs(120),
        "no lift finished",
        |a| !a.calibrate.lifts.is_empty(),
        |_| {},
    );
    h.get_by_label("Stop calibration").click();
    step_until(
        &mut h,
        Duration::from_secs(20),
        "the calibration did not stop",
        |a| !a.calibrate.running(),
        |_| {},
    );
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("stopped on request")
            .next()
            .is_some(),
        "the stop is said"
    );
    let kept = h.state().calibrate.lifts.len();
    assert!(kept < 8, "{kept} lifts before the stop");
    // Calibrate again on the same folder is refused with what to do; Resume carries on to the end.
    h.get_by_label("Start calibration").click();
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("Resume carries that calibration on")
            .next()
            .is_some()
    );
    h.get_by_label("Resume").click();
    h.run_steps(2);
    step_until(
        &mut h,
        Duration::from_secs(180),
        "the resumed calibration did not finish",
        |a| !a.calibrate.running() && a.calibrate.report.is_some(),
        |_| {},
    );
    h.run_steps(2);
    let report = h.state().calibrate.report.clone().unwrap();
    assert!(report.stop.is_some());
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), report.lifts + 1, "every lift is kept");
    assert!(h.state().calibrate.lifts.len() == report.lifts);
    if let Some(x) = report.solution() {
        h.get_by_label("Apply to the preset").click();
        h.run_steps(2);
        assert_eq!(
            h.state()
                .workbench
                .preset
                .interactions
                .coal_coal
                .rolling_friction,
            x
        );
    }
    // Another session opens the folder and shows the same calibration without running a lift.
    let mut again = harness();
    again.state_mut().calibrate.out = out.clone();
    open(&mut again, "Calibrate");
    again.get_by_label("Open").click();
    again.run_steps(2);
    assert!(!again.state().calibrate.running());
    assert_eq!(again.state().calibrate.lifts.len(), report.lifts);
    assert_eq!(again.state().calibrate.rounds, report.rounds);
    let words = report.stop_words.clone().unwrap();
    assert!(
        again.query_all_by_label_contains(&words).next().is_some(),
        "{words}"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_preset_saved_under_a_relative_name_is_remembered_and_named_in_full() {
    let name = format!("target/repose-gui-save-{}.toml", std::process::id());
    let mut h = harness();
    open(&mut h, "Presets");
    h.state_mut().presets.save_field.text = name.clone();
    h.get_by_label("Save as").click();
    h.run();
    let full = std::fs::canonicalize(&name).unwrap();
    let recent = h.state().workbench.state.recent.first().cloned().unwrap();
    assert!(recent.is_absolute(), "{}", recent.display());
    assert_eq!(std::fs::canonicalize(&recent).unwrap(), full);
    let message = h.state().presets.message.clone().unwrap_or_default();
    assert!(message.contains(&recent.display().to_string()), "{message}");
    std::fs::remove_file(&full).ok();
}

#[test]
fn parameters_show_the_texts_numbers_or_lock_when_the_text_cannot_be_read() {
    let mut h = harness();
    let text = h.state().workbench.state.preset_text.clone();
    // Out of range: the table shows the text's value and flags it.
    let bad_value = text.replacen("poisson = 0.3", "poisson = 0.7", 1);
    assert_ne!(
        bad_value, text,
        "the paper preset has a coal Poisson ratio of 0.3"
    );
    h.state_mut().workbench.set_preset_text(bad_value);
    h.run();
    assert_eq!(h.state().workbench.preset.materials.coal.poisson, 0.7);
    assert!(
        h.state().workbench.runnable_preset().is_err(),
        "nothing runs it"
    );
    // Unreadable (an unknown key): the last readable values stay, locked, and the text is not rewritten.
    let unknown = text.replacen("poisson = 0.3", "poison = 0.3", 1);
    h.state_mut().workbench.set_preset_text(unknown.clone());
    h.run();
    assert!(
        h.query_all_by_label_contains("shows the last readable preset, locked")
            .next()
            .is_some()
    );
    let field = h.get_by_label("μr_cc (A)");
    assert!(
        field.accesskit_node().is_disabled(),
        "a locked table takes no edits: {field:?}"
    );
    assert_eq!(h.state().workbench.state.preset_text, unknown);
    // Presets keeps its save row and says why it does not save.
    open(&mut h, "Presets");
    h.state_mut().presets.save_field.text = "target/never-written.toml".into();
    h.get_by_label("Save as").click();
    h.run();
    let m = h.state().presets.message.clone().unwrap_or_default();
    assert!(m.contains("not saved") && m.contains("poison"), "{m}");
    assert!(!std::path::Path::new("target/never-written.toml").exists());
}

#[test]
fn friction_says_which_angle_is_wrong_in_the_apps_words() {
    let mut h = harness();
    open(&mut h, "Friction");
    h.state_mut().workbench.state.friction_angles[0] = "27.5, abc".into();
    h.state_mut().workbench.state.friction_angles[1] = "95".into();
    h.run();
    assert!(
        h.query_all_by_label_contains("“abc” is not a number (slide angles in degrees")
            .next()
            .is_some()
    );
    assert!(
        h.query_all_by_label_contains("slide angle 95° is out of range (allowed: 0 < angle < 90")
            .next()
            .is_some()
    );
    assert!(h.query_all_by_label_contains("--angles").next().is_none());
    assert!(
        h.query_all_by_label_contains("invalid float")
            .next()
            .is_none()
    );
}

#[test]
fn validate_says_the_demo_preset_is_not_for_calibration() {
    let mut h = harness();
    open(&mut h, "Validate");
    assert!(
        h.query_all_by_label_contains("not calibrated against the real test")
            .next()
            .is_none()
    );
    open(&mut h, "Presets");
    h.get_by_label("Demo preset").click();
    h.run();
    open(&mut h, "Validate");
    assert!(
        h.query_all_by_label_contains("not calibrated against the real test")
            .next()
            .is_some()
    );
}

/// Both silhouettes (and so both band lines and the fitted flanks drawn in them) are whole on screen,
/// never under a scroll area's edge, at 1280 × 800 and with the zoom at 1.5 (Ctrl+plus on that screen).
#[test]
fn the_whole_silhouette_shows_at_1280_by_800_and_at_zoom_1_5() {
    let mut h = harness();
    tiny_lift(&mut h);
    open(&mut h, "Silhouettes");
    h.run_steps(2);
    for (size, zoom) in [
        (egui::vec2(1280.0, 800.0), 1.0),
        (egui::vec2(1280.0, 800.0) / 1.5, 1.5),
    ] {
        h.set_size(size);
        h.set_pixels_per_point(zoom);
        h.run_steps(3);
        let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, size);
        let shown = &h.state().silhouettes.picture_rects;
        assert_eq!(shown.len(), 2, "two pictures at zoom {zoom}");
        for (picture, clip) in shown {
            assert!(
                screen.contains_rect(*picture) && clip.contains_rect(*picture),
                "zoom {zoom}: picture {picture:?} not whole in {screen:?} (clip {clip:?})"
            );
            // A picture squeezed to a strip is not shown either.
            assert!(
                picture.height() >= 0.12 * size.y,
                "zoom {zoom}: picture {picture:?} is a strip"
            );
        }
        let lines = &h.state().silhouettes.band_lines_y;
        assert_eq!(lines.len(), 2, "both pictures' band lines at zoom {zoom}");
        for ((picture, _), [low, high]) in shown.iter().zip(lines) {
            assert!(
                picture.top() < *high && high < low && *low < picture.bottom(),
                "zoom {zoom}: band lines at {high}, {low} not inside {picture:?}"
            );
        }
    }
}

/// Two values out of range are both flagged at once, each in its own row, and no field below them moves
/// (a click aimed at one lands on it).
#[test]
fn every_invalid_value_shows_at_once_and_no_field_moves() {
    let mut h = harness();
    let before = h.get_by_label("N clumps").rect();
    h.get_by_label("ν_coal").set_value_accesskit(0.7);
    h.run();
    h.get_by_label("ρ_coal").set_value_accesskit(-1500.0);
    h.run_steps(2);
    for shown in [
        "materials.coal.poisson = 0.7 is out of range",
        "materials.coal.density_kg_m3 = -1500 is out of range",
        "2 values are out of range",
    ] {
        assert!(
            h.query_all_by_label_contains(shown).next().is_some(),
            "{shown}"
        );
    }
    assert_eq!(h.get_by_label("N clumps").rect(), before, "the form moved");
    // Fixing one leaves the other flagged, and the form still in place.
    h.get_by_label("ν_coal").set_value_accesskit(0.3);
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("materials.coal.poisson = 0.7")
            .next()
            .is_none()
    );
    assert!(
        h.query_all_by_label_contains("1 value is out of range")
            .next()
            .is_some()
    );
    assert_eq!(h.get_by_label("N clumps").rect(), before, "the form moved");
    assert!(
        h.state().workbench.runnable_preset().is_err(),
        "the app never runs an invalid preset"
    );
}

/// A table edit rewrites only the value edited, in place: the file's comments, order and number
/// spellings stay, a number is written as typed, and a value the file left to its default is added to
/// its table.
#[test]
fn editing_a_field_keeps_the_files_comments_and_spellings() {
    let mut h = harness();
    let original = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/presets/demo-fast.toml"
    ))
    .unwrap();
    h.state_mut().workbench.set_preset_text(original.clone());
    h.run();
    h.get_by_label("ν_coal").set_value_accesskit(0.25);
    h.run();
    let text = h.state().workbench.state.preset_text.clone();
    let changed: Vec<(&str, &str)> = original
        .lines()
        .zip(text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed, [("poisson = 0.3", "poisson = 0.25")], "{text}");
    assert_eq!(original.lines().count(), text.lines().count());
    // The comment after an edited value stays, and a large real keeps its exponent.
    h.get_by_label("G_coal").set_value_accesskit(3e6);
    h.run();
    let text = h.state().workbench.state.preset_text.clone();
    assert!(
        text.contains("shear_modulus_pa = 3e6    # softened 100 x (paper: 2e8)"),
        "{text}"
    );
    // A value the file did not hold goes into its table, and reads back.
    h.get_by_label("pixel").set_value_accesskit(0.0006);
    h.run();
    let text = h.state().workbench.state.preset_text.clone();
    assert!(text.contains("pixel_m = 0.0006"), "{text}");
    assert!(text.starts_with(&original.lines().take(8).collect::<Vec<_>>().join("\n")));
    let back = repose::experiment::preset::Preset::parse(&text, "edited", &[]).unwrap();
    assert_eq!(back.imaging.pixel_m, 0.0006);
    assert_eq!(back.materials.coal.poisson, 0.25);
    assert_eq!(back, h.state().workbench.preset);
}

/// The 3-D view zooms onto the point under the pointer (the heap stays under it and in view after ten
/// wheel notches), pans with a right-drag, and a double-click brings the whole view back.
#[test]
fn the_3d_view_zooms_at_the_pointer_and_pans() {
    let mut h = harness();
    tiny_lift(&mut h);
    h.run_steps(2);
    let (rect, heap, scale) = h.state().run.scene_shown().unwrap();
    assert!(rect.contains(heap));
    h.hover_at(heap);
    h.run();
    for _ in 0..10 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, 1.0),
            phase: egui::TouchPhase::Move,
            modifiers: egui::Modifiers::NONE,
            source: egui::MouseWheelSource::Wheel,
        });
        h.run_steps(3);
    }
    h.run_steps(60);
    let (_, zoomed_heap, zoomed) = h.state().run.scene_shown().unwrap();
    assert!(
        zoomed > 2.0 * scale,
        "zoomed from {scale} to {zoomed} points/m"
    );
    assert!(
        zoomed_heap.distance(heap) < 2.0,
        "the heap moved from {heap:?} to {zoomed_heap:?}"
    );
    // A right-drag pans the picture with the pointer.
    let to = heap + egui::vec2(80.0, -40.0);
    h.event(egui::Event::PointerButton {
        pos: heap,
        button: egui::PointerButton::Secondary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.run();
    for k in 1..=8 {
        h.event(egui::Event::PointerMoved(
            heap + (to - heap) * (k as f32 / 8.0),
        ));
        h.run();
    }
    h.event(egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Secondary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run();
    let (_, panned, _) = h.state().run.scene_shown().unwrap();
    assert!(
        panned.distance(to) < 12.0,
        "panned to {panned:?}, pointer at {to:?}"
    );
    // A double-click goes back to the framed view (its four events in one frame: the harness's frames are
    // a quarter second apart, longer than a double-click).
    h.event(egui::Event::PointerMoved(to));
    h.run();
    let button = |pressed| egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.input_mut()
        .events
        .extend([button(true), button(false), button(true), button(false)]);
    h.step();
    h.run_steps(2);
    let (_, back, back_scale) = h.state().run.scene_shown().unwrap();
    assert!(
        (back_scale - scale).abs() < 1e-3 * scale && back.distance(heap) < 0.5,
        "after a double-click: {back:?} at {back_scale} points/m, framed {heap:?} at {scale}"
    );
}

/// The status bar's rate counts the last second's redraws, not the idle time before them.
#[test]
fn the_status_bar_rate_is_the_recent_redraws() {
    let mut h = harness();
    h.run();
    std::thread::sleep(Duration::from_secs(3));
    let start = Instant::now();
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    // The frames of the last second were drawn at about 19 / elapsed a second, whatever this machine's
    // speed; a mean since launch would count the 3 s idle too.
    let drawn = 19.0 / start.elapsed().as_secs_f64();
    let rate = h.state().redraws_per_s().unwrap();
    assert!(
        (rate - drawn).abs() < 0.15 * drawn,
        "{rate} redraws/s shown, {drawn} drawn"
    );
    assert!(
        h.query_all_by_label_contains("redraws/s").next().is_some(),
        "the rate is shown"
    );
}

/// Every text the painter wrote (kittest sees no other), with the rectangle it covers, and every filled
/// rectangle.
fn painted(h: &Harness<'static, App>) -> (Vec<(String, egui::Rect)>, Vec<egui::Rect>) {
    fn walk(shape: &egui::Shape, out: &mut (Vec<(String, egui::Rect)>, Vec<egui::Rect>)) {
        match shape {
            egui::Shape::Text(t) => out
                .0
                .push((t.galley.text().to_string(), t.visual_bounding_rect())),
            egui::Shape::Rect(r) if r.fill.a() > 0 => out.1.push(r.rect),
            egui::Shape::Vec(v) => v.iter().for_each(|s| walk(s, out)),
            _ => {}
        }
    }
    let mut out = (Vec::new(), Vec::new());
    for c in &h.output().shapes {
        walk(&c.shape, &mut out);
    }
    out
}

/// The phase names under the Run view's timeline fit in their stretch of the bar, even when the last
/// phase is short: none runs past its stretch or is cut off at the bar's end.
#[test]
fn the_timeline_phase_names_are_never_cut_off() {
    let mut h = harness();
    tiny_lift(&mut h);
    // The settle after the lift made as short as a real lift's can be: its last 3 % of the time.
    let frames = &mut h.state_mut().workbench.lift.frames;
    let (t0, t1) = (frames[0].time_s, frames[frames.len() - 1].time_s);
    for f in frames.iter_mut() {
        if f.phase == 3 {
            f.phase = 2;
        }
        if f.time_s > t1 - 0.03 * (t1 - t0) {
            f.phase = 3;
        }
    }
    h.run_steps(2);
    let names = ["fill", "settle", "lift", "settle after lift", "after"];
    let (texts, rects) = painted(&h);
    let phases: Vec<_> = texts
        .into_iter()
        .filter(|(t, _)| names.contains(&t.as_str()))
        .collect();
    assert!(phases.len() >= 3, "{phases:?}");
    for (text, rect) in &phases {
        assert!(
            rects
                .iter()
                .any(|r| r.height() < 20.0 && r.expand(0.5).contains_rect(*rect)),
            "“{text}” at {rect:?} runs past its stretch of the bar"
        );
    }
}

/// Real data in Design: the committed 81-run campaign loads with its regression on screen beside the
/// plots (the run table scrolls in its own box), the points' means ± SD, the pure error and the lack of
/// fit shown as `repose analyze` prints them, no p printed as 0.0000, and an "applied" message that
/// spoke of an earlier solution gone once other data solve to another value.
#[test]
fn design_reads_a_real_campaign_on_one_screen() {
    let mut h = harness();
    open(&mut h, "Design");
    h.run();
    // Apply the Table 3 solution, then load the campaign: the message is about the old solution.
    h.get_by_label("Apply to the preset").click();
    h.run_steps(2);
    assert!(h.state().design.applied.is_some());
    let runs = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/results/earlier-engine/paper-campaign-nine/runs.csv"
    );
    h.state_mut()
        .design
        .load_runs_csv(std::path::Path::new(runs));
    h.run_steps(3);
    assert_eq!(h.state().design.runs.len(), 81);
    assert!(h.state().design.applied.is_none(), "stale message");
    let regression = h.get_by_label_contains("Regression: R²");
    assert!(
        regression.rect().bottom() < 800.0,
        "the regression is below the screen: {:?}",
        regression.rect()
    );
    for shown in ["pure error SD", "lack of fit F", "Design points (9)"] {
        assert!(
            h.query_all_by_label_contains(shown).next().is_some(),
            "{shown}"
        );
    }
    assert!(
        h.query_by_label("0.0000").is_none(),
        "a p printed as 0.0000"
    );
}

/// With the zoom at 1.5 on a 1280 × 800 screen Design reflows: the solution's Apply button is inside
/// the window; a wide screen gets wider plots; the light theme is one click away and applies.
#[test]
fn design_reflows_at_zoom_1_5_and_the_light_theme_applies() {
    let mut h = harness();
    open(&mut h, "Design");
    h.set_size(egui::vec2(1280.0, 800.0) / 1.5);
    h.set_pixels_per_point(1.5);
    h.run_steps(3);
    let apply = h.get_by_label("Apply to the preset").rect();
    assert!(
        apply.right() <= 1280.0 / 1.5,
        "Apply at {apply:?} is past the window's right edge"
    );
    h.get_by_label("light").click();
    h.run_steps(2);
    assert_eq!(h.ctx.theme(), egui::Theme::Light, "the light theme applies");
    h.get_by_label("dark").click();
    h.run_steps(2);
    assert_eq!(h.ctx.theme(), egui::Theme::Dark);
}

/// Exports behave alike: the fitted surface has the plots' right-click menu, and the 3-D view's "Save
/// picture" with no path typed saves into the export folder, named by the frame, and says where.
#[test]
fn every_plot_exports_and_save_picture_needs_no_typed_path() {
    let mut h = harness();
    open(&mut h, "Design");
    h.run();
    let heading = h.get_by_label_contains("Fitted θ over").rect();
    let on_plot = heading.center_bottom() + egui::vec2(0.0, 120.0);
    h.hover_at(on_plot);
    h.run();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: on_plot,
            button: egui::PointerButton::Secondary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.run();
    }
    h.get_by_label("Copy data as CSV").click();
    h.step();
    let copied = h.output().platform_output.commands.iter().any(|c| {
        matches!(c, egui::OutputCommand::CopyText(t) if t.starts_with("A,B,fitted_angle_deg\n"))
    });
    assert!(copied, "{:?}", h.output().platform_output.commands);
    // The 3-D view's picture without a typed path.
    tiny_lift(&mut h);
    h.run_steps(2);
    h.get_by_label("Save picture").click();
    h.run();
    let message = h.state().run.picture_message.clone().unwrap_or_default();
    let path = message
        .strip_prefix("saved the 3D view to ")
        .unwrap_or_else(|| panic!("{message}"));
    assert!(
        path.contains("scene-t") && path.ends_with("s.png"),
        "{path}"
    );
    let png = image::open(path).unwrap();
    assert!(png.width() > 100);
    std::fs::remove_file(path).ok();
}

/// The Photo view ships a sample: one click measures it, and the view says that it is rendered from a
/// simulated heap, not photographed. With the band starting where the simulation's does (its floor of
/// 1.2 lump sizes is about a quarter of this heap's height) the photo gives the angle the simulation's
/// own +X view gave that heap, 34.85° (assets/samples/README.md), within 1°.
#[test]
fn the_photo_view_opens_its_sample_and_says_what_it_is() {
    let mut h = harness();
    open(&mut h, "Photo");
    h.get_by_label("Open the sample").click();
    h.run();
    let angle = match &h.state().photo.result {
        Some(Ok(m)) => m.measurement.angle_deg,
        other => panic!("{:?}", other.as_ref().map(|r| r.as_ref().err())),
    };
    assert!((20.0..40.0).contains(&angle), "{angle}");
    h.get_by_label("band low").set_value_accesskit(0.25);
    h.run();
    let angle = match &h.state().photo.result {
        Some(Ok(m)) => m.measurement.angle_deg,
        other => panic!("{:?}", other.as_ref().map(|r| r.as_ref().err())),
    };
    assert!((angle - 34.85).abs() < 1.0, "{angle}");
    assert!(
        h.query_all_by_label_contains("rendered from a simulated heap")
            .next()
            .is_some()
    );
}
