//! A campaign as Slurm jobs: a job array whose task K runs shard K of N (`repose doe --shard K/N`), and a
//! merge job that runs when every task has succeeded (`--dependency=afterok`). The shards keep their
//! finished runs (`--resume`), so a partly failed array is finished by resubmitting only its failed tasks.

use std::path::{Path, PathBuf};

use crate::fsutil::atomic_write;

/// Settings of the generated jobs.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmOptions {
    /// Array tasks (shards).
    pub shards: usize,
    /// Partition (none: the cluster's default).
    pub partition: Option<String>,
    /// Time limit of each array task, as Slurm takes it (e.g. "04:00:00").
    pub time: String,
    /// CPUs of each array task.
    pub cpus_per_task: usize,
    /// Lifts each task runs at the same time (they share its CPUs).
    pub jobs_per_task: usize,
    /// The `repose` binary the jobs run.
    pub repose: PathBuf,
}

/// Errors writing the jobs.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A setting out of range.
    #[error("{0}")]
    BadInput(String),
    /// Writing a file.
    #[error("writing {file}: {source}")]
    Write {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

/// The files written.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SlurmFiles {
    /// The array job.
    pub array: PathBuf,
    /// The merge job.
    pub merge: PathBuf,
    /// Submits both, the merge after the array.
    pub submit: PathBuf,
}

/// Quotes `s` for a POSIX shell.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn path_arg(p: &Path) -> String {
    quoted(&p.display().to_string())
}

impl SlurmOptions {
    /// Checks the settings.
    pub fn check(&self) -> Result<(), SlurmError> {
        let bad = |m: String| Err(SlurmError::BadInput(m));
        if !(1..=10_000).contains(&self.shards) {
            return bad(format!("--shards = {} (allowed: 1..=10000)", self.shards));
        }
        if !(1..=1024).contains(&self.cpus_per_task) {
            return bad(format!(
                "--cpus-per-task = {} (allowed: 1..=1024)",
                self.cpus_per_task
            ));
        }
        if !(1..=self.cpus_per_task).contains(&self.jobs_per_task) {
            return bad(format!(
                "--jobs-per-task = {} (allowed: 1..=cpus per task, {})",
                self.jobs_per_task, self.cpus_per_task
            ));
        }
        let time_ok = !self.time.is_empty()
            && self
                .time
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-');
        if !time_ok {
            return bad(format!(
                "--time = {} (allowed: Slurm's MM, HH:MM:SS or D-HH:MM:SS)",
                self.time
            ));
        }
        if let Some(p) = &self.partition
            && (p.is_empty()
                || !p
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)))
        {
            return bad(format!(
                "--partition = {p} (allowed: letters, digits, '_', '-', '.')"
            ));
        }
        Ok(())
    }
}

