//! The sequential design of `repose calibrate`: from the lifts so far, the fit, the solved factor with its
//! 95 % Fieller interval, whether to stop and why, and where the next batch of lifts goes.
//!
//! One free factor x on a lattice of `levels` values across [low, high] (so that lifts repeat at the same
//! values and give a pure error and a lack-of-fit test). Each decision:
//! 1. fits a straight line to every lift; when the lack-of-fit test rejects it (p < 0.05, with replicates at
//!    four levels or more) a quadratic;
//! 2. solves for the target with Fieller's interval, which counts the fit's uncertainty and the target's
//!    own standard error s_T = sd/√n ([`super::solve`]);
//! 3. stops, in this order, when the interval's larger half is at most the tolerance; when the target lies
//!    outside every angle the range can reach (the fitted angle's 95 % band over the lattice, widened by
//!    s_T); when the target's share of the solved value's variance, s_T² / (se_ŷ(x̂)² + s_T²), is at
//!    least 90 % (more lifts cannot help: more real tests can); or when the lift budget is spent. No stop
//!    but the budget's comes before the fit has 3 residual degrees of freedom;
//! 4. otherwise places the next batch greedily, one lift at a time, on the lattice value that shrinks the
//!    predicted Fieller interval most: the interval the current fit would give with the candidate lift
//!    added (the coefficients' unscaled covariance updated by Sherman–Morrison, σ̂ and the fitted angles
//!    held). For a straight line this is the c-optimal split between the ends of the range (which pin the
//!    slope) and the lattice value nearest the solution (which pins the fitted angle there); while the
//!    target is not reached at all, the lift goes where it best measures the angle's change over the range.
//!
//! Everything here is a pure function of the lifts, so a resumed calibration makes the same choices.
//! The lift of level k and replicate r uses replicate r's seed at every level (common random numbers).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::DoeError;
use super::analysis::Dataset;
use super::calibrate::Target;
use super::regression::{Regression, TermSet};
use super::replicates::lack_of_fit;
use super::solve::{Interval, solve};

/// What a sequential calibration is asked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// The free factor's name (a column of runs.csv).
    pub factor: String,
    /// Lower end of its range.
    pub low: f64,
    /// Upper end of its range.
    pub high: f64,
    /// Values on the lattice across [low, high], ends included (at least 3).
    pub levels: usize,
    /// The measured angle's mean, degrees.
    pub target_deg: f64,
    /// The real tests' standard deviation, degrees (0: an exact target).
    pub target_sd_deg: f64,
    /// Number of real tests.
    pub target_tests: usize,
    /// Stop when the 95 % interval's larger half is at most this (factor units).
    pub tolerance: f64,
    /// The lift budget (at least 3).
    pub max_lifts: usize,
    /// Lifts a round (one per job).
    pub batch: usize,
}

/// The largest target share of the solved value's variance at which more lifts still help.
pub const TARGET_SHARE_STOP: f64 = 0.9;
/// The residual degrees of freedom a fit needs before it may stop a calibration.
const MIN_DF_TO_STOP: usize = 3;
/// The lack-of-fit p below which the straight line is replaced by a quadratic.
const LACK_OF_FIT_P: f64 = 0.05;
/// Grid points of the planning scan over [low − span, high + span].
const PLAN_GRID: usize = 400;

impl Settings {
    /// Refuses settings that cannot run, naming the field and the allowed range.
    pub fn check(&self) -> Result<(), DoeError> {
        let bad = |m: String| Err(DoeError::BadInput(m));
        if !(self.low.is_finite() && self.high.is_finite() && self.low < self.high) {
            return bad(format!(
                "factor range {}:{} (allowed: finite, low < high)",
                self.low, self.high
            ));
        }
        if self.levels < 3 {
            return bad(format!("levels = {} (allowed: at least 3)", self.levels));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad(format!(
                "tolerance = {} (allowed: > 0, in the factor's units)",
                self.tolerance
            ));
        }
        if self.max_lifts < 3 {
            return bad(format!(
                "lift budget = {} (allowed: at least 3)",
                self.max_lifts
            ));
        }
        if self.batch == 0 {
            return bad("lifts a round = 0 (allowed: at least 1)".into());
        }
        if !self.target_deg.is_finite() {
            return bad(format!(
                "target = {} (allowed: finite degrees)",
                self.target_deg
            ));
        }
        self.target().standard_error_deg()?;
        Ok(())
    }

