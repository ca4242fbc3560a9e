//! A filled column written as a dump and read back (`experiment::formats::column`): the split experiment's two
//! halves rest on it. A lift writes its column as the lift starts; reading it rebuilds every clump (scale,
//! centre, orientation) so that its spheres are where the file has them; a lift started from it runs
//! from the settle; files that are not a column of the preset's clumps are refused with the reason.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;

use glam::DVec3;
use repose::dem::{BodySpec, PairTable, World, WorldConfig};
use repose::experiment::formats::column::{ColumnError, read_preset_column, write_column};
use repose::experiment::lift::{LiftOptions, Phase, run_lift};
use repose::experiment::preset::TemplateFile;
use repose::experiment::preset::{LoadedPreset, Preset};

fn preset_with(extra: &[&str]) -> LoadedPreset {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/demo-fast.toml");
    let sets: Vec<String> = [
        "particles.count=60",
        "cylinder.height_m=0.2",
        "numerics.seed=3",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect();
    Preset::load(&path, &sets).unwrap()
}

fn small_preset() -> LoadedPreset {
    preset_with(&[])
}

fn spheres(path: &Path) -> Vec<(u64, [f64; 4])> {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text
        .lines()
        .position(|l| l.starts_with("ITEM: ATOMS"))
        .unwrap();
    text.lines()
        .skip(start + 1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
            (c[0] as u64, [c[2], c[3], c[4], c[5]])
        })
        .collect()
}

#[test]
fn a_column_round_trips_and_a_lift_starts_from_it() {
    let preset = small_preset();
    let dir = std::env::temp_dir().join(format!("repose-column-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let first = dir.join("column.dump");
    run_lift(
        &preset,
        LiftOptions {
            column_out: Some(first.clone()),
            ..LiftOptions::default()
        },
        &mut |_| {},
    )
    .unwrap();
    let bodies = read_preset_column(&preset, &first).unwrap();
    assert_eq!(bodies.len(), 60);
    // The clumps rebuilt in a world of their own and written again: the same spheres, to rounding.
    let template = TemplateFile::find("coal-10-ball", preset.dir.as_deref())
        .unwrap()
        .clump();
    let unit = template.mass_properties(120).unwrap();
    let mut world = World::new(PairTable::default(), WorldConfig::default());
    for body in &bodies {
        let mp = unit.scaled(body.scale);
        let radii: Vec<f64> = template
            .spheres
            .iter()
            .map(|s| s.radius_m * body.scale)
            .collect();
        world.add_body(&BodySpec {
            mass_properties: &mp,
            radii_m: &radii,
            density_kg_m3: 1500.0,
            material: 0,
            position: body.position_m,
            orientation: body.orientation,
            velocity: DVec3::ZERO,
            omega: DVec3::ZERO,
            tag: 0,
        });
    }
    let second = dir.join("again.dump");
    write_column(&second, &world, 0.0).unwrap();
    let (a, b) = (spheres(&first), spheres(&second));
    assert_eq!(a.len(), b.len());
    for ((ia, sa), (ib, sb)) in a.iter().zip(&b) {
        assert_eq!(ia, ib);
        let apart = (0..4).map(|k| (sa[k] - sb[k]).abs()).fold(0.0, f64::max);
        assert!(
            apart < 1e-10,
            "sphere {ia} is {apart} m from where the file has it"
        );
    }
    // A lift from the column: every clump placed, the run starting with the settle.
    let outcome = run_lift(
        &preset,
        LiftOptions {
            column: Some(bodies),
            ..LiftOptions::default()
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(outcome.phases[0].phase, Phase::Settle);
    assert_eq!(outcome.phases.len(), 3, "settle, lift, settle after lift");
    assert_eq!(outcome.world.bodies().len(), 60);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn files_that_are_not_a_column_are_refused_with_the_reason() {
    let preset = small_preset();
    let dir = std::env::temp_dir().join(format!("repose-column-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let header = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n";
    // No ids.
    let no_ids = dir.join("no-ids.dump");
    std::fs::write(
        &no_ids,
        format!("{header}1\nITEM: ATOMS x y z radius\n0 0 0.1 0.009\n"),
    )
    .unwrap();
    assert!(matches!(
        read_preset_column(&preset, &no_ids),
        Err(ColumnError::NoIds { .. })
    ));
    // Three spheres are not a whole 10-sphere clump.
    let count = dir.join("count.dump");
    std::fs::write(
        &count,
        format!("{header}3\nITEM: ATOMS id x y z radius\n1 0 0 0.1 0.009\n2 0 0 0.2 0.007\n3 0 0 0.3 0.006\n"),
    )
    .unwrap();
    let e = read_preset_column(&preset, &count).unwrap_err();
    assert!(
        matches!(
            e,
            ColumnError::Count {
                spheres: 3,
                per_body: 10,
                ..
            }
        ),
        "{e}"
    );
    // Ten spheres in a row are not the lump.
    let line = dir.join("line.dump");
    let mut text = format!("{header}10\nITEM: ATOMS id x y z radius\n");
    for k in 0..10 {
        text.push_str(&format!("{} {} 0 0.1 0.008\n", k + 1, 0.01 * k as f64));
    }
    std::fs::write(&line, text).unwrap();
    let e = read_preset_column(&preset, &line).unwrap_err();
    assert!(matches!(e, ColumnError::NotTemplate { .. }), "{e}");
    assert!(e.to_string().contains("ids 1..10"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
