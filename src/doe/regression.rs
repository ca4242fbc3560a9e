//! Ordinary least squares with an intercept, standard errors, t and F tests.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

use super::DoeError;

/// Which terms besides the intercept and the main effects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TermSet {
    /// Main effects only (the paper's Eq. 12).
    #[default]
    Linear,
    /// Main effects and pairwise products.
    Interaction,
    /// Main effects and squares.
    Quadratic,
    /// Main effects, pairwise products and squares.
    Full,
}

impl TermSet {
    /// Parses "linear", "interaction", "quadratic" or "full".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "linear" => Some(Self::Linear),
            "interaction" => Some(Self::Interaction),
            "quadratic" => Some(Self::Quadratic),
            "full" => Some(Self::Full),
            _ => None,
        }
    }
}

/// One model term.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Term {
    /// "intercept", a factor name, "A*B" or "A^2".
    pub name: String,
    /// Coefficient.
    pub coef: f64,
    /// Standard error.
    pub std_err: f64,
    /// t statistic.
    pub t: f64,
    /// Two-sided p value.
    pub p: f64,
}

/// A fitted regression.
#[derive(Clone, Debug, Serialize)]
pub struct Regression {
    /// Terms in model order.
    pub terms: Vec<Term>,
    /// R² (with blocks, of the whole model, blocks included).
    pub r2: f64,
    /// Adjusted R².
    pub adj_r2: f64,
    /// F statistic of the factor terms (against the intercept, or against the blocks alone).
    pub f: f64,
    /// p value of F.
    pub f_p: f64,
    /// Residual degrees of freedom.
    pub df_resid: usize,
    /// Residual standard deviation σ̂.
    pub sigma: f64,
    #[serde(skip)]
    factors: Vec<String>,
    #[serde(skip)]
    set: TermSet,
    #[serde(skip)]
    cov_unscaled: DMatrix<f64>,
    /// Block terms at the end of `terms` (0 without blocks).
    #[serde(skip)]
    block_terms: usize,
}

/// The regressor row for factor values `x` (intercept first).
fn row(x: &[f64], set: TermSet) -> Vec<f64> {
    let mut r = vec![1.0];
    r.extend_from_slice(x);
    if matches!(set, TermSet::Interaction | TermSet::Full) {
        for a in 0..x.len() {
            for b in a + 1..x.len() {
                r.push(x[a] * x[b]);
            }
        }
    }
    if matches!(set, TermSet::Quadratic | TermSet::Full) {
        r.extend(x.iter().map(|v| v * v));
    }
    r
}

fn names(factors: &[String], set: TermSet) -> Vec<String> {
    let mut n = vec!["intercept".to_string()];
    n.extend(factors.iter().cloned());
    if matches!(set, TermSet::Interaction | TermSet::Full) {
        for a in 0..factors.len() {
            for b in a + 1..factors.len() {
                n.push(format!("{}*{}", factors[a], factors[b]));
            }
        }
    }
    if matches!(set, TermSet::Quadratic | TermSet::Full) {
        n.extend(factors.iter().map(|f| format!("{f}^2")));
    }
    n
}

impl Regression {
    /// Fits `y` on the factor columns `x[factor][run]`.
    pub fn fit(
        factors: &[String],
        x: &[Vec<f64>],
        y: &[f64],
        set: TermSet,
    ) -> Result<Self, DoeError> {
        Self::fit_blocked(factors, x, y, set, None)
    }

