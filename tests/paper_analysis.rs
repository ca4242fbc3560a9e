//! The paper's Table 3 analysis, Eq. 12 as recomputed, the calibrated 0.048, and the static friction.
//!
//! Tolerances: printed figures have 2–4 significant digits; where our honest computation differs from a
//! printed figure (A coefficient 119.50 vs 118.75, K3(A) 13.12 vs 13.17, p(B) 0.123 vs 0.118), the test pins
//! the computed value and README.md documents the difference.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;

use repose::doe::analysis::{Dataset, analyze};
use repose::doe::regression::TermSet;
use repose::doe::solve::solve;

fn table3() -> Dataset {
    Dataset::from_csv(Path::new("presets/paper-table3.csv"), "angle_deg", None).unwrap()
}

#[test]
fn range_analysis_matches_table_3() {
    let data = table3();
    assert_eq!(data.factors, vec!["A", "B"]);
    let a = analyze(&data, 31.47, TermSet::Linear).unwrap();
    let ra = &a.range_analysis["A"];
    let rb = &a.range_analysis["B"];
    // Printed: K1..K3 (A) 42.67, 21.23, 13.17; (B) 27.97, 22.65, 26.45; R 9.83 / 1.77; optimal A3 B2.
    let close = |got: f64, printed: f64, tol: f64| {
        assert!((got - printed).abs() <= tol, "{got} vs printed {printed}")
    };
    close(ra.K[0], 42.67, 0.02);
    close(ra.K[1], 21.23, 0.02);
    close(ra.K[2], 13.12, 0.01); // printed 13.17 adds run 9 as "5 %" (computed 4.96 %)
    close(rb.K[0], 27.97, 0.02);
    close(rb.K[1], 22.65, 0.02);
    close(rb.K[2], 26.41, 0.01); // printed 26.45, same cause
    close(ra.k[0], 14.22, 0.02);
    close(rb.k[1], 7.55, 0.02);
    close(ra.R, 9.85, 0.01);
    close(rb.R, 1.77, 0.01);
    assert_eq!((ra.optimal_level, rb.optimal_level), (3, 2));
}

#[test]
fn regression_reproduces_equation_12() {
    let a = analyze(&table3(), 31.47, TermSet::Linear).unwrap();
    let g = &a.regression;
    let coef = |n: &str| g.terms.iter().find(|t| t.name == n).unwrap().clone();
    // θ = 24.86 + 118.75 A + 30.08 B as printed; the least-squares fit of the printed angles gives 119.50 for A.
    assert!((coef("intercept").coef - 24.849).abs() < 1e-3);
    assert!((coef("A").coef - 119.5).abs() < 1e-9);
    assert!((coef("B").coef - 30.0833).abs() < 1e-3);
    assert!((g.r2 - 0.90).abs() < 0.005, "R² {}", g.r2);
    assert!(g.f_p < 0.05, "model significant");
    assert!(
        coef("intercept").p < 0.001 && coef("A").p < 0.001,
        "constant and A extremely significant"
    );
    assert!(
        (coef("B").p - 0.118).abs() < 0.01 && coef("B").p > 0.05,
        "B not significant: p = {}",
        coef("B").p
    );
    assert_eq!(g.df_resid, 6);
}

#[test]
fn inverse_solve_gives_the_calibrated_rolling_friction() {
    let data = table3();
    let a = analyze(&data, 31.47, TermSet::Linear).unwrap();
    let fixed = [("B".to_string(), 0.03)].into_iter().collect();
    let (solution, interval) = solve(&a.regression, &data, "A", &fixed, 31.47, 0.0).unwrap();
    let mu_r = solution["A"];
    assert_eq!((mu_r * 1000.0).round() / 1000.0, 0.048, "calibrated {mu_r}");
    assert!(
        interval.low < mu_r && mu_r < interval.high && interval.high - interval.low < 0.03,
        "{interval:?}"
    );
    assert_eq!(interval.runs, 9);
    // The delta method about the same root: symmetric, and close to Fieller's when the slope is clear.
    assert!((interval.delta_high + interval.delta_low - 2.0 * mu_r).abs() < 1e-12);
    assert!(
        (interval.delta_high - interval.delta_low) / (interval.high - interval.low) - 1.0 < 0.2
    );
    // The real test's own scatter (31.47 ± 1.6°, three tests) widens both intervals.
    let (_, noisy) = solve(&a.regression, &data, "A", &fixed, 31.47, 1.6 / 3f64.sqrt()).unwrap();
    assert!(
        noisy.low < interval.low && noisy.high > interval.high,
        "{noisy:?}"
    );
    assert!(noisy.delta_se > interval.delta_se);
}