    /// The target as the analysis reads it.
    pub fn target(&self) -> Target {
        Target {
            angle_deg: self.target_deg,
            sd_deg: self.target_sd_deg,
            tests: self.target_tests,
        }
    }

    /// The factor's value at lattice level `k` (0-based).
    pub fn value(&self, k: usize) -> f64 {
        if k + 1 == self.levels {
            return self.high;
        }
        self.low + (self.high - self.low) * k as f64 / (self.levels - 1) as f64
    }

    /// The lattice level of a value, if it is one.
    pub fn level_of(&self, x: f64) -> Option<usize> {
        (0..self.levels).find(|&k| self.value(k) == x)
    }

    /// The first round: `max(3, batch)` lifts rounded up to whole rounds, spread evenly over the lattice
    /// (both ends included), all on replicate 1's seed, within the budget.
    fn initial_levels(&self) -> Vec<usize> {
        let n0 = 3usize.max(self.batch).div_ceil(self.batch) * self.batch;
        let n0 = n0.min(self.max_lifts);
        let last = (self.levels - 1) as f64;
        (0..n0)
            .map(|i| ((i as f64) * last / (n0 - 1) as f64).round() as usize)
            .collect()
    }
}

/// One finished lift as the design reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// The factor's value.
    pub x: f64,
    /// The heap's angle, degrees.
    pub angle_deg: f64,
}

/// A lift to run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PlannedLift {
    /// Lattice level (0-based).
    pub level: usize,
    /// The factor's value.
    pub x: f64,
    /// Replicate at this level (1-based): its seed is replicate `replicate`'s.
    pub replicate: usize,
}

/// What the fit of one decision says (a point of the convergence history).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundFit {
    /// Lifts the fit rests on.
    pub lifts: usize,
    /// "linear" or "quadratic".
    pub terms: String,
    /// The solved value (None when the fitted angle never reaches the target).
    pub solution: Option<f64>,
    /// Lower end of the 95 % Fieller interval (None when open or unsolved).
    pub low: Option<f64>,
    /// Upper end (None when open or unsolved).
    pub high: Option<f64>,
    /// max(x̂ − low, high − x̂) (None when open or unsolved).
    pub half_width: Option<f64>,
    /// The target's share of the solved value's variance, s_T² / (se_ŷ(x̂)² + s_T²).
    pub target_share: Option<f64>,
    /// dθ/dx at the solution (or over the range when unsolved), degrees per unit.
    pub slope_deg_per_unit: f64,
    /// Residual SD of the fit, degrees.
    pub sigma_deg: f64,
    /// Residual degrees of freedom.
    pub df_resid: usize,
    /// Pure-error SD from replicates at the same value, degrees.
    pub pure_error_sd_deg: Option<f64>,
    /// The straight line's lack-of-fit p.
    pub lack_of_fit_p: Option<f64>,
    /// The lowest and highest fitted angle over the lattice, degrees.
    pub fitted_range_deg: [f64; 2],
}

/// Why a calibration stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StopReason {
    /// The interval's larger half is at most the tolerance.
    Tolerance {
        /// That half-width.
        half_width: f64,
    },
    /// The real tests' scatter makes up at least 90 % of the interval's variance.
    TargetScatter {
        /// The target's share.
        share: f64,
        /// Real tests that would reach the tolerance with the simulation's error as it is now (None: the
        /// simulation's own error already exceeds the tolerance, so lifts are needed too).
        real_tests_needed: Option<usize>,
        /// Real tests that would reach it with an exactly known simulated response.
        real_tests_needed_exact_simulation: usize,
    },
    /// The lift budget is spent.
    Budget {
        /// Lifts run.
        lifts: usize,
    },
    /// The target lies outside every angle the range reaches.
    OutOfRange {
        /// The lowest angle the range reaches (fitted, 95 % band and target scatter included), degrees.
        reach_low_deg: f64,
        /// The highest, degrees.
        reach_high_deg: f64,
    },
    /// Stopped on request.
    Stopped,
}

