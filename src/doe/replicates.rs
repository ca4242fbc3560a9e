//! What replicates add to an analysis: the mean and scatter of every design point, the pure error and the
//! lack-of-fit test of a fitted model.
//!
//! Runs belong to the same point when all their factor values are equal. The pure error is the scatter of
//! replicates about their point's mean, whatever the model; the lack of fit is what the model leaves
//! unexplained beyond it (Kutner, Nachtsheim, Neter & Li, *Applied Linear Statistical Models*, 5th ed.,
//! §3.7): F = (SS_LOF / (m − p)) / (SS_PE / (n − m)) with n runs, m points and p coefficients.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use super::analysis::Dataset;
use super::regression::Regression;

/// One design point and its replicates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointSummary {
    /// Factor values, in the dataset's factor order.
    pub values: Vec<f64>,
    /// Replicates.
    pub n: usize,
    /// Mean response.
    pub mean: f64,
    /// Sample standard deviation of the replicates (NaN for one run).
    pub sd: f64,
    /// Standard error of the mean, sd / √n (NaN for one run).
    pub se: f64,
    /// The responses, in run order.
    pub responses: Vec<f64>,
}

/// The points of a dataset in order of first appearance.
pub fn point_summaries(data: &Dataset) -> Vec<PointSummary> {
    let mut groups: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    for (i, y) in data.response.iter().enumerate() {
        let values: Vec<f64> = data.columns.iter().map(|c| c[i]).collect();
        match groups.iter_mut().find(|(v, _)| *v == values) {
            Some((_, ys)) => ys.push(*y),
            None => groups.push((values, vec![*y])),
        }
    }
    groups
        .into_iter()
        .map(|(values, responses)| {
            let n = responses.len();
            let mean = responses.iter().sum::<f64>() / n as f64;
            let sd = if n > 1 {
                (responses.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            PointSummary {
                values,
                n,
                mean,
                sd,
                se: sd / (n as f64).sqrt(),
                responses,
            }
        })
        .collect()
}

/// The dataset of point means (one row per point), for a range analysis on means.
pub fn point_means(data: &Dataset) -> Dataset {
    let points = point_summaries(data);
    Dataset {
        factors: data.factors.clone(),
        columns: (0..data.factors.len())
            .map(|f| points.iter().map(|p| p.values[f]).collect())
            .collect(),
        response: points.iter().map(|p| p.mean).collect(),
        ..Default::default()
    }
}

/// Pure error and lack of fit of a regression.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LackOfFit {
    /// Pure-error sum of squares (replicates about their point's mean).
    pub ss_pure_error: f64,
    /// Its degrees of freedom, n − m.
    pub df_pure_error: usize,
    /// Pure-error standard deviation √(SS_PE / df_PE): the noise of one run.
    pub sd_pure_error: f64,
    /// Lack-of-fit sum of squares, SS_resid − SS_PE.
    pub ss_lack_of_fit: f64,
    /// Its degrees of freedom, m − p.
    pub df_lack_of_fit: usize,
    /// F = MS_LOF / MS_PE.
    pub f: f64,
    /// P(F' > F) for F' ~ F(df_LOF, df_PE).
    pub p: f64,
}

/// The lack-of-fit test of `reg` fitted to `data`; `None` without replicates (df_PE = 0) or when the
/// model has as many coefficients as there are points (df_LOF = 0).
pub fn lack_of_fit(reg: &Regression, data: &Dataset) -> Option<LackOfFit> {
    let points = point_summaries(data);
    let n = data.response.len();
    let m = points.len();
    let p = reg.terms.len();
    if n <= m || m <= p {
        return None;
    }
    let ss_pe: f64 = points
        .iter()
        .flat_map(|pt| pt.responses.iter().map(move |y| (y - pt.mean).powi(2)))
        .sum();
    let ss_resid: f64 = (0..n)
        .map(|i| {
            let x: Vec<f64> = data.columns.iter().map(|c| c[i]).collect();
            (data.response[i] - reg.predict(&x).0).powi(2)
        })
        .sum();
    let (df_pe, df_lof) = (n - m, m - p);
    let ss_lof = (ss_resid - ss_pe).max(0.0);
    let f = (ss_lof / df_lof as f64) / (ss_pe / df_pe as f64);
    let p_value = FisherSnedecor::new(df_lof as f64, df_pe as f64)
        .map(|d| 1.0 - d.cdf(f))
        .unwrap_or(f64::NAN);
    Some(LackOfFit {
        ss_pure_error: ss_pe,
        df_pure_error: df_pe,
        sd_pure_error: (ss_pe / df_pe as f64).sqrt(),
        ss_lack_of_fit: ss_lof,
        df_lack_of_fit: df_lof,
        f,
        p: p_value,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::doe::regression::TermSet;

    /// Kutner et al. (5th ed.), Table 3.4, the bank example: minimum deposit (x) and new accounts (y) at
    /// eleven branches, six distinct deposits. The book gives SSPE = 1148.0 (5 df), SSLF = 13593.57
    /// (4 df) and F* = 14.80.
    #[test]
    fn lack_of_fit_matches_the_textbook() {
        let x = [
            125., 100., 200., 75., 150., 175., 75., 175., 125., 200., 100.,
        ];
        let y = [
            160., 112., 124., 28., 152., 156., 42., 124., 150., 104., 136.,
        ];
        let data = Dataset {
            factors: vec!["x".into()],
            columns: vec![x.to_vec()],
            response: y.to_vec(),
            ..Default::default()
        };
        let reg = Regression::fit(
            &data.factors,
            &data.columns,
            &data.response,
            TermSet::Linear,
        )
        .expect("fit");
        let lof = lack_of_fit(&reg, &data).expect("replicated design");
        assert!((lof.ss_pure_error - 1148.0).abs() < 1e-9);
        assert_eq!((lof.df_pure_error, lof.df_lack_of_fit), (5, 4));
        assert!((lof.ss_lack_of_fit - 13593.57).abs() < 0.01);
        assert!((lof.f - 14.80).abs() < 0.005, "F = {}", lof.f);
        // F(4, 5) at 14.80: the book calls the linear model inadequate at alpha = 0.01 (F(0.99; 4, 5) = 11.4).
        assert!(lof.p < 0.01 && lof.p > 0.001, "p = {}", lof.p);
        let points = point_summaries(&data);
        assert_eq!(points.len(), 6);
        let at_75 = points.iter().find(|p| p.values == [75.0]).expect("x = 75");
        assert_eq!((at_75.n, at_75.mean), (2, 35.0));
        assert!((at_75.sd - 98.0f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn no_test_without_replicates() {
        let data = Dataset {
            factors: vec!["x".into()],
            columns: vec![vec![1.0, 2.0, 3.0, 4.0]],
            response: vec![1.0, 2.5, 2.9, 4.2],
            ..Default::default()
        };
        let reg = Regression::fit(
            &data.factors,
            &data.columns,
            &data.response,
            TermSet::Linear,
        )
        .expect("fit");
        assert!(lack_of_fit(&reg, &data).is_none());
        assert_eq!(point_means(&data), data);
    }
}
