//! `repose calibrate`'s sequential design against a synthetic heap simulator (a known response plus
//! seeded Gaussian noise, no DEM): the interval's coverage, every stopping reason, and resume.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use repose::doe::sequential::{Decision, Observation, Settings, StopReason, decide};
use repose::experiment::calibration::{
    CalibrationEvent, HeapSimulator, Report, RunOptions, run_calibration,
};
use repose::experiment::campaign::run_seed;
use repose::experiment::run::{HeapOutcome, HeapSummary};
use repose::rng::SeededRng;

/// θ(x) = `truth(x)` + N(0, σ²), the noise drawn from the seed and x alone.
struct Synthetic {
    truth: fn(f64) -> f64,
    sigma_deg: f64,
    base_seed: u64,
    /// Cancels after this many heaps (for the resume test).
    stop_after: Option<(usize, &'static AtomicBool)>,
    made: AtomicUsize,
}

impl Synthetic {
    fn new(truth: fn(f64) -> f64, sigma_deg: f64, base_seed: u64) -> Self {
        Self {
            truth,
            sigma_deg,
            base_seed,
            stop_after: None,
            made: AtomicUsize::new(0),
        }
    }
}

fn gaussian(seed: u64, x: f64) -> f64 {
    let mut r = SeededRng::stream(seed, x.to_bits());
    let (u1, u2) = (r.uniform().max(1e-300), r.uniform());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl HeapSimulator for Synthetic {
    fn heap(
        &self,
        x: f64,
        seed: u64,
        _threads: usize,
        cancel: Option<&AtomicBool>,
    ) -> Result<HeapOutcome, String> {
        if let Some((n, flag)) = self.stop_after
            && self.made.fetch_add(1, Ordering::SeqCst) >= n
        {
            flag.store(true, Ordering::SeqCst);
        }
        if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
            return Err("cancelled".into());
        }
        let angle = (self.truth)(x) + self.sigma_deg * gaussian(seed, x);
        Ok(HeapOutcome {
            summary: HeapSummary {
                angle_deg: angle,
                flank_sd_deg: 3.0,
                paper_views_angle_deg: angle,
                paper_flanks_deg: vec![angle; 4],
                final_mean_omega_rad_s: 0.0,
            },
            flank_count: 16,
        })
    }

    fn base_seed(&self) -> u64 {
        self.base_seed
    }
}

/// A fresh folder for one test.
fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("repose-calibrate-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn line(x: f64) -> f64 {
    25.0 + 60.0 * x
}

/// The paper-like case: A over 0.005–0.1, 60° a unit, heaps scattering by 2°.
fn settings(target: f64, sd: f64, tolerance: f64, max_lifts: usize) -> Settings {
    Settings {
        factor: "A".into(),
        low: 0.005,
        high: 0.1,
        levels: 9,
        target_deg: target,
        target_sd_deg: sd,
        target_tests: 3,
        tolerance,
        max_lifts,
        batch: 2,
    }
}

fn calibrate(
    s: &Settings,
    sim: &Synthetic,
    out: &Path,
    resume: bool,
    cancel: Option<&AtomicBool>,
) -> Report {
    run_calibration(
        s,
        sim,
        out,
        &RunOptions {
            jobs: 2,
            threads_per_job: 1,
            resume,
            validate: 0,
            key: None,
            cancel,
        },
        &|_: CalibrationEvent| {},
    )
    .unwrap()
}

/// Over 1000 calibrations with a random real target (its mean drawn from the target's own scatter) the
/// 95 % Fieller interval holds the true value 93–97 % of the time (the binomial SD of the rate is 0.7 %).
/// The design is driven directly (the same decisions `run_calibration` makes, without the files).
#[test]
fn the_interval_covers_the_true_value_95_percent_of_the_time() {
    let (true_target, sd, tests) = (28.0, 1.6, 3.0);
    let x_true = (true_target - 25.0) / 60.0;
    let trials = 1000;
    let (mut covered, mut lifts) = (0, 0);
    for trial in 0..trials {
        let measured = true_target + sd / f64::sqrt(tests) * gaussian(1_000_000 + trial, 0.5);
        let s = settings(measured, sd, 0.01, 30);
        let mut obs = Vec::new();
        let fitted = loop {
            let (f, d) = decide(&s, &obs).unwrap();
            match d {
                Decision::Run(plan) => obs.extend(plan.iter().map(|l| Observation {
                    x: l.x,
                    angle_deg: line(l.x) + 2.0 * gaussian(run_seed(trial, 0, l.replicate), l.x),
                })),
                Decision::Stop(_) => break f.unwrap(),
            }
        };
        lifts += obs.len();
        let inside = fitted.interval.as_ref().is_some_and(|i| {
            (i.low.is_nan() || i.low <= x_true) && (i.high.is_nan() || x_true <= i.high)
        });
        covered += usize::from(inside);
    }
    let rate = covered as f64 / trials as f64;
    eprintln!(
        "coverage {rate:.3} over {trials} calibrations, {:.1} lifts each",
        lifts as f64 / trials as f64
    );
    assert!((0.93..=0.97).contains(&rate), "coverage {rate}");
}

/// A tolerance the lifts can reach with an exactly known target stops on the tolerance, with the
/// interval's larger half within it.
#[test]
fn an_exact_target_stops_on_the_tolerance() {
    let dir = temp("exact");
    let s = settings(28.0, 0.0, 0.02, 60);
    let r = calibrate(&s, &Synthetic::new(line, 1.0, 7), &dir, false, None);
    match r.stop {
        Some(StopReason::Tolerance { half_width }) => assert!(half_width <= 0.02, "{half_width}"),
        other => panic!("{other:?}"),
    }
    assert!(r.lifts < 60, "{} lifts", r.lifts);
    let x = r.solution().unwrap();
    assert!((x - 0.05).abs() < 0.02, "A = {x}");
}

/// A real test with a large scatter stops the lifts and says how many real tests would reach the tolerance.
#[test]
fn a_scattered_target_says_more_real_tests_are_needed() {
    let dir = temp("scatter");
    let s = settings(28.0, 4.0, 0.005, 200);
    let r = calibrate(&s, &Synthetic::new(line, 0.5, 3), &dir, false, None);
    match r.stop {
        Some(StopReason::TargetScatter {
            share,
            real_tests_needed_exact_simulation,
            ..
        }) => {
            assert!(share >= 0.9, "{share}");
            // t · 4 / √n / 60 ≤ 0.005 needs n ≈ (2 · 4 / 0.3)² ≈ 700.
            assert!(
                real_tests_needed_exact_simulation > 100,
                "{real_tests_needed_exact_simulation}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(r.lifts < 200);
}

/// The budget stops a calibration whose tolerance the noise does not allow.
#[test]
fn the_budget_stops_a_tolerance_out_of_reach() {
    let dir = temp("budget");
    let s = settings(28.0, 0.0, 0.003, 12);
    let r = calibrate(&s, &Synthetic::new(line, 2.0, 5), &dir, false, None);
    assert_eq!(r.stop, Some(StopReason::Budget { lifts: 12 }));
    assert_eq!(r.lifts, 12);
    assert!(
        r.lifts_for_tolerance.is_some_and(|n| n > 12),
        "{:?}",
        r.lifts_for_tolerance
    );
}

/// A target no value of the range reaches stops early and gives the angles the range reaches.
#[test]
fn a_target_out_of_range_stops_and_gives_the_reach() {
    let dir = temp("range");
    let s = settings(45.0, 1.0, 0.005, 40);
    let r = calibrate(&s, &Synthetic::new(line, 1.0, 9), &dir, false, None);
    match r.stop {
        Some(StopReason::OutOfRange {
            reach_low_deg,
            reach_high_deg,
        }) => {
            assert!(reach_high_deg < 45.0 && reach_low_deg < reach_high_deg);
            assert!((20.0..30.0).contains(&reach_low_deg), "{reach_low_deg}");
        }
        other => panic!("{other:?}"),
    }
    assert!(r.lifts <= 10, "{} lifts", r.lifts);
}

/// A curved response is fitted by a quadratic once the straight line's lack of fit shows, and the
/// solution lands on the curve's.
#[test]
fn a_curved_response_switches_to_a_quadratic() {
    fn curve(x: f64) -> f64 {
        20.0 + 4000.0 * (x - 0.005) * (0.105 - x)
    }
    let dir = temp("curve");
    // 20 + 4000·(x − 0.005)(0.105 − x) = 26 at x ≈ 0.0212 (the rising side).
    let s = settings(26.0, 0.0, 0.004, 60);
    let r = calibrate(&s, &Synthetic::new(curve, 0.3, 11), &dir, false, None);
    let last = r.rounds.last().unwrap();
    assert_eq!(last.terms, "quadratic", "{last:?}");
    let x = r.solution().unwrap();
    let x_true = 0.055 - (0.0025f64 - 6.0 / 4000.0).sqrt();
    assert!((x - x_true).abs() < 0.006, "A = {x}, true {x_true}");
}

/// A calibration stopped after 5 heaps and resumed writes the same runs.csv as one that ran through.
#[test]
fn a_killed_and_resumed_calibration_gives_the_same_runs() {
    static CANCEL: AtomicBool = AtomicBool::new(false);
    let dir = temp("resume");
    let s = settings(28.0, 0.5, 0.01, 24);
    let whole = dir.join("whole");
    let r1 = calibrate(&s, &Synthetic::new(line, 2.0, 21), &whole, false, None);
    let cut = dir.join("cut");
    let mut stopping = Synthetic::new(line, 2.0, 21);
    stopping.stop_after = Some((5, &CANCEL));
    let stopped = calibrate(&s, &stopping, &cut, false, Some(&CANCEL));
    assert_eq!(stopped.stop, Some(StopReason::Stopped));
    assert!(
        stopped.lifts >= 4 && stopped.lifts < r1.lifts,
        "{} lifts",
        stopped.lifts
    );
    // Without --resume the folder is refused; with it the calibration carries on.
    let refused = run_calibration(
        &s,
        &Synthetic::new(line, 2.0, 21),
        &cut,
        &RunOptions {
            jobs: 2,
            threads_per_job: 1,
            resume: false,
            validate: 0,
            key: None,
            cancel: None,
        },
        &|_: CalibrationEvent| {},
    );
    assert!(refused.is_err());
    let r2 = calibrate(&s, &Synthetic::new(line, 2.0, 21), &cut, true, None);
    assert_eq!(r1.lifts, r2.lifts);
    assert_eq!(r1.stop, r2.stop);
    let a = std::fs::read_to_string(whole.join("runs.csv")).unwrap();
    let b = std::fs::read_to_string(cut.join("runs.csv")).unwrap();
    assert_eq!(a, b);
    // Other settings are refused on resume.
    let mut other = s.clone();
    other.tolerance = 0.02;
    let refused = run_calibration(
        &other,
        &Synthetic::new(line, 2.0, 21),
        &cut,
        &RunOptions {
            jobs: 2,
            threads_per_job: 1,
            resume: true,
            validate: 0,
            key: None,
            cancel: None,
        },
        &|_: CalibrationEvent| {},
    );
    assert!(refused.is_err());
}

/// A calibration that stopped on its budget with the interval still open (written as JSON nulls) reads
/// back, and resumes with a larger budget into the runs one run with that budget from the start makes.
#[test]
fn an_open_interval_reads_back_and_a_larger_budget_resumes() {
    let dir = temp("open");
    let short = settings(28.0, 0.0, 0.001, 4);
    let first = calibrate(
        &short,
        &Synthetic::new(line, 12.0, 31),
        &dir.join("cut"),
        false,
        None,
    );
    let open = first.interval.as_ref().unwrap();
    assert!(open.low.is_nan() || open.high.is_nan(), "{open:?}");
    let back = repose::experiment::calibration::read_report(&dir.join("cut")).unwrap();
    assert_eq!(back.lifts, 4);
    assert_eq!(
        back.interval.as_ref().unwrap().low.is_nan(),
        open.low.is_nan()
    );
    let long = settings(28.0, 0.0, 0.001, 10);
    let resumed = calibrate(
        &long,
        &Synthetic::new(line, 12.0, 31),
        &dir.join("cut"),
        true,
        None,
    );
    let whole = calibrate(
        &long,
        &Synthetic::new(line, 12.0, 31),
        &dir.join("whole"),
        false,
        None,
    );
    assert_eq!(resumed.lifts, 10);
    let a = std::fs::read_to_string(dir.join("whole").join("runs.csv")).unwrap();
    let b = std::fs::read_to_string(dir.join("cut").join("runs.csv")).unwrap();
    assert_eq!(a, b);
    assert_eq!(whole.stop, resumed.stop);
}

/// `repose analyze` reads a calibration's runs.csv as any campaign's (the round and flank count are not
/// factors).
#[test]
fn analyze_reads_the_runs_file() {
    let dir = temp("analyze");
    let s = settings(28.0, 0.0, 0.05, 8);
    calibrate(&s, &Synthetic::new(line, 1.0, 2), &dir, false, None);
    let data =
        repose::doe::analysis::Dataset::from_csv(&dir.join("runs.csv"), "angle_deg", None).unwrap();
    assert_eq!(data.factors, vec!["A".to_string()]);
}
