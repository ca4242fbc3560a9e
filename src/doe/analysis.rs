//! Range analysis (the paper's Table 3) and the dataset it works on.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::DoeError;
use super::regression::{Regression, TermSet};
use super::replicates::{LackOfFit, PointSummary, lack_of_fit, point_means, point_summaries};

/// The runs of a finished design: which run each is, its factor values and its response. The one
/// table of runs that the analysis, `repose analyze` and the app's Design view read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    /// Factor names.
    pub factors: Vec<String>,
    /// `columns[f][run]`.
    pub columns: Vec<Vec<f64>>,
    /// Response per run.
    pub response: Vec<f64>,
    /// Each run's design point and replicate, where the table says them.
    pub labels: RunLabels,
}

/// Columns that are never factors when factors are not named.
const NOT_FACTORS: &[&str] = &["run", "index", "replicate", "round", "seed"];

impl Dataset {
    /// Reads a CSV with a header; factors are `factors` or every numeric column that is not the response,
    /// not run/index/replicate/round/seed, not a per-flank angle or scatter (`angle_*`, `flank_*`), not the
    /// paper-view angle (`paper_*`) and not an end-of-run record (`final_*`).
    pub fn from_csv(
        path: &Path,
        response: &str,
        factors: Option<&[String]>,
    ) -> Result<Self, DoeError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| DoeError::BadInput(format!("{file}: {e}")))?;
        Self::from_csv_text(&text, &file, response, factors)
    }

    /// As [`Dataset::from_csv`], from the CSV text; `file` names it in errors.
    pub fn from_csv_text(
        text: &str,
        file: &str,
        response: &str,
        factors: Option<&[String]>,
    ) -> Result<Self, DoeError> {
        let bad = |m: String| DoeError::BadInput(format!("{file}: {m}"));
        let (headers, cells) = read_table(text, file)?;
        let col = |name: &str| headers.iter().position(|h| h == name);
        let r = col(response).ok_or_else(|| {
            bad(format!(
                "no response column '{response}' (columns: {})",
                headers.join(", ")
            ))
        })?;
        let numeric = |c: usize| -> Result<Vec<f64>, DoeError> {
            cells
                .iter()
                .enumerate()
                .map(|(k, row)| {
                    row.get(c)
                        .and_then(|v| v.trim().parse::<f64>().ok())
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            bad(format!(
                                "row {}, column '{}': not a number",
                                k + 2,
                                headers[c]
                            ))
                        })
                })
                .collect()
        };
        let names: Vec<String> = match factors {
            Some(f) => f.to_vec(),
            None => headers
                .iter()
                .enumerate()
                .filter(|(c, h)| {
                    *c != r
                        && !NOT_FACTORS.contains(&h.as_str())
                        && !h.starts_with("angle_")
                        && !h.starts_with("flank_")
                        && !h.starts_with("paper_")
                        && !h.starts_with("final_")
                        // A column of words labels the runs; a column with a number anywhere is a
                        // factor, and a cell in it that is not a number is refused below.
                        && cells.iter().any(|row| {
                            row.get(*c)
                                .and_then(|v| v.trim().parse::<f64>().ok())
                                .is_some()
                        })
                })
                .map(|(_, h)| h.clone())
                .collect(),
        };
        if names.is_empty() {
            return Err(bad("no factor columns".into()));
        }
        let columns = names
            .iter()
            .map(|n| {
                col(n)
                    .ok_or_else(|| bad(format!("no factor column '{n}'")))
                    .and_then(numeric)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let response = numeric(r)?;
        if response.len() < 2 {
            return Err(bad("at least two runs are needed".into()));
        }
        for (name, column) in names.iter().zip(&columns) {
            if column.iter().all(|v| *v == column[0]) {
                return Err(bad(format!(
                    "factor '{name}' has one level ({}) in every run, so its effect cannot be estimated: vary it or leave the column out",
                    column[0]
                )));
            }
        }
        Ok(Self {
            factors: names,
            columns,
            response,
            labels: RunLabels::of_table(&headers, &cells, file)?,
        })
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.response.len()
    }

    /// Whether it has no runs.
    pub fn is_empty(&self) -> bool {
        self.response.is_empty()
    }

    /// The values of factor `name`, run by run.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let f = self.factors.iter().position(|n| n == name)?;
        self.columns.get(f).map(Vec::as_slice)
    }

    /// Run `i`'s design point: its `run` label, else its place from 1.
    pub fn point_of(&self, i: usize) -> usize {
        self.labels
            .run
            .as_ref()
            .and_then(|r| r.get(i).copied())
            .unwrap_or(i + 1)
    }

    /// Run `i`'s replicate: its `replicate` label, else 1.
    pub fn replicate_of(&self, i: usize) -> usize {
        (self.labels.replicate.as_ref())
            .and_then(|r| r.get(i).copied())
            .unwrap_or(1)
    }

    /// Whether some point has more than one replicate.
    pub fn replicated(&self) -> bool {
        (self.labels.replicate.as_ref()).is_some_and(|r| r.iter().any(|&k| k > 1))
    }
}

