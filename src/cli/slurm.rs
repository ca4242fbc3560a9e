//! `repose slurm`: a design's campaign as a Slurm job array and a merge job.

use std::path::PathBuf;

use clap::Args;

use super::{BadInput, print_json};
use repose::experiment::campaign::Campaign;
use repose::experiment::interop::slurm::{SlurmError, SlurmOptions, write_jobs};

/// Flags of `repose slurm`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// The design file (TOML).
    #[arg(long)]
    design: PathBuf,
    /// The campaign's output folder: the scripts, the shards' results, `logs/` and the merged runs.csv.
    #[arg(long)]
    out: PathBuf,
    /// Array tasks, one shard of the design each.
    #[arg(long, default_value_t = 4)]
    shards: usize,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of each array task (Slurm's format).
    #[arg(long, default_value = "12:00:00")]
    time: String,
    /// CPUs of each array task.
    #[arg(long, default_value_t = 2)]
    cpus_per_task: usize,
    /// Lifts each task runs at the same time, sharing its CPUs.
    #[arg(long, default_value_t = 1)]
    jobs_per_task: usize,
    /// The `repose` binary the jobs run (default: this one).
    #[arg(long)]
    repose: Option<PathBuf>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(a: SlurmArgs) -> anyhow::Result<i32> {
    // Refuse a bad design here, not on the cluster.
    Campaign::load(&a.design).map_err(|e| BadInput(e.to_string()))?;
    let repose = match a.repose {
        Some(p) => p,
        None => std::env::current_exe()?,
    };
    let options = SlurmOptions {
        shards: a.shards,
        partition: a.partition,
        time: a.time,
        cpus_per_task: a.cpus_per_task,
        jobs_per_task: a.jobs_per_task,
        repose,
    };
    let files = write_jobs(&a.design, &a.out, &options).map_err(|e| match e {
        SlurmError::BadInput(m) => anyhow::Error::new(BadInput(m)),
        other => other.into(),
    })?;
    if a.json {
        print_json(&files)?;
    } else {
        println!(
            "wrote {}, {} and {}; submit with {}",
            files.array.display(),
            files.merge.display(),
            files.submit.display(),
            files.submit.display()
        );
    }
    Ok(0)
}
