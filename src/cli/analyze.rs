//! `repose analyze`: range analysis, regression and the inverse solve of a finished design.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;

use super::{BadInput, print_json};
use repose::doe::DoeError;
use repose::doe::analysis::{Analysis, Dataset};
use repose::doe::calibrate::{Request, SolveFor, Target, calibrate};
use repose::doe::regression::TermSet;

/// Flags of `repose analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The runs (CSV with a header; one column per factor and a response column).
    #[arg(long)]
    runs: PathBuf,
    /// The target (measured) angle, degrees.
    #[arg(long)]
    target: f64,
    /// The response column.
    #[arg(long, default_value = "angle_deg")]
    response: String,
    /// Factor columns, comma separated (default: every numeric column but the response, run, replicate, seed).
    #[arg(long, value_delimiter = ',')]
    factors: Option<Vec<String>>,
    /// Model and inverse solve.
    #[command(flatten)]
    model: ModelArgs,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Regression terms and the inverse solve, shared by `analyze` and `doe`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Model terms: linear, interaction, quadratic or full.
    #[arg(long, default_value = "linear")]
    pub terms: String,
    /// Solve this factor for the target angle …
    #[arg(long)]
    pub solve: Option<String>,
    /// … with these factors fixed, NAME=VALUE (repeatable).
    #[arg(long = "fix", value_name = "NAME=VALUE")]
    pub fix: Vec<String>,
    /// Standard deviation of the real tests behind the target angle, degrees (with --target-n: the
    /// target's own uncertainty enters the solved value's interval; default 0, an exact target).
    #[arg(long, default_value_t = 0.0)]
    pub target_sd: f64,
    /// Number of real tests behind the target angle.
    #[arg(long, default_value_t = 1)]
    pub target_n: usize,
    /// Block the regression by replicate (the runs' `replicate` column): with common seeds, replicate r
    /// of every point shares its fill, and comparing points within a replicate removes the fills' effect.
    #[arg(long)]
    pub block_replicates: bool,
}

impl ModelArgs {
    /// The target these flags describe.
    pub fn target(&self, angle_deg: f64) -> Target {
        Target {
            angle_deg,
            sd_deg: self.target_sd,
            tests: self.target_n,
        }
    }
}

/// Parses NAME=VALUE pairs.
pub fn parse_fixes(fix: &[String]) -> Result<BTreeMap<String, f64>, BadInput> {
    fix.iter()
        .map(|f| {
            let (k, v) = f
                .split_once('=')
                .ok_or_else(|| BadInput(format!("--fix {f}: expected NAME=VALUE")))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| BadInput(format!("--fix {f}: {v} is not a number")))?;
            Ok((k.trim().to_string(), v))
        })
        .collect()
}

/// Analyses `data` and solves when asked ([`calibrate`], the app's call too); `--block-replicates`
/// blocks by the runs' own replicate labels.
pub fn analysis(data: &Dataset, target: f64, model: &ModelArgs) -> anyhow::Result<Analysis> {
    let blocks = if model.block_replicates {
        Some(data.labels.replicate.as_deref().ok_or_else(|| {
            BadInput("--block-replicates needs a 'replicate' column in the runs".into())
        })?)
    } else {
        None
    };
    let terms = TermSet::parse(&model.terms).ok_or_else(|| {
        BadInput(format!(
            "--terms {}: allowed linear, interaction, quadratic, full",
            model.terms
        ))
    })?;
    let solve = match &model.solve {
        Some(factor) => Some(SolveFor {
            factor: factor.clone(),
            fixed: parse_fixes(&model.fix)?,
        }),
        None => None,
    };
    let request = Request {
        target: model.target(target),
        terms,
        blocks,
        solve,
    };
    Ok(calibrate(data, &request).map_err(|e| BadInput(flag_words(&e)))?)
}

/// An analysis error in the words of this command's flags.
pub fn flag_words(e: &DoeError) -> String {
    match e {
        DoeError::TargetOutOfRange(t) => {
            format!("--target = {t} is out of range (allowed: 0 < target < 90 degrees)")
        }
        DoeError::UnknownFactor { factor, factors } => {
            format!("--solve {factor}: no such factor (factors: {factors})")
        }
        DoeError::MissingHeld { factor, missing } => {
            format!("--fix {missing}=VALUE is needed to solve for {factor}")
        }
        DoeError::NotHoldable { name } => {
            format!("--fix {name}: not a factor that can be fixed here")
        }
        DoeError::BadInput(m) => m.clone(),
    }
}

/// Prints an analysis for people.
pub fn print_analysis(a: &Analysis) {
    use repose::doe::p_text;
    println!(
        "range analysis on |angle - {}| / {} (%):",
        a.target_deg, a.target_deg
    );
    for (name, r) in &a.range_analysis {
        let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:8.2}")).collect::<String>();
        println!("  {name}: levels {:?}", r.levels);
        println!("     K {}", fmt(&r.K));
        println!("     k {}", fmt(&r.k));
        println!(
            "     R {:8.2}   optimal level {} ({})",
            r.R, r.optimal_level, r.optimal_value
        );
    }
    if a.points.iter().any(|p| p.n > 1) {
        println!("design points (mean ± SD of the replicates):");
        for p in &a.points {
            println!(
                "  {:?}  {:7.2} ± {:<5.2} (n {})",
                p.values, p.mean, p.sd, p.n
            );
        }
    }
    let g = &a.regression;
    println!(
        "regression on {} runs (R² {:.4}, adjusted {:.4}, F {:.3}, p {}, {} residual df):",
        a.runs,
        g.r2,
        g.adj_r2,
        g.f,
        p_text(g.f_p),
        g.df_resid
    );
    for t in &g.terms {
        println!(
            "  {:<12} {:>12.4} ± {:<10.4} t {:>8.3}  p {}",
            t.name,
            t.coef,
            t.std_err,
            t.t,
            p_text(t.p)
        );
    }
    if let Some(l) = &a.lack_of_fit {
        println!(
            "pure error SD {:.3} ({} df); lack of fit F {:.3} ({}, {} df), p {}",
            l.sd_pure_error,
            l.df_pure_error,
            l.f,
            l.df_lack_of_fit,
            l.df_pure_error,
            p_text(l.p)
        );
    }
    if let (Some(s), Some(i)) = (&a.solution, &a.solution_interval) {
        let held: Vec<String> = s
            .iter()
            .filter(|(k, _)| **k != i.factor)
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        println!(
            "solution {} = {:.4}{}; {}: {:.0} % interval [{:.4}, {:.4}] (Fieller), [{:.4}, {:.4}] (delta method, SE {:.4}); target SE {:.3}°, {} runs",
            i.factor,
            s.get(&i.factor).copied().unwrap_or(f64::NAN),
            if held.is_empty() {
                String::new()
            } else {
                format!(" with {} held", held.join(", "))
            },
            i.factor,
            100.0 * i.confidence,
            i.low,
            i.high,
            i.delta_low,
            i.delta_high,
            i.delta_se,
            i.target_se_deg,
            i.runs
        );
    }
}

/// Runs the subcommand.
pub fn run(a: AnalyzeArgs) -> anyhow::Result<i32> {
    let data = Dataset::from_csv(&a.runs, &a.response, a.factors.as_deref())
        .map_err(|e| BadInput(e.to_string()))?;
    let result = analysis(&data, a.target, &a.model)?;
    if a.json {
        print_json(&result)?;
    } else {
        print_analysis(&result);
    }
    Ok(0)
}
