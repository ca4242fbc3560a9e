//! Campaigns: all runs, resume, shards and merge, and a campaign killed for real and resumed.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use repose::experiment::campaign::{Campaign, Shard, merge_shards, read_rows, run_campaign};

fn design(dir: &Path, replicates: usize) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let base = std::fs::canonicalize("presets/demo-fast.toml").unwrap();
    let text = format!(
        r#"base_preset = "{}"
target_angle_deg = 20.0
replicates = {replicates}
array = "L4"
[[factors]]
name = "A"
key = "interactions.coal_coal.rolling_friction"
levels = [0.01, 0.05]
[[factors]]
name = "B"
key = "interactions.coal_steel.rolling_friction"
levels = [0.01, 0.05]
[set]
"particles.count" = 12
"cylinder.height_m" = 0.2
"imaging.band_low_m" = 0.004
"#,
        base.display()
    );
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("repose-campaign-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

#[test]
fn full_resume_and_shards_agree() {
    let dir = temp("full");
    let c = Campaign::load(&design(&dir, 2)).unwrap();
    let all = run_campaign(&c, &dir.join("a"), 2, 1, false, None, None, &|_| {}).unwrap();
    assert_eq!(all.len(), 8);
    // Replicates differ (different seeds), and every angle is a real measurement.
    assert_ne!(all[0].seed, all[1].seed);
    assert!(
        all.iter()
            .all(|r| r.heap.angle_deg.is_finite() && r.heap.paper_flanks_deg.len() == 4)
    );
    // Resuming a finished campaign runs nothing and changes nothing.
    let again = run_campaign(&c, &dir.join("a"), 1, 1, true, None, None, &|_| {
        panic!("nothing should run")
    })
    .unwrap();
    assert_eq!(again, all);
    // Refused without --resume.
    assert!(run_campaign(&c, &dir.join("a"), 1, 1, false, None, None, &|_| {}).is_err());
    // Two shards merged give the same table as one campaign (same seeds, deterministic runs).
    for k in 1..=2 {
        run_campaign(
            &c,
            &dir.join("b"),
            1,
            1,
            false,
            Some(Shard { k, n: 2 }),
            None,
            &|_| {},
        )
        .unwrap();
    }
    let merged = merge_shards(&c, &dir.join("b")).unwrap();
    assert_eq!(merged, all);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn killed_campaign_resumes_without_losing_or_repeating_runs() {
    let dir = temp("kill");
    let path = design(&dir, 3);
    let c = Campaign::load(&path).unwrap();
    let out = dir.join("out");
    let csv = out.join("runs.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_repose"))
        .args([
            "doe",
            "--design",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--json",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let before = loop {
        let rows = read_rows(&csv, &c).unwrap_or_default();
        if rows.len() >= 2 {
            break rows;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no runs finished"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let at_kill = read_rows(&csv, &c).unwrap();
    assert!(
        at_kill.len() >= before.len() && at_kill.len() < 12,
        "killed mid-campaign ({} rows)",
        at_kill.len()
    );
    let status = Command::new(env!("CARGO_BIN_EXE_repose"))
        .args([
            "doe",
            "--design",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--resume",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let finished = read_rows(&csv, &c).unwrap();
    assert_eq!(finished.len(), 12, "every run exactly once");
    let mut keys: Vec<_> = finished.iter().map(|r| (r.index, r.replicate)).collect();
    keys.dedup();
    assert_eq!(keys.len(), 12);
    for r in &at_kill {
        assert!(
            finished.contains(r),
            "a run finished before the kill was changed or lost: {r:?}"
        );
    }
    // And the resumed campaign equals an uninterrupted one.
    let straight =
        run_campaign(&c, &dir.join("straight"), 1, 1, false, None, None, &|_| {}).unwrap();
    assert_eq!(straight, finished);
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(
        leftovers
            .iter()
            .all(|n| !n.to_string_lossy().contains(".tmp-")),
        "{leftovers:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Common random numbers: replicate r of two design points gets the same seed and the same clumps in the
/// same order, whatever the flow does; replicates differ; independent seeds differ between points.
#[test]
fn common_seeds_fill_two_design_points_alike() {
    use repose::experiment::lift::{LiftOptions, run_lift};
    let dir = temp("common");
    let c = Campaign::load(&design(&dir, 2)).unwrap();
    let points = c.design.points().unwrap();
    let (p1, p4) = (&points[0], &points[3]);
    assert_ne!(p1.values, p4.values);
    let lift = |point, replicate| {
        let preset = c.preset_for(point, replicate).unwrap();
        let outcome = run_lift(&preset, LiftOptions::default(), &mut |_| {}).unwrap();
        (preset.preset.numerics.seed, outcome.scales)
    };
    let (seed_1, fill_1) = lift(p1, 1);
    let (seed_4, fill_4) = lift(p4, 1);
    assert_eq!(seed_1, seed_4);
    assert_eq!(fill_1.len(), 12);
    assert_eq!(fill_1, fill_4, "the same clumps in the same order");
    let (seed_1b, fill_1b) = lift(p1, 2);
    assert_ne!(seed_1b, seed_1);
    assert_ne!(fill_1b, fill_1);

    let text = std::fs::read_to_string(dir.join("tiny.toml")).unwrap();
    let independent = dir.join("independent.toml");
    std::fs::write(
        &independent,
        text.replace("array = \"L4\"", "array = \"L4\"\nseeds = \"independent\""),
    )
    .unwrap();
    let c = Campaign::load(&independent).unwrap();
    let seed = |point| c.preset_for(point, 1).unwrap().preset.numerics.seed;
    assert_ne!(seed(p1), seed(p4));
}

/// A run that fails does not stop the campaign: the others finish and are kept, the failure is reported,
/// and the campaign ends with an error that says how many failed.
#[test]
fn a_failing_run_does_not_stop_the_others() {
    use repose::experiment::campaign::{CampaignError, CampaignEvent};
    use std::sync::Mutex;
    let dir = temp("failing");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::canonicalize("presets/demo-fast.toml").unwrap();
    // The health monitor stops any run whose spheres overlap by more than a millionth of a radius.
    let text = format!(
        r#"base_preset = "{}"
target_angle_deg = 20.0
[[factors]]
name = "overlap"
key = "numerics.max_overlap_fraction"
levels = [0.7, 0.000001]
[set]
"particles.count" = 12
"cylinder.height_m" = 0.2
"imaging.band_low_m" = 0.004
"#,
        base.display()
    );
    std::fs::write(dir.join("failing.toml"), text).unwrap();
    let c = Campaign::load(&dir.join("failing.toml")).unwrap();
    let failed = Mutex::new(Vec::new());
    let outcome = run_campaign(&c, &dir.join("out"), 1, 1, false, None, None, &|e| {
        if let CampaignEvent::Failed { run, .. } = e {
            failed.lock().unwrap().push(run.point);
        }
    });
    assert!(
        matches!(outcome, Err(CampaignError::Incomplete { failed: 1, .. })),
        "{outcome:?}"
    );
    assert_eq!(*failed.lock().unwrap(), vec![2]);
    let rows = read_rows(&dir.join("out").join("runs.csv"), &c).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].index, 1);
}

/// Replicates side by side come back in replicate order, each from its own seed, and two jobs give the
/// same angles as one (each lift is deterministic whatever runs beside it).
#[test]
fn replicates_in_parallel_equal_replicates_one_at_a_time() {
    use repose::experiment::preset::Preset;
    use repose::experiment::replicates::run_replicates;
    let sets: Vec<String> = ["particles.count=12", "cylinder.height_m=0.2"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let preset = Preset::load(Path::new("presets/demo-fast.toml"), &sets).unwrap();
    let started = std::sync::Mutex::new(Vec::new());
    let two = run_replicates(&preset, 3, 2, 1, None, &|e| {
        if let repose::experiment::replicates::ReplicateEvent::Started(run) = e {
            started.lock().unwrap().push(run.replicate);
        }
    })
    .unwrap();
    let one = run_replicates(&preset, 3, 1, 1, None, &|_| {}).unwrap();
    assert_eq!(
        two.iter().map(|r| r.replicate).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    let mut started = started.into_inner().unwrap();
    started.sort_unstable();
    assert_eq!(started, [1, 2, 3], "every replicate is started once");
    let seeds: std::collections::BTreeSet<u64> = two.iter().map(|r| r.seed).collect();
    assert_eq!(seeds.len(), 3, "each replicate has its own seed");
    let angles = |v: &[repose::experiment::replicates::ReplicateRun]| {
        v.iter()
            .map(|r| r.heap.summary.angle_deg.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(angles(&two), angles(&one));
}