impl StopReason {
    /// The reason in plain words.
    pub fn words(&self, s: &Settings) -> String {
        match self {
            Self::Tolerance { half_width } => format!(
                "converged: the 95 % interval of {} is within ±{half_width:.4} (tolerance {})",
                s.factor, s.tolerance
            ),
            Self::TargetScatter {
                share,
                real_tests_needed,
                real_tests_needed_exact_simulation,
            } => {
                let tests = match real_tests_needed {
                    Some(n) => format!(
                        "about {n} real tests (with SD {} °) would reach ±{}",
                        s.target_sd_deg, s.tolerance
                    ),
                    None => format!(
                        "±{} needs more lifts and about {real_tests_needed_exact_simulation} real tests",
                        s.tolerance
                    ),
                };
                format!(
                    "more lifts cannot help: the real tests' scatter ({} ° over {} tests) is {:.0} % of the interval's variance; {tests}",
                    s.target_sd_deg,
                    s.target_tests,
                    share * 100.0
                )
            }
            Self::Budget { lifts } => format!(
                "the lift budget is spent ({lifts} lifts) before the interval reached ±{}",
                s.tolerance
            ),
            Self::OutOfRange {
                reach_low_deg,
                reach_high_deg,
            } => format!(
                "the target {} ° is outside what {} = {}…{} reaches ({reach_low_deg:.2}–{reach_high_deg:.2} °): widen the range or check the other parameters",
                s.target_deg, s.factor, s.low, s.high
            ),
            Self::Stopped => {
                "stopped on request: the finished lifts are kept, resume carries on".to_string()
            }
        }
    }
}

/// The analysis of the lifts so far.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// The fit's summary.
    pub summary: RoundFit,
    /// The regression.
    pub regression: Regression,
    /// The solve's interval, when the target is reached.
    pub interval: Option<Interval>,
    /// The lifts as a dataset (one factor).
    pub data: Dataset,
}

/// The next step of a calibration.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Run these lifts, then decide again.
    Run(Vec<PlannedLift>),
    /// Stop.
    Stop(StopReason),
}

fn dataset(s: &Settings, obs: &[Observation]) -> Dataset {
    Dataset {
        factors: vec![s.factor.clone()],
        columns: vec![obs.iter().map(|o| o.x).collect()],
        response: obs.iter().map(|o| o.angle_deg).collect(),
        ..Default::default()
    }
}