/// The header and the cells, row by row, of CSV text (`file` names it in errors; rows are numbered as
/// a spreadsheet shows them, the header being row 1).
fn read_table(text: &str, file: &str) -> Result<(Vec<String>, Vec<Vec<String>>), DoeError> {
    let bad = |m: String| DoeError::BadInput(format!("{file}: {m}"));
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cells: Vec<Vec<String>> = Vec::new();
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}: {e}", k + 2)))?;
        cells.push(rec.iter().map(str::to_string).collect());
    }
    Ok((headers, cells))
}

/// The `run` and `replicate` columns of a runs table, where it has them (a campaign's runs.csv has
/// both; the paper's Table 3 only `run`), row for row with a [`Dataset`]'s runs (read with them by [`Dataset::from_csv_text`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunLabels {
    /// The design point of each row.
    pub run: Option<Vec<usize>>,
    /// The replicate of each row.
    pub replicate: Option<Vec<usize>>,
}

impl RunLabels {
    /// The two columns of a table already read (`file` names it in errors); a cell that is not a
    /// whole number is refused with its row and column, so no row is ever taken for another's
    /// replicate.
    fn of_table(headers: &[String], cells: &[Vec<String>], file: &str) -> Result<Self, DoeError> {
        let bad = |m: String| DoeError::BadInput(format!("{file}: {m}"));
        let col = |name: &str| headers.iter().position(|h| h == name);
        let (run_col, rep_col) = (col("run"), col("replicate"));
        let (mut run, mut replicate) = (Vec::new(), Vec::new());
        for (k, rec) in cells.iter().enumerate() {
            let whole = |c: usize| {
                rec.get(c)
                    .and_then(|v| v.trim().parse::<usize>().ok())
                    .ok_or_else(|| {
                        bad(format!(
                            "row {}, column '{}': not a whole number",
                            k + 2,
                            headers[c]
                        ))
                    })
            };
            if let Some(c) = run_col {
                run.push(whole(c)?);
            }
            if let Some(c) = rep_col {
                replicate.push(whole(c)?);
            }
        }
        Ok(Self {
            run: run_col.map(|_| run),
            replicate: rep_col.map(|_| replicate),
        })
    }
}

/// Range analysis of one factor.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct RangeFactor {
    /// Distinct levels, ascending.
    pub levels: Vec<f64>,
    /// Sum of the percent errors at each level.
    pub K: Vec<f64>,
    /// Mean percent error at each level.
    pub k: Vec<f64>,
    /// max k − min k.
    pub R: f64,
    /// 1-based index of the level with the smallest mean error.
    pub optimal_level: usize,
    /// That level's value.
    pub optimal_value: f64,
}

/// Percent error of each run against the target: |θ − θ*| / θ* · 100.
pub fn percent_errors(response: &[f64], target: f64) -> Vec<f64> {
    response
        .iter()
        .map(|v| (v - target).abs() / target * 100.0)
        .collect()
}

