//! `repose verify`: runs the physics verification suite.

use clap::Args;

use super::print_json;
use repose::experiment::verify;

/// Flags of `repose verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Run only the groups whose names contain one of these (repeatable), e.g. `--only chung-ooi-4`.
    #[arg(long)]
    only: Vec<String>,
    /// List the groups and exit.
    #[arg(long)]
    list: bool,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand; exit code 1 when a check fails.
pub fn run(a: VerifyArgs) -> anyhow::Result<i32> {
    if a.list {
        for g in verify::groups() {
            println!("{:<14} {}", g.name, g.description);
        }
        return Ok(0);
    }
    let report = verify::run(&a.only);
    if a.json {
        print_json(&report)?;
    } else {
        for c in &report.checks {
            let tol = match c.tolerance_kind {
                verify::ToleranceKind::Relative => format!("±{:.2e} rel", c.tolerance),
                verify::ToleranceKind::Absolute => format!("±{:.2e}", c.tolerance),
            };
            println!(
                "{} {:<72} expected {:>13.6e} measured {:>13.6e} {} ({})",
                if c.pass { "PASS" } else { "FAIL" },
                c.name,
                c.expected,
                c.measured,
                c.unit,
                tol
            );
        }
        println!("{} passed, {} failed", report.passed, report.failed);
    }
    Ok(if report.failed == 0 { 0 } else { 1 })
}