    /// As [`Regression::fit`], with a block per run (for example its replicate, whose fill all points
    /// share under common seeds): one term per block but the last, in effect coding (+1 in its block, −1
    /// in the last block, 0 elsewhere), so the intercept and [`Regression::predict`] are averages over
    /// the blocks and the factors' coefficients compare runs within a block.
    pub fn fit_blocked(
        factors: &[String],
        x: &[Vec<f64>],
        y: &[f64],
        set: TermSet,
        blocks: Option<&[usize]>,
    ) -> Result<Self, DoeError> {
        let n = y.len();
        let mut levels: Vec<usize> = blocks.map(<[usize]>::to_vec).unwrap_or_default();
        levels.sort_unstable();
        levels.dedup();
        let block_terms = levels.len().saturating_sub(1);
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let mut r = row(&x.iter().map(|col| col[i]).collect::<Vec<_>>(), set);
                if let Some(b) = blocks {
                    let last = levels.len() - 1;
                    let k = levels.iter().position(|l| *l == b[i]).unwrap_or(last);
                    r.extend((0..block_terms).map(|j| {
                        if k == j {
                            1.0
                        } else if k == last {
                            -1.0
                        } else {
                            0.0
                        }
                    }));
                }
                r
            })
            .collect();
        let p = rows.first().map_or(1, Vec::len);
        if n <= p {
            return Err(DoeError::BadInput(format!(
                "{n} runs cannot fit {p} coefficients (need more runs than terms)"
            )));
        }
        let xm = DMatrix::from_fn(n, p, |i, j| rows[i][j]);
        let yv = DVector::from_column_slice(y);
        let xtx = xm.transpose() * &xm;
        let cov_unscaled = xtx.try_inverse().ok_or_else(|| {
            DoeError::BadInput(
                "the design does not identify every term (singular XᵀX); choose fewer terms".into(),
            )
        })?;
        let beta = &cov_unscaled * xm.transpose() * &yv;
        let fitted = &xm * &beta;
        let mean = yv.mean();
        let rss: f64 = (&yv - &fitted).iter().map(|r| r * r).sum();
        let tss: f64 = yv.iter().map(|v| (v - mean) * (v - mean)).sum();
        let df_resid = n - p;
        let sigma2 = rss / df_resid as f64;
        let t_dist = StudentsT::new(0.0, 1.0, df_resid as f64)
            .map_err(|e| DoeError::BadInput(e.to_string()))?;
        let mut term_names = names(factors, set);
        term_names.extend(
            levels
                .iter()
                .take(block_terms)
                .map(|l| format!("block {l}")),
        );
        let terms = term_names
            .into_iter()
            .enumerate()
            .map(|(j, name)| {
                let coef = beta[j];
                let std_err = (sigma2 * cov_unscaled[(j, j)]).sqrt();
                let t = coef / std_err;
                let p = if t.is_finite() {
                    2.0 * (1.0 - t_dist.cdf(t.abs()))
                } else {
                    0.0
                };
                Term {
                    name,
                    coef,
                    std_err,
                    t,
                    p,
                }
            })
            .collect();
        let r2 = if tss > 0.0 { 1.0 - rss / tss } else { 1.0 };
        let adj_r2 = 1.0 - (1.0 - r2) * (n as f64 - 1.0) / df_resid as f64;
        let df_model = (p - 1 - block_terms) as f64;
        // With blocks, F tests the factor terms against the model of the blocks alone, whose residual is
        // the scatter of each run about its block's mean.
        let rss_reduced = match blocks {
            Some(b) if block_terms > 0 => levels
                .iter()
                .map(|l| {
                    let ys: Vec<f64> = (0..n).filter(|&i| b[i] == *l).map(|i| y[i]).collect();
                    let m = ys.iter().sum::<f64>() / ys.len() as f64;
                    ys.iter().map(|v| (v - m) * (v - m)).sum::<f64>()
                })
                .sum(),
            _ => tss,
        };
        let f = ((rss_reduced - rss) / df_model) / sigma2;
        let f_p = if df_model > 0.0 && f.is_finite() {
            let fd = FisherSnedecor::new(df_model, df_resid as f64)
                .map_err(|e| DoeError::BadInput(e.to_string()))?;
            1.0 - fd.cdf(f)
        } else {
            f64::NAN
        };
        Ok(Self {
            terms,
            r2,
            adj_r2,
            f,
            f_p,
            df_resid,
            sigma: sigma2.sqrt(),
            factors: factors.to_vec(),
            set,
            cov_unscaled,
            block_terms,
        })
    }

    /// Fitted mean and its standard error at factor values `x` (in factor order).
    pub fn predict(&self, x: &[f64]) -> (f64, f64) {
        let mut r = row(x, self.set);
        r.extend(std::iter::repeat_n(0.0, self.block_terms));
        let r = DVector::from_vec(r);
        let beta = DVector::from_iterator(self.terms.len(), self.terms.iter().map(|t| t.coef));
        let mean = r.dot(&beta);
        let var = (r.transpose() * &self.cov_unscaled * &r)[(0, 0)] * self.sigma * self.sigma;
        (mean, var.max(0.0).sqrt())
    }

    /// The regressor row of factor values `x` (intercept, factors, products, squares; no block terms).
    pub fn regressor(&self, x: &[f64]) -> DVector<f64> {
        let mut r = row(x, self.set);
        r.extend(std::iter::repeat_n(0.0, self.block_terms));
        DVector::from_vec(r)
    }

    /// (XᵀX)⁻¹ of the fit: the coefficients' covariance divided by σ̂².
    pub fn cov_unscaled(&self) -> &DMatrix<f64> {
        &self.cov_unscaled
    }

    /// The terms this regression was fitted with.
    pub fn term_set(&self) -> TermSet {
        self.set
    }

    /// Factor names in model order.
    pub fn factors(&self) -> &[String] {
        &self.factors
    }

    /// Two-sided critical t value for `confidence` on the residual degrees of freedom.
    pub fn t_critical(&self, confidence: f64) -> f64 {
        StudentsT::new(0.0, 1.0, self.df_resid as f64)
            .map(|t| t.inverse_cdf(0.5 + 0.5 * confidence))
            .unwrap_or(f64::NAN)
    }
}