#[test]
fn richer_models_are_selectable_and_refused_when_unidentifiable() {
    let data = table3();
    let inter = analyze(&data, 31.47, TermSet::Interaction).unwrap();
    assert_eq!(inter.regression.terms.len(), 4);
    assert!(inter.regression.r2 >= 0.90);
    let full = analyze(&data, 31.47, TermSet::Full).unwrap();
    assert_eq!(full.regression.terms.len(), 6);
    assert_eq!(full.regression.df_resid, 3);
}

/// Blocking by replicate: each replicate shifts every point by its own amount (a shared fill), and the
/// factor's effect is the same within every replicate. The blocked fit finds the slope exactly; the plain
/// fit sees the shifts as noise.
#[test]
fn blocks_remove_a_shared_shift_per_replicate() {
    use repose::doe::analysis::analyze_blocked;
    let shifts = [0.0, 3.0, -2.0];
    let (mut a, mut y, mut blocks) = (Vec::new(), Vec::new(), Vec::new());
    for (r, shift) in shifts.iter().enumerate() {
        for level in [0.01, 0.03, 0.05] {
            a.push(level);
            // A small within-replicate wobble keeps the residual non-zero.
            y.push(25.0 + 100.0 * level + shift + if r == 1 { 0.01 } else { -0.005 });
            blocks.push(r + 1);
        }
    }
    let data = Dataset {
        factors: vec!["A".into()],
        columns: vec![a],
        response: y,
        ..Default::default()
    };
    let plain = analyze_blocked(&data, None, 30.0, TermSet::Linear).unwrap();
    let blocked = analyze_blocked(&data, Some(&blocks), 30.0, TermSet::Linear).unwrap();
    let slope = |an: &repose::doe::analysis::Analysis| an.regression.terms[1].clone();
    assert!((slope(&blocked).coef - 100.0).abs() < 1e-6);
    assert!(slope(&blocked).std_err < 1e-3 * slope(&plain).std_err);
    assert_eq!(
        blocked.regression.terms.len(),
        4,
        "intercept, A and two block terms"
    );
    assert_eq!(blocked.regression.df_resid, 5);
    // Effect coding: the intercept is the average over the replicates.
    assert!((blocked.regression.terms[0].coef - (25.0 + 1.0 / 3.0)).abs() < 0.01);
    assert!(blocked.lack_of_fit.is_none() && plain.lack_of_fit.is_some());
}

/// The solve's refusals are typed and worded in the analysis' own terms (the app shows them as they
/// are); `repose analyze` words the same refusals with its flags (`tests/cli.rs`).
#[test]
fn the_solves_refusals_name_no_command_line_flag() {
    let data = table3();
    let a = analyze(&data, 31.47, TermSet::Linear).unwrap();
    let none = std::collections::BTreeMap::new();
    let missing = solve(&a.regression, &data, "A", &none, 31.47, 0.0).unwrap_err();
    assert!(
        matches!(&missing, repose::doe::DoeError::MissingHeld { factor, missing } if factor == "A" && missing == "B")
    );
    let unknown = solve(&a.regression, &data, "C", &none, 31.47, 0.0).unwrap_err();
    for e in [missing, unknown] {
        assert!(!e.to_string().contains("--"), "{e}");
    }
    assert!(
        !analyze(&data, 95.0, TermSet::Linear)
            .unwrap_err()
            .to_string()
            .contains("--")
    );
}