/// Fits the lifts: a straight line, or a quadratic when the line's lack of fit is significant.
pub fn fit(s: &Settings, obs: &[Observation]) -> Result<Fitted, DoeError> {
    let data = dataset(s, obs);
    let linear = Regression::fit(
        &data.factors,
        &data.columns,
        &data.response,
        TermSet::Linear,
    )?;
    let lof = lack_of_fit(&linear, &data);
    let distinct = {
        let mut v = data.columns[0].clone();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.len()
    };
    let curved = lof.as_ref().is_some_and(|l| l.p < LACK_OF_FIT_P) && distinct >= 4;
    let regression = if curved {
        Regression::fit(
            &data.factors,
            &data.columns,
            &data.response,
            TermSet::Quadratic,
        )?
    } else {
        linear
    };
    let target = s.target();
    let se_t = target.standard_error_deg()?;
    let solved = solve(
        &regression,
        &data,
        &s.factor,
        &BTreeMap::new(),
        s.target_deg,
        se_t,
    )
    .ok();
    let at = |x: f64| regression.predict(&[x]);
    let fitted: Vec<f64> = (0..s.levels).map(|k| at(s.value(k)).0).collect();
    let fitted_range_deg = [
        fitted.iter().copied().fold(f64::INFINITY, f64::min),
        fitted.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ];
    let (solution, interval) = match solved {
        Some((sol, i)) => (sol.get(&s.factor).copied(), Some(i)),
        None => (None, None),
    };
    let slope_at = |x: f64| {
        let h = 1e-6 * (s.high - s.low);
        (at(x + h).0 - at(x - h).0) / (2.0 * h)
    };
    let slope_deg_per_unit = match solution {
        Some(x) => slope_at(x),
        None => (at(s.high).0 - at(s.low).0) / (s.high - s.low),
    };
    let closed = interval
        .as_ref()
        .filter(|i| i.low.is_finite() && i.high.is_finite());
    let half_width = match (solution, closed) {
        (Some(x), Some(i)) => Some((x - i.low).max(i.high - x)),
        _ => None,
    };
    let target_share = solution.map(|x| {
        let se = at(x).1;
        let t2 = se_t * se_t;
        if t2 + se * se > 0.0 {
            t2 / (t2 + se * se)
        } else {
            0.0
        }
    });
    let summary = RoundFit {
        lifts: obs.len(),
        terms: if curved { "quadratic" } else { "linear" }.to_string(),
        solution,
        low: closed.map(|i| i.low),
        high: closed.map(|i| i.high),
        half_width,
        target_share,
        slope_deg_per_unit,
        sigma_deg: regression.sigma,
        df_resid: regression.df_resid,
        pure_error_sd_deg: lof.as_ref().map(|l| l.sd_pure_error),
        lack_of_fit_p: lof.as_ref().map(|l| l.p),
        fitted_range_deg,
    };
    Ok(Fitted {
        summary,
        regression,
        interval,
        data,
    })
}

/// Counts of lifts a level already has, from the observed values.
fn level_counts(s: &Settings, obs: &[Observation]) -> Vec<usize> {
    let mut n = vec![0; s.levels];
    for o in obs {
        if let Some(k) = s.level_of(o.x) {
            n[k] += 1;
        }
    }
    n
}

/// The next step after `obs` (every lift of the earlier rounds), with the fit it rests on (none before the
/// first round).
pub fn decide(s: &Settings, obs: &[Observation]) -> Result<(Option<Fitted>, Decision), DoeError> {
    s.check()?;
    if obs.is_empty() {
        let lifts = s
            .initial_levels()
            .into_iter()
            .enumerate()
            .map(|(i, level)| PlannedLift {
                level,
                x: s.value(level),
                // Every level of the first round on one fill, unless a level repeats.
                replicate: 1 + s.initial_levels()[..i]
                    .iter()
                    .filter(|l| **l == level)
                    .count(),
            })
            .collect();
        return Ok((None, Decision::Run(lifts)));
    }
    let f = fit(s, obs)?;
    let r = &f.summary;
    let may_stop = r.df_resid >= MIN_DF_TO_STOP;
    if may_stop {
        if let Some(h) = r.half_width.filter(|h| *h <= s.tolerance) {
            return Ok((
                Some(f),
                Decision::Stop(StopReason::Tolerance { half_width: h }),
            ));
        }
        if let Some(reason) = out_of_range(s, &f)? {
            return Ok((Some(f), Decision::Stop(reason)));
        }
        if let (Some(share), Some(_)) = (r.target_share, r.half_width)
            && share >= TARGET_SHARE_STOP
        {
            let reason = target_scatter(s, &f, share)?;
            return Ok((Some(f), Decision::Stop(reason)));
        }
    }
    if obs.len() >= s.max_lifts {
        return Ok((
            Some(f),
            Decision::Stop(StopReason::Budget { lifts: obs.len() }),
        ));
    }
    let k = s.batch.min(s.max_lifts - obs.len());
    let lifts = next_batch(s, &f, &level_counts(s, obs), k)?;
    Ok((Some(f), Decision::Run(lifts)))
}

