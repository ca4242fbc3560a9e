//! The inverse solve: the value of one factor at which the fitted angle equals the target, and how well it
//! is known.
//!
//! Two 95 % intervals, both from the fitted model's uncertainty (its standard error of the mean at x) and the
//! target's own standard error s_T (the measured angle is a mean of a few real tests):
//! - **Fieller** (the default, `low`/`high`): every x where the target is inside the prediction's band,
//!   (ŷ(x) − T)² ≤ t² (se_ŷ(x)² + s_T²). Exact for a model linear in its coefficients; it widens, or stays
//!   open, when the slope is barely significant, which the delta method hides.
//! - **delta method** (`delta_low`/`delta_high`): x̂ ± t · √(se_ŷ(x̂)² + s_T²) / |∂ŷ/∂x|.
//!
//! t is Student's on the regression's residual degrees of freedom.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::DoeError;
use super::analysis::Dataset;
use super::regression::Regression;

/// A confidence interval for the solved factor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The solved factor.
    pub factor: String,
    /// Lower end of the Fieller interval (NaN when it does not close within the scanned range).
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub low: f64,
    /// Upper end of the Fieller interval.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub high: f64,
    /// Confidence level.
    pub confidence: f64,
    /// "fieller": how `low` and `high` were found.
    pub method: String,
    /// Delta-method standard error of the solved value.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub delta_se: f64,
    /// Lower end of the delta-method interval.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub delta_low: f64,
    /// Upper end of the delta-method interval.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub delta_high: f64,
    /// Standard error of the target angle that entered the intervals, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub target_se_deg: f64,
    /// Runs the regression rests on.
    pub runs: usize,
}

/// Solves `factor` for `target` (with standard error `target_se_deg`, 0 for an exact target) with the other
/// factors at `fixed` (all of them must be given).
pub fn solve(
    reg: &Regression,
    data: &Dataset,
    factor: &str,
    fixed: &BTreeMap<String, f64>,
    target: f64,
    target_se_deg: f64,
) -> Result<(BTreeMap<String, f64>, Interval), DoeError> {
    if !(target_se_deg >= 0.0 && target_se_deg.is_finite()) {
        return Err(DoeError::BadInput(format!(
            "target standard error = {target_se_deg} (allowed: >= 0)"
        )));
    }
    let names = reg.factors();
    let k = names
        .iter()
        .position(|n| n == factor)
        .ok_or_else(|| DoeError::UnknownFactor {
            factor: factor.to_string(),
            factors: names.join(", "),
        })?;
    let mut x = vec![0.0; names.len()];
    for (i, n) in names.iter().enumerate() {
        if i != k {
            x[i] = *fixed.get(n).ok_or_else(|| DoeError::MissingHeld {
                factor: factor.to_string(),
                missing: n.clone(),
            })?;
        }
    }
    if let Some(extra) = fixed.keys().find(|n| !names.contains(n) || *n == factor) {
        return Err(DoeError::NotHoldable {
            name: extra.clone(),
        });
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
        (mean - target).abs() <= tc * (se * se + target_se_deg * target_se_deg).sqrt()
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
    let h = 1e-6 * span;
    let slope = (at(root + h).0 - at(root - h).0) / (2.0 * h);
    let se_fit = at(root).1;
    let delta_se = (se_fit * se_fit + target_se_deg * target_se_deg).sqrt() / slope.abs();
    let mut solution = fixed.clone();
    solution.insert(factor.to_string(), root);
    Ok((
        solution,
        Interval {
            factor: factor.to_string(),
            low,
            high,
            confidence,
            method: "fieller".into(),
            delta_se,
            delta_low: root - tc * delta_se,
            delta_high: root + tc * delta_se,
            target_se_deg,
            runs: data.response.len(),
        },
    ))
}
