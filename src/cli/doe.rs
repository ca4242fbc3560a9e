//! `repose doe`: runs every run of a design (and replicates), then analyses it.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::analyze::{analysis, print_analysis};
use super::{BadInput, print_json};
use repose::doe::analysis::Analysis;
use repose::experiment::campaign::{
    Campaign, CampaignError, CampaignEvent, RunRow, Shard, merge_shards, rows_dataset, run_campaign,
};
use repose::fsutil::atomic_write;

/// Flags of `repose doe`.
#[derive(Debug, Args)]
pub struct DoeArgs {
    /// The design file (TOML).
    #[arg(long)]
    design: PathBuf,
    /// Output folder for runs.csv and analysis.json (default: doe-<design name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Lifts run at the same time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Worker threads in all (shared by the jobs; default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Continue a campaign: keep every finished run in runs.csv and run only the rest.
    #[arg(long)]
    resume: bool,
    /// Run only shard K of N (runs whose number is K modulo N) into runs.shard-K-of-N.csv.
    #[arg(long)]
    shard: Option<String>,
    /// Combine the shard files in --out into runs.csv and analyse.
    #[arg(long)]
    merge: bool,
    /// Model and inverse solve.
    #[command(flatten)]
    model: super::analyze::ModelArgs,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct DoeResult {
    runs: Vec<RunRow>,
    #[serde(skip_serializing_if = "Option::is_none")]
    analysis: Option<Analysis>,
}

fn bad(e: CampaignError) -> anyhow::Error {
    match e {
        CampaignError::BadInput(m) => BadInput(m).into(),
        other => other.into(),
    }
}

/// Runs the subcommand.
pub fn run(a: DoeArgs) -> anyhow::Result<i32> {
    if a.jobs == 0 {
        return Err(BadInput("--jobs = 0 is out of range (allowed: >= 1)".into()).into());
    }
    let campaign = Campaign::load(&a.design).map_err(bad)?;
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(bad)?;
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "doe-{}",
            a.design
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        ))
    });
    let threads = super::thread_count(a.threads)?;
    let per_job = (threads / a.jobs).max(1);
    let total = campaign.runs(shard).map_err(bad)?.len();
    let rows = if a.merge {
        merge_shards(&campaign, &out).map_err(bad)?
    } else {
        let done = std::sync::atomic::AtomicUsize::new(0);
        run_campaign(
            &campaign,
            &out,
            a.jobs,
            per_job,
            a.resume,
            shard,
            None,
            &|e| match e {
                CampaignEvent::Started(run) => eprintln!("{run}: started"),
                CampaignEvent::Finished(r) => {
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    eprintln!(
                        "run {} replicate {}: {:.2}° ({n} finished in this call; {total} in the design)",
                        r.index, r.replicate, r.heap.angle_deg
                    );
                }
                CampaignEvent::Failed { run, message } => eprintln!("{run}: FAILED: {message}"),
            },
        )
        .map_err(bad)?
    };
    // A shard analyses nothing: its runs are only part of the design.
    let complete = shard.is_none() && rows.len() == campaign.runs(None).map_err(bad)?.len();
    let result = if complete {
        let names: Vec<String> = campaign
            .design
            .factors
            .iter()
            .map(|f| f.name.clone())
            .collect();
        let data = rows_dataset(&names, &rows);
        let an = analysis(&data, campaign.design.target_angle_deg, &a.model)?;
        atomic_write(&out.join("analysis.json"), &serde_json::to_vec_pretty(&an)?)?;
        Some(an)
    } else {
        None
    };
    if a.json {
        print_json(&DoeResult {
            runs: rows,
            analysis: result,
        })?;
    } else {
        println!(
            "{:>4} {:>4} {} angle_deg",
            "run",
            "rep",
            campaign
                .design
                .factors
                .iter()
                .map(|f| format!("{:>8}", f.name))
                .collect::<String>()
        );
        for r in &rows {
            let f: String = campaign
                .design
                .factors
                .iter()
                .map(|f| format!("{:>8}", r.factors[&f.name]))
                .collect();
            println!(
                "{:>4} {:>4} {f} {:9.2}",
                r.index, r.replicate, r.heap.angle_deg
            );
        }
        match &result {
            Some(an) => print_analysis(an),
            None => println!(
                "({} of {} runs in {}: analysis when the design is complete)",
                rows.len(),
                campaign.runs(None).map_err(bad)?.len(),
                out.display()
            ),
        }
    }
    Ok(0)
}
