//! Replicates of one parameter set: the same preset with the seeds of replicates 1..=n, so that the scatter
//! between heaps can be measured. Replicate k's seed is the one a campaign with common seeds gives its
//! replicate k, so a validation and a design share their fills.

use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::campaign::run_seed;
use super::events::{BatchEvent, RunId};
use super::run::{HeapOutcome, RunFailure, run_and_measure};
use super::workers::{Next, run_queue};
use crate::experiment::preset::LoadedPreset;

/// One finished replicate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplicateRun {
    /// 1-based replicate.
    pub replicate: usize,
    /// Its seed.
    pub seed: u64,
    /// The heap, with its flank count.
    #[serde(flatten)]
    pub heap: HeapOutcome,
}

/// Progress of a set of replicates.
pub type ReplicateEvent = BatchEvent<ReplicateRun>;

/// The seed of replicate `k` (1-based) of `preset`.
pub fn replicate_seed(preset: &LoadedPreset, k: usize) -> u64 {
    run_seed(preset.preset.numerics.seed, 0, k)
}

/// Runs replicates 1..=`n` of `preset`, `jobs` at a time with `threads_per_job` worker threads each;
/// returns them in replicate order. `cancel` stops every running lift; the finished ones are reported
/// as they finish.
pub fn run_replicates(
    preset: &LoadedPreset,
    n: usize,
    jobs: usize,
    threads_per_job: usize,
    cancel: Option<&AtomicBool>,
    events: &(dyn Fn(ReplicateEvent) + Sync),
) -> Result<Vec<ReplicateRun>, RunFailure> {
    let done = Mutex::new(Vec::new());
    let failure: Mutex<Option<RunFailure>> = Mutex::new(None);
    let keep_going = || failure.lock().unwrap_or_else(|p| p.into_inner()).is_none();
    let work = |k: usize, pool: &rayon::ThreadPool| {
        let run = RunId {
            point: 0,
            replicate: k,
        };
        events(ReplicateEvent::Started(run));
        let mut p = preset.clone();
        p.preset.numerics.seed = replicate_seed(preset, k);
        let outcome =
            pool.install(|| run_and_measure(&p, None, threads_per_job, cancel, &mut |_| {}));
        match outcome {
            Ok(r) => {
                let run = ReplicateRun {
                    replicate: k,
                    seed: p.preset.numerics.seed,
                    heap: r.outcome(),
                };
                done.lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(run.clone());
                events(ReplicateEvent::Finished(run));
                Next::Continue
            }
            Err(e) => {
                events(ReplicateEvent::Failed {
                    run,
                    message: e.to_string(),
                });
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
                Next::Stop
            }
        }
    };
    run_queue((1..=n).collect(), jobs, threads_per_job, &keep_going, &work).map_err(|e| {
        RunFailure::Write {
            file: "thread pool".into(),
            source: std::io::Error::other(e.to_string()),
        }
    })?;
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut runs = done.into_inner().unwrap_or_else(|p| p.into_inner());
    runs.sort_by_key(|r| r.replicate);
    Ok(runs)
}
