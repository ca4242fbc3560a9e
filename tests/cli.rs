//! The headless CLI: JSON contracts, closed-form agreement, bad-input exit codes.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::process::Command;

fn repose(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_repose"))
        .args(args)
        .output()
        .expect("run repose")
}

fn json(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON document ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Parameters the verification suite does not use: a 17 mm sphere, E = 3.3 GPa, ν = 0.27, ρ = 1234,
/// at 1.7 m/s on an identical sphere. Closed forms of docs/physics.md §3.1, 1 % tolerance.
#[test]
fn impact_matches_closed_forms_on_fresh_parameters() {
    let out = repose(&[
        "impact",
        "--radius-m",
        "0.017",
        "--youngs-modulus-pa",
        "3.3e9",
        "--poisson",
        "0.27",
        "--density-kg-m3",
        "1234",
        "--target",
        "sphere",
        "--normal-speed-m-s",
        "1.7",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let (r, e, nu, rho, speed) = (0.017f64, 3.3e9f64, 0.27f64, 1234.0f64, 3.4f64);
    let m_eff = 0.5 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * rho;
    let (r_eff, e_eff) = (0.5 * r, e / (2.0 * (1.0 - nu * nu)));
    let delta = (15.0 * m_eff * speed * speed / (16.0 * e_eff * r_eff.sqrt())).powf(0.4);
    let force = 4.0 / 3.0 * e_eff * r_eff.sqrt() * delta.powf(1.5);
    let tc = 2.86827 * (m_eff * m_eff / (r_eff * e_eff * e_eff * speed)).powf(0.2);
    let close = |key: &str, expected: f64| {
        let got = v[key].as_f64().unwrap_or(f64::NAN);
        assert!(
            (got - expected).abs() <= 0.01 * expected.abs(),
            "{key}: {got} vs {expected}"
        );
    };
    close("max_overlap_m", delta);
    close("max_normal_force_n", force);
    close("contact_time_s", tc);
    close("restitution", 1.0);
    for key in ["rebound_velocity_m_s", "rebound_angular_velocity_rad_s"] {
        assert_eq!(v[key].as_array().map(Vec::len), Some(3), "{key}");
    }
    // The moving sphere comes back along +z at the impact speed.
    let vz = v["rebound_velocity_m_s"][2].as_f64().unwrap();
    assert!((vz - 1.7).abs() < 0.017, "rebound {vz}");
}

#[test]
fn impact_with_restitution_on_a_plane() {
    let out = repose(&[
        "impact",
        "--radius-m",
        "0.004",
        "--shear-modulus-pa",
        "1e8",
        "--poisson",
        "0.35",
        "--density-kg-m3",
        "900",
        "--normal-speed-m-s",
        "0.8",
        "--restitution",
        "0.45",
        "--dt-fraction",
        "0.0025",
        "--json",
    ]);
    assert!(out.status.success());
    let e = json(&out)["restitution"].as_f64().unwrap();
    assert!((e - 0.45).abs() < 2e-3, "restitution {e}");
}

#[test]
fn bad_input_exits_2_and_names_the_flag() {
    let out = repose(&[
        "impact",
        "--youngs-modulus-pa",
        "1e9",
        "--poisson",
        "0.6",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("poisson") && err.contains("0.6") && err.contains("0.5"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "nothing on stdout for a refusal");

    let out = repose(&["impact", "--youngs-modulus-pa", "-5", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("modulus"));

    let out = repose(&[
        "impact",
        "--youngs-modulus-pa",
        "1e9",
        "--restitution",
        "0",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("restitution"));

    let out = repose(&["impact", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));

    // The app's --json is for its measurements only; without one it is refused before a window opens.
    if cfg!(feature = "gui") {
        let out = repose(&["gui", "--json"]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--json") && err.contains("--time-lift"),
            "{err}"
        );
    }

    // Validation's inputs are checked by the library's one rule and worded with the flags.
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/presets/paper-anthracite.toml");
    for (flags, words) in [
        (
            &["--measured", "31,95"][..],
            "--measured: 95 is out of range",
        ),
        (
            &["--measured", "31", "--replicates", "0"][..],
            "--replicates = 0",
        ),
        (
            &["--measured", "31", "--half-width-deg", "0"][..],
            "--half-width-deg = 0",
        ),
    ] {
        let mut args = vec!["validate", "--preset", paper];
        args.extend_from_slice(flags);
        let out = repose(&args);
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(words), "{flags:?}: {err}");
        assert!(out.stdout.is_empty(), "nothing on stdout for a refusal");
    }

    // The imaging limits likewise: one check, measure's flags in its words (a particle file of
    // three spheres on the plate).
    let dir = std::env::temp_dir().join(format!("repose-cli-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("heap.csv");
    std::fs::write(
        &file,
        "x,y,z,radius\n0,0,0.01,0.01\n0.02,0,0.01,0.01\n0,0,0.03,0.01\n",
    )
    .unwrap();
    let file = file.to_string_lossy().to_string();
    for (flags, words) in [
        (
            &["--azimuths", "91"][..],
            "--azimuths = 91 (allowed: 1..=90)",
        ),
        (
            &["--pixel-m", "0.02"][..],
            "--pixel-m = 0.02 (allowed: 0 < p <= 0.01)",
        ),
    ] {
        let mut args = vec!["measure", file.as_str()];
        args.extend_from_slice(flags);
        let out = repose(&args);
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(words), "{flags:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn verify_json_contract() {
    let out = repose(&[
        "verify",
        "--only",
        "chung-ooi-1",
        "--only",
        "clump-mass",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let v = json(&out);
    let checks = v["checks"].as_array().unwrap();
    assert!(checks.len() >= 10);
    for c in checks {
        for key in ["name", "expected", "measured", "tolerance", "pass"] {
            assert!(c.get(key).is_some(), "check lacks {key}");
        }
    }
    assert_eq!(v["failed"].as_u64(), Some(0));
    assert_eq!(v["passed"].as_u64(), Some(checks.len() as u64));
}

#[test]
fn bench_json_contract_on_a_tiny_bed() {
    let out = repose(&[
        "bench",
        "--spheres",
        "200",
        "--settle-steps",
        "200",
        "--steps",
        "50",
        "--threads",
        "1",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    for key in [
        "ns_per_sphere_step",
        "sphere_steps_per_s",
        "spheres",
        "steps",
        "threads",
        "contacts_per_sphere",
    ] {
        assert!(v.get(key).is_some(), "bench lacks {key}");
    }
    assert_eq!(v["spheres"].as_u64(), Some(200));
    assert_eq!(v["threads"].as_u64(), Some(1));
    assert!(v["ns_per_sphere_step"].as_f64().unwrap() > 0.0);
}

/// The CPU check (its CPUID part) runs before anything built for x86-64-v3, so on an older CPU it must not itself use an
/// instruction that CPU lacks: its compiled body holds no VEX-encoded (AVX) instruction. The disassembly
/// comes from binutils' objdump, which the Rust toolchain's linker set-up brings. A build for the baseline
/// has no check to inspect (see src/cpu_check.rs).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[test]
fn cpu_check_uses_no_avx_instruction() {
    let out = Command::new("objdump")
        .args([
            "-d",
            "--no-show-raw-insn",
            "-C",
            env!("CARGO_BIN_EXE_repose"),
        ])
        .output()
        .expect("objdump runs");
    assert!(out.status.success(), "objdump failed");
    let text = String::from_utf8_lossy(&out.stdout);
    for function in ["require_x86_64_v3", "has_x86_64_v3"] {
        let start = text
            .find(&format!("<repose::cpu_check::{function}>:"))
            .unwrap_or_else(|| panic!("{function} is a function of its own (#[inline(never)])"));
        let body: Vec<&str> = text[start..]
            .lines()
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .collect();
        assert!(body.len() > 3, "{function}'s body was found: {body:?}");
        let vex: Vec<&&str> = body
            .iter()
            .filter(|l| {
                l.split('\t')
                    .nth(1)
                    .is_some_and(|m| m.trim_start().starts_with('v') || m.contains("ymm"))
            })
            .collect();
        assert!(vex.is_empty(), "AVX instructions in {function}: {vex:?}");
    }
}

/// `repose calibrate` on a 12-clump demo lift: four lifts within the budget, every one in runs.csv, the
/// stop in calibration.json; bad settings exit 2 and write nothing.
#[test]
fn calibrate_runs_a_tiny_calibration_and_refuses_bad_settings() {
    let dir = std::env::temp_dir().join(format!("repose-cli-calibrate-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out_dir = dir.join("cal");
    let out_arg = out_dir.display().to_string();
    let common = [
        "calibrate",
        "--preset",
        "presets/demo-fast.toml",
        "--set",
        "particles.count=12",
        "--set",
        "cylinder.height_m=0.2",
        "--set",
        "imaging.band_low_m=0.004",
        "--name",
        "A",
        "--target",
        "20",
        "--target-sd",
        "1",
        "--target-n",
        "3",
        "--max-lifts",
        "4",
        "--jobs",
        "2",
        "--threads",
        "2",
        "--out",
        &out_arg,
    ];
    let with = |extra: &[&str]| {
        let mut a: Vec<&str> = common.to_vec();
        a.extend_from_slice(extra);
        repose(&a)
    };
    let bad = with(&[
        "--factor",
        "interactions.coal_coal.rolling_friction=0.01:0.05",
        "--tolerance",
        "0",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("tolerance"));
    let bad_key = with(&[
        "--factor",
        "interactions.coal_coal.nonsense=0.01:0.05",
        "--tolerance",
        "0.001",
    ]);
    assert_eq!(bad_key.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad_key.stderr).contains("nonsense"));
    assert!(
        !out_dir.exists(),
        "refused settings wrote {}",
        out_dir.display()
    );
    let out = with(&[
        "--factor",
        "interactions.coal_coal.rolling_friction=0.01:0.05",
        "--tolerance",
        "0.001",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = json(&out);
    assert_eq!(report["lifts"], 4);
    assert!(report["stop"]["reason"].is_string(), "{report}");
    let runs = std::fs::read_to_string(out_dir.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 5, "{runs}");
    assert!(runs.starts_with("run,replicate,round,A,angle_deg"));
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(saved["stop"], report["stop"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// A calibration killed for real (SIGKILL) after two lifts and resumed writes the same runs.csv as one that
/// ran through: no lift lost, none repeated, the same choices.
#[test]
fn a_killed_calibration_resumes_to_the_same_runs() {
    let dir =
        std::env::temp_dir().join(format!("repose-cli-calibrate-kill-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let args = |out: &std::path::Path| -> Vec<String> {
        [
            "calibrate",
            "--preset",
            "presets/demo-fast.toml",
            "--set",
            "particles.count=12",
            "--set",
            "cylinder.height_m=0.2",
            "--set",
            "imaging.band_low_m=0.004",
            "--factor",
            "interactions.coal_coal.rolling_friction=0.01:0.05",
            "--name",
            "A",
            "--target",
            "20",
            "--tolerance",
            "0.0001",
            "--max-lifts",
            "12",
            "--jobs",
            "2",
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let whole = dir.join("whole");
    let a: Vec<String> = args(&whole);
    let done = repose(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let cut = dir.join("cut");
    let csv = cut.join("runs.csv");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_repose"))
        .args(args(&cut))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(start.elapsed().as_secs() < 120, "no lifts finished");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let at_kill = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    let total = std::fs::read_to_string(whole.join("runs.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(
        at_kill >= 2 && at_kill < total,
        "{at_kill} of {total} lifts at the kill"
    );
    let mut resume = args(&cut);
    resume.push("--resume".into());
    let resumed = repose(&resume.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(whole.join("runs.csv")).unwrap(),
        std::fs::read_to_string(&csv).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `repose analyze` prints p values a reader can read and the solution in words, not a raw map.
#[test]
fn analyze_prints_readable_p_values_and_the_solution() {
    let out = repose(&[
        "analyze",
        "--runs",
        "presets/paper-table3.csv",
        "--target",
        "31.47",
        "--solve",
        "A",
        "--fix",
        "B=0.03",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("solution A = 0.0479 with B = 0.03 held"),
        "{text}"
    );
    assert!(!text.contains("e0") && !text.contains("{\""), "{text}");
    assert!(text.contains("p 0.0010"), "the F test's p = 0.0010: {text}");
    // A refusal of the solve names the flag that fixes it.
    let out = repose(&[
        "analyze",
        "--runs",
        "presets/paper-table3.csv",
        "--target",
        "31.47",
        "--solve",
        "A",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--fix B=VALUE is needed to solve for A"),
        "{err}"
    );
}

/// A runs file whose factor column holds a word is refused with the cell's row and column (it used to
/// drop the factor and print a regression with R² −360), and a factor with one level is refused by name;
/// both exit 2.
#[test]
fn analyze_refuses_a_cell_that_is_not_a_number_and_a_single_level() {
    let dir = std::env::temp_dir().join(format!("repose-analyze-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let table = std::fs::read_to_string("presets/paper-table3.csv").unwrap();
    let header: Vec<String> = table
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    // Table 3 with `column` set to `value` in the data rows `rows` picks, analysed: its stderr.
    let refusal = |name: &str, column: &str, value: &str, rows: &dyn Fn(usize) -> bool| {
        let c = header.iter().position(|h| h == column).unwrap();
        let text: Vec<String> = table
            .lines()
            .enumerate()
            .map(|(k, l)| {
                let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
                if k > 0 && rows(k) {
                    cells[c] = value.into();
                }
                cells.join(",")
            })
            .collect();
        let path = dir.join(name);
        std::fs::write(&path, text.join("\n") + "\n").unwrap();
        let out = repose(&[
            "analyze",
            "--runs",
            path.to_str().unwrap(),
            "--target",
            "31.47",
        ]);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{err}");
        err
    };
    let err = refusal("word.csv", "A", "abc", &|k| k == 3);
    assert!(err.contains("row 4") && err.contains("column 'A'"), "{err}");
    // Every run at B = 0.03: B cannot be estimated.
    let err = refusal("one-level.csv", "B", "0.03", &|_| true);
    assert!(err.contains("factor 'B' has one level"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