/// The out-of-range stop: the target outside the fitted angle's 95 % band over the lattice, widened by
/// the target's standard error.
fn out_of_range(s: &Settings, f: &Fitted) -> Result<Option<StopReason>, DoeError> {
    let se_t = s.target().standard_error_deg()?;
    let t = f.regression.t_critical(0.95);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..s.levels {
        let (m, se) = f.regression.predict(&[s.value(k)]);
        let w = t * (se * se + se_t * se_t).sqrt();
        lo = lo.min(m - w);
        hi = hi.max(m + w);
    }
    Ok(
        (s.target_deg < lo || s.target_deg > hi).then_some(StopReason::OutOfRange {
            reach_low_deg: lo,
            reach_high_deg: hi,
        }),
    )
}

/// The target-scatter stop with the real tests that would reach the tolerance: the least n with
/// t · √(se_ŷ(x̂)² + sd²/n) / |dθ/dx| ≤ tolerance, and the same with se_ŷ = 0.
fn target_scatter(s: &Settings, f: &Fitted, share: f64) -> Result<StopReason, DoeError> {
    let t = f.regression.t_critical(0.95);
    let x = f.summary.solution.unwrap_or(s.low);
    let se = f.regression.predict(&[x]).1;
    let allowed = (s.tolerance * f.summary.slope_deg_per_unit.abs() / t).powi(2);
    let sd2 = s.target_sd_deg * s.target_sd_deg;
    let tests = |room: f64| (sd2 / room).ceil().max(1.0) as usize;
    Ok(StopReason::TargetScatter {
        share,
        real_tests_needed: (allowed > se * se).then(|| tests(allowed - se * se)),
        real_tests_needed_exact_simulation: tests(allowed),
    })
}

/// The planning scan: the fitted angles on a grid over [low − span, high + span], held while candidate
/// lifts change only the coefficients' covariance.
struct Scan {
    x: Vec<f64>,
    rows: Vec<DVector<f64>>,
    fitted: Vec<f64>,
    sigma2: f64,
    t: f64,
    se_t2: f64,
    target: f64,
    root: Option<f64>,
}

impl Scan {
    fn new(s: &Settings, f: &Fitted) -> Result<Self, DoeError> {
        let span = s.high - s.low;
        let x: Vec<f64> = (0..=PLAN_GRID)
            .map(|i| s.low - span + 3.0 * span * i as f64 / PLAN_GRID as f64)
            .collect();
        let rows: Vec<DVector<f64>> = x.iter().map(|v| f.regression.regressor(&[*v])).collect();
        let fitted = x.iter().map(|v| f.regression.predict(&[*v]).0).collect();
        let se_t = s.target().standard_error_deg()?;
        Ok(Self {
            x,
            rows,
            fitted,
            sigma2: f.regression.sigma * f.regression.sigma,
            t: f.regression.t_critical(0.95),
            se_t2: se_t * se_t,
            target: s.target_deg,
            root: f.summary.solution,
        })
    }

    /// The predicted Fieller interval with unscaled covariance `c`: the grid run around the root where
    /// the target is inside the band, as (low, high); None when it reaches the scan's edge.
    fn interval(&self, c: &DMatrix<f64>) -> Option<(f64, f64)> {
        let root = self.root?;
        let inside = |i: usize| {
            let r = &self.rows[i];
            let var = (r.transpose() * c * r)[(0, 0)].max(0.0) * self.sigma2;
            (self.fitted[i] - self.target).abs() <= self.t * (var + self.se_t2).sqrt()
        };
        let i0 = self.x.iter().position(|g| *g >= root)?;
        let (mut a, mut b) = (i0, i0);
        while a > 0 && inside(a - 1) {
            a -= 1;
        }
        while b + 1 < self.x.len() && inside(b + 1) {
            b += 1;
        }
        (a > 0 && b + 1 < self.x.len()).then(|| (self.x[a], self.x[b]))
    }

