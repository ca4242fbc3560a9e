//! A tiny bottomless-cylinder lift end to end, the shipped presets, and the recording format.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;
use std::sync::atomic::AtomicBool;

use repose::experiment::formats::recording::Recording;
use repose::experiment::lift::{LiftOptions, Phase, RunError, run_lift};
use repose::experiment::preset::Preset;
use repose::experiment::run::run_and_measure;

fn tiny(extra: &[&str]) -> repose::experiment::preset::LoadedPreset {
    let mut sets: Vec<String> = ["particles.count=12", "cylinder.height_m=0.2"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    Preset::load(Path::new("presets/demo-fast.toml"), &sets).unwrap()
}

#[test]
fn shipped_presets_parse() {
    for p in ["presets/paper-anthracite.toml", "presets/demo-fast.toml"] {
        let loaded = Preset::load(Path::new(p), &[]).unwrap_or_else(|e| panic!("{p}: {e}"));
        assert_eq!(loaded.preset.particles.template, "coal-10-ball");
    }
    let paper = Preset::load(Path::new("presets/paper-anthracite.toml"), &[])
        .unwrap()
        .preset;
    assert_eq!(paper.cylinder.lift_speed_m_s, 0.01);
    assert_eq!(paper.interactions.coal_coal.rolling_friction, 0.048);
}

#[test]
fn tiny_lift_runs_all_phases_and_records_them() {
    let out = std::env::temp_dir().join(format!("repose-tiny-lift-{}", std::process::id()));
    let preset = tiny(&[]);
    let mut reports = 0;
    let result = run_and_measure(&preset, Some(&out), 1, None, &mut |_| reports += 1).unwrap();
    assert!(reports > 10, "progress must be reported along the way");
    let phases: Vec<Phase> = result.phases.iter().map(|p| p.phase).collect();
    assert_eq!(
        phases,
        vec![Phase::Fill, Phase::Settle, Phase::Lift, Phase::Post]
    );
    assert_eq!(
        result.clumps + result.removed,
        12,
        "every clump made is on the plate or counted as removed"
    );
    assert_eq!(result.spheres, 10 * result.clumps);
    assert_eq!(result.flanks.len(), 4);
    assert!(result.angle_deg.is_finite() && result.angle_deg > 0.0 && result.angle_deg < 60.0);
    for name in [
        "recording.rpr",
        "overlay-x.png",
        "overlay-z.png",
        "result.json",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let rec = Recording::read(&out.join("recording.rpr")).unwrap();
    assert!(rec.frames.len() > 20);
    assert!(rec.frames.windows(2).all(|w| w[1].time_s > w[0].time_s));
    let last = rec.frames.last().unwrap();
    assert_eq!(last.phase, 3);
    assert!(!last.cylinder_present, "the cylinder is gone at the end");
    assert_eq!(last.spheres(&rec.header).len(), result.spheres);
    // The recording is complete: the final frame's sphere positions match the measured heap's heights.
    let top = last
        .spheres(&rec.header)
        .iter()
        .map(|(p, r)| p.z + r)
        .fold(0.0f32, f32::max);
    assert!(
        (f64::from(top) - result.heap_height_m[0]).abs() < 0.002,
        "top {top} vs height {}",
        result.heap_height_m[0]
    );

    // A truncated recording is refused, not half-read.
    let bytes = std::fs::read(out.join("recording.rpr")).unwrap();
    for cut in [10, bytes.len() / 2, bytes.len() - 3] {
        let err = Recording::parse(&bytes[..cut], "cut.rpr")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("cut.rpr") && err.contains("not a valid recording"),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_same_seed_gives_the_same_heap_and_another_seed_another() {
    let run = |seed: &str| {
        let preset = tiny(&[&format!("numerics.seed={seed}")]);
        run_and_measure(&preset, None, 1, None, &mut |_| {}).unwrap()
    };
    let (a, b, c) = (run("5"), run("5"), run("6"));
    assert_eq!(a.angle_deg.to_bits(), b.angle_deg.to_bits());
    assert_eq!(a.steps, b.steps);
    assert_ne!(a.angle_deg.to_bits(), c.angle_deg.to_bits());
}

#[test]
fn a_cancelled_run_leaves_no_recording() {
    let out = std::env::temp_dir().join(format!("repose-cancel-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let cancel = AtomicBool::new(true);
    let preset = tiny(&[]);
    let err = run_lift(
        &preset,
        LiftOptions {
            recording: Some(out.join("recording.rpr")),
            cancel: Some(&cancel),
            frames: None,
            ..Default::default()
        },
        &mut |_| {},
    );
    assert!(matches!(err, Err(RunError::Cancelled)));
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        0,
        "no file, complete or partial, is left"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// A lift of 1200 spheres, large enough that the world re-stores its bodies in spatial order at rebuilds
/// (body indices change, ids do not): the last recorded frame still puts every sphere where the final world
/// has it (to f32 precision, 1e-6 m here), because frames store bodies by id with their own scale.
#[test]
fn recordings_follow_bodies_through_renumbering() {
    let preset = tiny(&["particles.count=120", "cylinder.lift_speed_m_s=0.1"]);
    let (frames, header) = (
        std::sync::Mutex::new(Vec::new()),
        std::sync::Mutex::new(None),
    );
    let mut sink = |e: repose::experiment::lift::FrameEvent| match e {
        repose::experiment::lift::FrameEvent::Header(h) => *header.lock().unwrap() = Some(h),
        repose::experiment::lift::FrameEvent::Frame(f) => frames.lock().unwrap().push(f),
    };
    let outcome = run_lift(
        &preset,
        LiftOptions {
            recording: None,
            cancel: None,
            frames: Some(&mut sink),
            ..Default::default()
        },
        &mut |_| {},
    )
    .unwrap();
    let world = &outcome.world;
    let renumbered = world
        .body_ids()
        .filter(|&id| world.body_index(id) != id.creation_index())
        .count();
    assert!(
        renumbered > 20,
        "only {renumbered} bodies changed index: nothing tested"
    );
    let header = header.into_inner().unwrap().unwrap();
    let frames = frames.into_inner().unwrap();
    let last = frames.last().unwrap();
    let recorded = last.spheres(&header);
    let actual = repose::experiment::heap::heap_spheres(world);
    assert_eq!(recorded.len(), actual.len());
    // Each recorded sphere against the world's nearest one (no ordering assumed; 1200 x 1200 distances).
    for (p, r) in &recorded {
        let (p, r) = (p.as_dvec3(), f64::from(*r));
        let (q, s) = actual
            .iter()
            .min_by(|a, b| (a.0 - p).length().total_cmp(&(b.0 - p).length()))
            .unwrap();
        assert!(
            (p - *q).length() < 1e-6 && (r - s).abs() < 1e-7,
            "recorded sphere at {p} r {r}, world sphere at {q} r {s}"
        );
    }
}

/// The error message of a tiny run with these overrides (empty if the run succeeded).
fn run_error(sets: &[&str]) -> String {
    run_and_measure(&tiny(sets), None, 1, None, &mut |_| {})
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default()
}

#[test]
fn a_blow_up_stops_the_run_with_a_diagnosis() {
    // Soft clumps dropped with a time step at the allowed maximum overlap each other far beyond the limit.
    let err = run_error(&[
        "factory.insert_speed_m_s=6",
        "numerics.max_overlap_fraction=0.1",
    ]);
    assert!(
        err.contains("overlap by") && err.contains("spheres") && err.contains("body"),
        "{err}"
    );

    // Clumps shot out of the factory at 300 m/s (a units mistake) move 3 cm per step: they tunnel.
    let err = run_error(&[
        "factory.insert_speed_m_s=300",
        "numerics.max_overlap_fraction=0.2",
    ]);
    assert!(
        err.contains("overlap")
            || err.contains("non-finite")
            || err.contains("passed through the plate"),
        "{err}"
    );
    assert!(
        err.contains("dt_fraction_of_rayleigh"),
        "the diagnosis suggests a time step: {err}"
    );
}

/// One band rule: the recording of a run, measured again with no flags (library and CLI), gives exactly
/// the run's angles, every azimuth's and the paper views'.
#[test]
fn a_recording_measured_again_gives_the_runs_angle() {
    use repose::experiment::heap::{HeapImaging, frame_spheres, measure_heap};
    let out = std::env::temp_dir().join(format!("repose-remeasure-{}", std::process::id()));
    // A low floor, so the small heap's every view can be fitted.
    let preset = tiny(&[
        "particles.count=30",
        "imaging.azimuths=4",
        "imaging.band_low_m=0.004",
    ]);
    let result = run_and_measure(&preset, Some(&out), 1, None, &mut |_| {}).unwrap();
    assert_eq!(result.azimuths + result.skipped_views.len(), 4);
    assert!(result.azimuths >= 2, "{:?}", result.skipped_views);
    assert_eq!(result.azimuth_flanks.len(), 2 * result.azimuths);
    let rec = Recording::read(&out.join("recording.rpr")).unwrap();
    assert_eq!(rec.header.imaging.band, preset.preset.fit_band());
    let last = rec.frames.last().unwrap();
    let again = measure_heap(
        &frame_spheres(last, &rec.header),
        &HeapImaging::of_recording(&rec.header),
    )
    .unwrap()
    .angles();
    assert_eq!(again.angle_deg, result.angle_deg);
    assert_eq!(again.paper_views_angle_deg, result.paper_views_angle_deg);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_repose"))
        .args(["measure", "--json"])
        .arg(out.join("recording.rpr"))
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let doc: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(doc["angle_deg"].as_f64(), Some(result.angle_deg));
    assert_eq!(
        doc["paper_views_angle_deg"].as_f64(),
        Some(result.paper_views_angle_deg)
    );
    // A flag changes the rule, and so the angle.
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_repose"))
        .args(["measure", "--json", "--band-low-fraction", "0.3"])
        .arg(out.join("recording.rpr"))
        .output()
        .unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_ne!(doc["angle_deg"].as_f64(), Some(result.angle_deg));
    std::fs::remove_dir_all(&out).ok();
}

/// The factory delivers the preset's rate: 100 clumps at 400 a second enter the world within 0.25 s, plus
/// the time one batch takes to cross its slab (0.06 m at 2 m/s) and the run loop's check interval. The
/// earlier factory, which drew one place a clump and let a blocked clump wait, took about five times as long,
/// and that made the demo preset's heaps about 10° flatter than LIGGGHTS' (docs/physics.md §6.1).
#[test]
fn the_factory_keeps_its_rate() {
    let preset = tiny(&[
        "particles.count=100",
        "stop.settle_max_s=0.3",
        "stop.post_max_s=0.3",
    ]);
    let outcome = run_lift(&preset, LiftOptions::default(), &mut |_| {}).unwrap();
    let settle = outcome
        .phases
        .iter()
        .find(|p| p.phase == Phase::Settle)
        .unwrap();
    let allowed = 100.0 / 400.0 + 0.06 / 2.0 + 0.01;
    assert!(
        settle.start_s <= allowed,
        "the fill of 100 clumps at 400/s ended at {:.3} s (allowed: {allowed:.3} s)",
        settle.start_s
    );
    assert_eq!(outcome.world.bodies().len(), 100);
}