/// Range analysis of every factor on the percent error against `target`.
pub fn range_analysis(data: &Dataset, target: f64) -> BTreeMap<String, RangeFactor> {
    let errors = percent_errors(&data.response, target);
    data.factors
        .iter()
        .zip(&data.columns)
        .map(|(name, col)| {
            let mut levels: Vec<f64> = col.clone();
            levels.sort_by(f64::total_cmp);
            levels.dedup();
            let sums: Vec<(f64, usize)> = levels
                .iter()
                .map(|l| {
                    col.iter()
                        .zip(&errors)
                        .filter(|(v, _)| *v == l)
                        .fold((0.0, 0), |a, (_, e)| (a.0 + e, a.1 + 1))
                })
                .collect();
            let big_k: Vec<f64> = sums.iter().map(|s| s.0).collect();
            let small_k: Vec<f64> = sums.iter().map(|s| s.0 / s.1 as f64).collect();
            let (lo, hi) = small_k
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                    (a.0.min(*v), a.1.max(*v))
                });
            let best = small_k
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map_or(0, |(i, _)| i);
            (
                name.clone(),
                RangeFactor {
                    optimal_value: levels[best],
                    levels,
                    K: big_k,
                    k: small_k,
                    R: hi - lo,
                    optimal_level: best + 1,
                },
            )
        })
        .collect()
}

/// The whole `analyze` document.
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    /// Target angle, degrees.
    pub target_deg: f64,
    /// Runs analysed.
    pub runs: usize,
    /// Percent error of each run.
    pub errors_percent: Vec<f64>,
    /// Every design point: its replicates' mean and scatter.
    pub points: Vec<PointSummary>,
    /// Range analysis per factor, on the points' mean angles.
    pub range_analysis: BTreeMap<String, RangeFactor>,
    /// The regression, on every run.
    pub regression: Regression,
    /// Pure error and lack of fit, when points have replicates.
    pub lack_of_fit: Option<LackOfFit>,
    /// The inverse solve, when asked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solution: Option<BTreeMap<String, f64>>,
    /// Its interval, when asked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solution_interval: Option<super::solve::Interval>,
}

/// Range analysis and regression of `data` against `target`.
pub fn analyze(data: &Dataset, target: f64, terms: TermSet) -> Result<Analysis, DoeError> {
    analyze_blocked(data, None, target, terms)
}

/// As [`analyze`], with the regression blocked by `blocks` (one per run, e.g. its replicate); the lack of
/// fit is then not tested (its pure error would hold the block effects).
pub fn analyze_blocked(
    data: &Dataset,
    blocks: Option<&[usize]>,
    target: f64,
    terms: TermSet,
) -> Result<Analysis, DoeError> {
    if !(target.is_finite() && target > 0.0 && target < 90.0) {
        return Err(DoeError::TargetOutOfRange(target));
    }
    if blocks.is_some_and(|b| b.len() != data.response.len()) {
        return Err(DoeError::BadInput("one block per run is needed".into()));
    }
    let regression =
        Regression::fit_blocked(&data.factors, &data.columns, &data.response, terms, blocks)?;
    Ok(Analysis {
        target_deg: target,
        runs: data.response.len(),
        errors_percent: percent_errors(&data.response, target),
        points: point_summaries(data),
        range_analysis: range_analysis(&point_means(data), target),
        lack_of_fit: if blocks.is_some() {
            None
        } else {
            lack_of_fit(&regression, data)
        },
        regression,
        solution: None,
        solution_interval: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_labels_are_whole_numbers_row_for_row_or_refused_by_cell() {
        let labels = |text: &str| {
            Dataset::from_csv_text(text, "runs.csv", "angle_deg", None).map(|d| d.labels)
        };
        let text = "run,replicate,A,angle_deg\n1,1,0.01,30\n1,2,0.01,31\n2,1,0.05,33\n";
        let read = labels(text).unwrap();
        assert_eq!(read.run, Some(vec![1, 1, 2]));
        assert_eq!(read.replicate, Some(vec![1, 2, 1]));
        // Table 3 has no replicate column: none, rather than a column of guesses.
        let table3 = labels("run,A,angle_deg\n1,0.01,30\n2,0.05,33\n").unwrap();
        assert_eq!((table3.run, table3.replicate), (Some(vec![1, 2]), None));
        // A bad cell used to be skipped, which moved every later row onto the wrong replicate.
        let bad = "run,replicate,A,angle_deg\n1,1,0.01,30\n1,x,0.01,31\n2,1,0.05,33\n";
        let e = labels(bad).unwrap_err().to_string();
        assert!(
            e.contains("row 3") && e.contains("'replicate'") && e.contains("whole number"),
            "{e}"
        );
    }
}
