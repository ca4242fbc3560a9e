//! The inverse solve: the value of one factor at which the fitted angle equals the target.

use std::collections::BTreeMap;

use serde::Serialize;

use super::DoeError;
use super::analysis::Dataset;
use super::regression::Regression;

/// A confidence interval for the solved factor.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// The solved factor.
    pub factor: String,
    /// Lower end (NaN when the band does not close within the scanned range).
    pub low: f64,
    /// Upper end.
    pub high: f64,
    /// Confidence level of the band of the fitted mean.
    pub confidence: f64,
}

/// Solves `factor` for `target` with the other factors at `fixed` (all of them must be given).
pub fn solve(
    reg: &Regression,
    data: &Dataset,
    factor: &str,
    fixed: &BTreeMap<String, f64>,
    target: f64,
) -> Result<(BTreeMap<String, f64>, Interval), DoeError> {
    let names = reg.factors();
    let k = names.iter().position(|n| n == factor).ok_or_else(|| {
        DoeError::BadInput(format!(
            "--solve {factor}: no such factor (factors: {})",
            names.join(", ")
        ))
    })?;
    let mut x = vec![0.0; names.len()];
    for (i, n) in names.iter().enumerate() {
        if i != k {
            x[i] = *fixed.get(n).ok_or_else(|| {
                DoeError::BadInput(format!("--fix {n}=VALUE is needed to solve for {factor}"))
            })?;
        }
    }
    if let Some(extra) = fixed.keys().find(|n| !names.contains(n) || *n == factor) {
        return Err(DoeError::BadInput(format!(
            "--fix {extra}: not a factor that can be fixed here"
        )));
    }
    let col = &data.columns[k];
    let (lo, hi) = col.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
        (a.0.min(*v), a.1.max(*v))
    });
    let span = (hi - lo).max(f64::EPSILON);
    let (scan_lo, scan_hi) = (lo - span, hi + span);
    let at = |v: f64| {
        let mut xv = x.clone();
        xv[k] = v;
        reg.predict(&xv)
    };
    // Scan for the sign change of fitted − target, then bisect it.
    const STEPS: usize = 6000;
    let grid: Vec<f64> = (0..=STEPS)
        .map(|i| scan_lo + (scan_hi - scan_lo) * i as f64 / STEPS as f64)
        .collect();
    let f = |v: f64| at(v).0 - target;
    let bracket = grid
        .windows(2)
        .find(|w| f(w[0]) == 0.0 || f(w[0]).signum() != f(w[1]).signum());
    let Some(w) = bracket else {
        return Err(DoeError::BadInput(format!(
            "the fitted angle does not reach {target}° for {factor} within [{scan_lo:.4}, {scan_hi:.4}] (three times the design range)"
        )));
    };
    let (mut a, mut b) = (w[0], w[1]);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if f(a).signum() == f(m).signum() {
            a = m
        } else {
            b = m
        }
    }
    let root = 0.5 * (a + b);
    let confidence = 0.95;
    let tc = reg.t_critical(confidence);
    let inside = |v: f64| {
        let (mean, se) = at(v);
        (mean - target).abs() <= tc * se
    };
    // Walk out from the root on the grid to the edges of the set where the target is inside the band.
    let i0 = grid.iter().position(|g| *g >= root).unwrap_or(STEPS);
    let mut low = f64::NAN;
    for i in (0..i0).rev() {
        if !inside(grid[i]) {
            low = grid[i + 1];
            break;
        }
    }
    let mut high = f64::NAN;
    for g in grid.iter().skip(i0) {
        if !inside(*g) {
            high = *g;
            break;
        }
        high = f64::NAN;
    }
    if high.is_nan() {
        // The band is still open at the scan's end; leave NaN to say so.
    } else if let Some(prev) = grid.iter().take_while(|g| **g < high).last() {
        high = *prev;
    }
    let mut solution = fixed.clone();
    solution.insert(factor.to_string(), root);
    Ok((
        solution,
        Interval {
            factor: factor.to_string(),
            low,
            high,
            confidence,
        },
    ))
}