    /// How wide the interval would be with covariance `c` (the set's measure on the grid when it is open).
    fn width(&self, c: &DMatrix<f64>) -> f64 {
        match self.interval(c) {
            Some((a, b)) => b - a,
            None => {
                let open: usize = (0..self.x.len())
                    .filter(|&i| {
                        let r = &self.rows[i];
                        let var = (r.transpose() * c * r)[(0, 0)].max(0.0) * self.sigma2;
                        (self.fitted[i] - self.target).abs() <= self.t * (var + self.se_t2).sqrt()
                    })
                    .count();
                // An open interval is always worse than a closed one.
                (self.x[self.x.len() - 1] - self.x[0]) * (1.0 + open as f64 / self.x.len() as f64)
            }
        }
    }
}

/// (C⁻¹ + r rᵀ)⁻¹ by Sherman–Morrison.
fn with_lift(c: &DMatrix<f64>, r: &DVector<f64>) -> DMatrix<f64> {
    let cr = c * r;
    let denom = 1.0 + r.dot(&cr);
    c - (&cr * cr.transpose()) / denom
}

/// `k` lifts placed greedily where each shrinks the predicted interval most (ties: the lower level).
fn next_batch(
    s: &Settings,
    f: &Fitted,
    counts: &[usize],
    k: usize,
) -> Result<Vec<PlannedLift>, DoeError> {
    let scan = Scan::new(s, f)?;
    let mut c = f.regression.cov_unscaled().clone();
    let mut counts = counts.to_vec();
    let rows: Vec<DVector<f64>> = (0..s.levels)
        .map(|l| f.regression.regressor(&[s.value(l)]))
        .collect();
    // Unsolved: the variance of the angle's change over the range, which lifts at the ends shrink.
    let contrast = &rows[s.levels - 1] - &rows[0];
    let score = |c: &DMatrix<f64>| match scan.root {
        Some(_) => scan.width(c),
        None => contrast.dot(&(c * &contrast)),
    };
    let mut out = Vec::with_capacity(k);
    for _ in 0..k {
        let (best, best_c) = (0..s.levels)
            .map(|l| (l, with_lift(&c, &rows[l])))
            .map(|(l, m)| (l, score(&m), m))
            .fold(
                None::<(usize, f64, DMatrix<f64>)>,
                |acc, (l, v, m)| match acc {
                    Some((_, bv, _)) if bv <= v => acc,
                    _ => Some((l, v, m)),
                },
            )
            .map(|(l, _, m)| (l, m))
            .ok_or_else(|| DoeError::BadInput("no lattice levels to place a lift on".into()))?;
        counts[best] += 1;
        out.push(PlannedLift {
            level: best,
            x: s.value(best),
            replicate: counts[best],
        });
        c = best_c;
    }
    Ok(out)
}

/// Total lifts that would reach the tolerance if more were run in the proportions so far (the fit's σ̂
/// and angles held): the least multiple m of the design whose predicted interval's larger half is within
/// the tolerance, times the lifts so far. None when even 1000 times the lifts would not (the target's
/// own scatter is too large) or the target is not reached.
pub fn lifts_for_tolerance(s: &Settings, f: &Fitted) -> Result<Option<usize>, DoeError> {
    let scan = Scan::new(s, f)?;
    let Some(root) = scan.root else {
        return Ok(None);
    };
    let c = f.regression.cov_unscaled();
    let ok = |m: f64| {
        scan.interval(&(c / m))
            .is_some_and(|(a, b)| (root - a).max(b - root) <= s.tolerance)
    };
    if !ok(1000.0) {
        return Ok(None);
    }
    let (mut lo, mut hi) = (1.0f64, 1000.0f64);
    if ok(lo) {
        return Ok(Some(f.summary.lifts));
    }
    while hi / lo > 1.001 {
        let mid = (lo * hi).sqrt();
        if ok(mid) { hi = mid } else { lo = mid }
    }
    Ok(Some((hi * f.summary.lifts as f64).ceil() as usize))
}
