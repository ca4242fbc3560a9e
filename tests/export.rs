//! `repose export liggghts` and `repose slurm` write what they claim and refuse what they cannot express.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;
use std::process::Command;

fn repose(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_repose"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_paper_preset_exports_as_a_complete_deck() {
    let out = std::env::temp_dir().join(format!("repose-deck-{}", std::process::id()));
    let o = repose(&[
        "export",
        "liggghts",
        "--preset",
        "presets/paper-anthracite.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    let materials = read("materials.inc");
    // E = 2 G (1 + nu): coal 5.2e8 Pa, steel (as printed) 2.064e9 Pa; the paper's pair coefficients.
    assert!(
        materials.contains("youngsModulus peratomtype 5.2e8 2.064e9"),
        "{materials}"
    );
    assert!(materials.contains("coefficientRestitution peratomtypepair 2 0.64 0.65 0.65 0.65"));
    assert!(materials.contains("coefficientFriction peratomtypepair 2 0.53 0.38 0.38 0.38"));
    assert!(
        materials.contains("coefficientRollingFriction peratomtypepair 2 0.048 0.03 0.03 0.03")
    );
    assert!(materials.contains("rolling_friction cdt"));
    let particles = read("particles.inc");
    assert_eq!(particles.matches("particletemplate/multisphere").count(), 5);
    assert!(particles.contains("nspheres 10"));
    assert_eq!(read("clump.multisphere").lines().count(), 10);
    let main = read("in.lift");
    for want in [
        "nparticles 330 particlerate 150",
        "extrude_length 0.06",
        "move/mesh mesh cyl linear 0. 0. 0.01",
        "write_dump all custom post/final.dump id type x y z radius",
        "include materials.inc",
        "the preset's CDT lever arm is \"contact_to_com\"",
    ] {
        assert!(main.contains(want), "{want} missing");
    }
    let cylinder = read("meshes/cylinder.stl");
    assert_eq!(cylinder.matches("facet normal").count(), 2 * 72 * 6);
    assert!(Path::new(&out.join("post")).is_dir());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn what_liggghts_cannot_express_is_refused() {
    for set in ["contact.rolling=epsd", "contact.rolling_limiter=true"] {
        let out = std::env::temp_dir().join(format!("repose-deck-bad-{}", std::process::id()));
        let o = repose(&[
            "export",
            "liggghts",
            "--preset",
            "presets/paper-anthracite.toml",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{set}");
        let key = set.split('=').next().unwrap();
        assert!(String::from_utf8_lossy(&o.stderr).contains(key), "{set}");
        assert!(
            !out.join("in.lift").exists(),
            "nothing half-written for {set}"
        );
    }
}

#[test]
fn slurm_jobs_are_written_for_a_valid_design_only() {
    let out = std::env::temp_dir().join(format!("repose-slurm-{}", std::process::id()));
    let o = repose(&[
        "slurm",
        "--design",
        "presets/paper-table2.toml",
        "--out",
        out.to_str().unwrap(),
        "--shards",
        "3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let array = std::fs::read_to_string(out.join("array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=1-3"));
    assert!(array.contains("paper-table2.toml"));
    let bad = repose(&[
        "slurm",
        "--design",
        "presets/paper-table2.toml",
        "--out",
        out.to_str().unwrap(),
        "--cpus-per-task",
        "0",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--cpus-per-task"));
    std::fs::remove_dir_all(&out).ok();
}

/// The deck's cylinder mesh can be divided otherwise (to measure what its facets' edges do), and a
/// division outside the allowed range is refused, naming the flags, with nothing written.
#[test]
fn the_decks_cylinder_mesh_division_is_a_flag() {
    let out = std::env::temp_dir().join(format!("repose-deck-mesh-{}", std::process::id()));
    let o = repose(&[
        "export",
        "liggghts",
        "--preset",
        "presets/paper-anthracite.toml",
        "--cylinder-segments",
        "144",
        "--cylinder-rows",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cylinder = std::fs::read_to_string(out.join("meshes/cylinder.stl")).unwrap();
    assert_eq!(cylinder.matches("facet normal").count(), 2 * 144);
    std::fs::remove_dir_all(&out).ok();
    let o = repose(&[
        "export",
        "liggghts",
        "--preset",
        "presets/paper-anthracite.toml",
        "--cylinder-rows",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--cylinder-rows 0"));
    assert!(!out.exists());
}