/// Writes `array.sbatch`, `merge.sbatch` and `submit.sh` for the design at `design` into `out` (the
/// campaign's output folder, where the shards' results and `logs/` go).
pub fn write_jobs(design: &Path, out: &Path, o: &SlurmOptions) -> Result<SlurmFiles, SlurmError> {
    o.check()?;
    let write = |path: &Path, text: &str| {
        atomic_write(path, text.as_bytes()).map_err(|source| SlurmError::Write {
            file: path.display().to_string(),
            source,
        })
    };
    let mkdir = |p: &Path| {
        std::fs::create_dir_all(p).map_err(|source| SlurmError::Write {
            file: p.display().to_string(),
            source,
        })
    };
    mkdir(out)?;
    mkdir(&out.join("logs"))?;
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (design, out_abs, bin) = (abs(design), abs(out), abs(&o.repose));
    let partition = o
        .partition
        .as_ref()
        .map(|p| format!("#SBATCH --partition={p}\n"))
        .unwrap_or_default();
    let n = o.shards;
    let array = format!(
        r#"#!/bin/bash
# Repose campaign {design_name}: array task K runs shard K of {n} into runs.shard-K-of-{n}.csv.
# Submit with ./submit.sh (this array, then merge.sbatch once every task has succeeded).
# A partly failed array: every shard keeps its finished runs (--resume), so resubmit only the failed
# tasks, e.g. `sbatch --array=3,5 array.sbatch`, then `sbatch merge.sbatch` when they have finished.
#SBATCH --job-name=repose-doe
#SBATCH --array=1-{n}
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
{partition}#SBATCH --output={logs}/shard-%a.out
set -euo pipefail
exec {bin} doe --design {design_arg} --out {out_arg} --shard "$SLURM_ARRAY_TASK_ID/{n}" \
  --jobs {jobs} --threads {cpus} --resume
"#,
        design_name = design.display(),
        cpus = o.cpus_per_task,
        time = o.time,
        logs = out_abs.join("logs").display(),
        bin = path_arg(&bin),
        design_arg = path_arg(&design),
        out_arg = path_arg(&out_abs),
        jobs = o.jobs_per_task,
    );
    let merge = format!(
        r#"#!/bin/bash
# Repose campaign {design_name}: merges the {n} shards into runs.csv and analyses the design.
# Submitted by ./submit.sh with --dependency=afterok on the array job.
#SBATCH --job-name=repose-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
{partition}#SBATCH --output={logs}/merge.out
set -euo pipefail
exec {bin} doe --design {design_arg} --out {out_arg} --merge
"#,
        design_name = design.display(),
        logs = out_abs.join("logs").display(),
        bin = path_arg(&bin),
        design_arg = path_arg(&design),
        out_arg = path_arg(&out_abs),
    );
    let submit = r#"#!/bin/bash
# Submits the array job, then the merge job to run after every array task has succeeded.
set -euo pipefail
cd "$(dirname "$0")"
array=$(sbatch --parsable array.sbatch)
array=${array%%;*}
merge=$(sbatch --parsable --dependency=afterok:"$array" merge.sbatch)
echo "array job $array, merge job ${merge%%;*}"
"#;
    let files = SlurmFiles {
        array: out.join("array.sbatch"),
        merge: out.join("merge.sbatch"),
        submit: out.join("submit.sh"),
    };
    write(&files.array, &array)?;
    write(&files.merge, &merge)?;
    write(&files.submit, submit)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let _ = std::fs::set_permissions(&files.submit, std::fs::Permissions::from_mode(0o755));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_name_every_setting_and_refuse_bad_ones() {
        let dir = std::env::temp_dir().join(format!("repose-slurm-unit-{}", std::process::id()));
        let o = SlurmOptions {
            shards: 3,
            partition: Some("short".into()),
            time: "02:00:00".into(),
            cpus_per_task: 4,
            jobs_per_task: 2,
            repose: PathBuf::from("/opt/repose it's"),
        };
        let files = write_jobs(Path::new("design.toml"), &dir, &o).expect("written");
        let array = std::fs::read_to_string(&files.array).expect("array");
        for want in [
            "#SBATCH --array=1-3",
            "#SBATCH --cpus-per-task=4",
            "#SBATCH --time=02:00:00",
            "#SBATCH --partition=short",
            "--shard \"$SLURM_ARRAY_TASK_ID/3\"",
            "--jobs 2 --threads 4 --resume",
            r"'/opt/repose it'\''s'",
        ] {
            assert!(array.contains(want), "{want} missing from:\n{array}");
        }
        let submit = std::fs::read_to_string(&files.submit).expect("submit");
        assert!(submit.contains("--dependency=afterok"));
        let merge = std::fs::read_to_string(&files.merge).expect("merge");
        assert!(merge.contains("--merge"));
        for bad in [
            SlurmOptions {
                shards: 0,
                ..o.clone()
            },
            SlurmOptions {
                jobs_per_task: 5,
                ..o.clone()
            },
            SlurmOptions {
                time: "2h; rm -rf".into(),
                ..o.clone()
            },
            SlurmOptions {
                partition: Some("a b".into()),
                ..o.clone()
            },
        ] {
            assert!(write_jobs(Path::new("design.toml"), &dir, &bad).is_err());
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
