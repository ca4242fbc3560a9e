//! One complete `repose run`: the lift, the heap measurement, and the output files.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::heap::{
    FlankRecord, HeapImaging, SkippedView, frame_spheres, measure_heap, overlay_png,
};
use super::lift::{LiftOptions, PhaseMark, Progress, RunError, run_lift};
use crate::dem::world::{PerPhase, PhaseTimes};
use crate::doe::noise::HeapSample;
use crate::experiment::preset::LoadedPreset;
use crate::fsutil::atomic_write;
use crate::imaging::{Band, ImagingError};

/// The result document of a run (docs/interfaces.md `repose run`).
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Mean of the flank angles of every azimuth, degrees (the headline angle).
    pub angle_deg: f64,
    /// Standard deviation of those flanks, degrees (scatter within the heap).
    pub flank_sd_deg: f64,
    /// Their standard error, degrees (see `HeapAngles::angle_sem_deg`).
    pub angle_sem_deg: f64,
    /// Mean of the four flanks of the paper's +X and +Z views, degrees.
    pub paper_views_angle_deg: f64,
    /// Number of azimuths measured.
    pub azimuths: usize,
    /// Azimuths left out of the mean (a flank too short to fit), with the reason.
    pub skipped_views: Vec<SkippedView>,
    /// The four flanks of the paper's views.
    pub flanks: Vec<FlankRecord>,
    /// Every flank of every azimuth.
    pub azimuth_flanks: Vec<FlankRecord>,
    /// Kinetic energy per clump on the plate at the end, J (residual motion of the heap).
    pub final_ke_per_clump_j: f64,
    /// Mean |ω| of the clumps on the plate at the end, rad/s (rolling-friction chatter shows here).
    pub final_mean_omega_rad_s: f64,
    /// The largest sphere–sphere overlap of the run, as a fraction of the smaller radius (the time
    /// step's margin: `numerics.max_overlap_fraction` stops a run above it).
    pub peak_overlap_fraction: f64,
    /// Clumps on the plate at the end.
    pub clumps: usize,
    /// Their spheres.
    pub spheres: usize,
    /// Clumps that fell off the plate.
    pub removed: usize,
    /// Steps.
    pub steps: u64,
    /// Neighbour-list builds (each re-lays the storage; `engine_phases_s.neighbor` is their time).
    pub neighbor_builds: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Heap height per paper view (+X, +Z), m.
    pub heap_height_m: Vec<f64>,
    /// Fit band per paper view, m above the plate.
    pub band_m: Vec<Band>,
    /// Phase starts.
    pub phases: Vec<PhaseMark>,
    /// Wall time of the engine's step phases over the whole run, s (where the time went).
    pub engine_phases_s: PerPhase,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl RunResult {
    /// What every results file and view records of this run's heap.
    pub fn summary(&self) -> HeapSummary {
        HeapSummary {
            angle_deg: self.angle_deg,
            flank_sd_deg: self.flank_sd_deg,
            paper_views_angle_deg: self.paper_views_angle_deg,
            paper_flanks_deg: self.flanks.iter().map(|f| f.angle_deg).collect(),
            final_mean_omega_rad_s: self.final_mean_omega_rad_s,
        }
    }

    /// The summary with the number of flanks its angle averages.
    pub fn outcome(&self) -> HeapOutcome {
        HeapOutcome {
            summary: self.summary(),
            flank_count: self.azimuth_flanks.len(),
        }
    }
}

/// One heap as the results files (a campaign's and a calibration's runs.csv) and the views record it:
/// the one projection of a [`RunResult`] that every run summary carries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeapSummary {
    /// The heap's angle, the mean of every azimuth's flanks, degrees.
    pub angle_deg: f64,
    /// Standard deviation of those flanks, degrees.
    pub flank_sd_deg: f64,
    /// Mean of the paper's four flanks (+X, +Z), degrees.
    pub paper_views_angle_deg: f64,
    /// The paper's four flank angles (x left, x right, z left, z right), degrees (NaN for a flank too
    /// short to fit).
    pub paper_flanks_deg: Vec<f64>,
    /// Mean |ω| of the heap's clumps at the end, rad/s.
    pub final_mean_omega_rad_s: f64,
}

/// A heap summary with the number of flanks its angle averages, which the noise budget weighs (a
/// campaign's runs.csv does not record it; replicates and calibrations do).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeapOutcome {
    /// The heap.
    #[serde(flatten)]
    pub summary: HeapSummary,
    /// Flanks measured (every azimuth's).
    pub flank_count: usize,
}

impl HeapOutcome {
    /// The heap as the noise budget reads it.
    pub fn sample(&self) -> HeapSample {
        HeapSample {
            angle_deg: self.summary.angle_deg,
            flank_sd_deg: self.summary.flank_sd_deg,
            flanks: self.flank_count,
            paper_flanks_deg: self.summary.paper_flanks_deg.clone(),
        }
    }
}

/// Errors of a whole run.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The simulation.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Measuring the heap.
    #[error("measuring the heap: {0}")]
    Imaging(#[from] ImagingError),
    /// Writing outputs.
    #[error("writing {file}: {source}")]
    Write {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), RunFailure> {
    atomic_write(path, bytes).map_err(|source| RunFailure::Write {
        file: path.display().to_string(),
        source,
    })
}

/// Runs the lift of `preset`, measures the heap and writes `recording.rpr`, `overlay-x.png`, `overlay-z.png` and
/// `result.json` into `out` (when given).
pub fn run_and_measure(
    preset: &LoadedPreset,
    out: Option<&Path>,
    threads: usize,
    cancel: Option<&std::sync::atomic::AtomicBool>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunResult, RunFailure> {
    let options = LiftOptions {
        recording: None,
        cancel,
        frames: None,
        ..Default::default()
    };
    run_and_measure_with(preset, out, threads, options, progress)
}

/// As [`run_and_measure`], with every lift option (the recording path is set from `out`).
pub fn run_and_measure_with(
    preset: &LoadedPreset,
    out: Option<&Path>,
    threads: usize,
    mut options: LiftOptions<'_>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunResult, RunFailure> {
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|source| RunFailure::Write {
            file: dir.display().to_string(),
            source,
        })?;
    }
    options.recording = out.map(|d| d.join("recording.rpr"));
    if options.column_out.is_none() {
        options.column_out = out.map(|d| d.join("column.dump"));
    }
    let column_out = options.column_out.clone();
    let outcome = run_lift(preset, options, progress)?;
    let spheres = frame_spheres(&outcome.final_frame(), &outcome.header);
    let heap = measure_heap(&spheres, &HeapImaging::of_recording(&outcome.header))?;
    let angles = heap.angles();
    let paper_views = heap.paper_views();
    let w = &outcome.world;
    let clumps = w.bodies().active.iter().filter(|a| **a).count();
    let omega_sum: f64 = (0..w.bodies().len())
        .filter(|&b| w.bodies().active[b])
        .map(|b| w.bodies().omega[b].length())
        .sum();
    let mut result = RunResult {
        angle_deg: angles.angle_deg,
        flank_sd_deg: angles.flank_sd_deg,
        angle_sem_deg: angles.angle_sem_deg,
        paper_views_angle_deg: angles.paper_views_angle_deg,
        azimuths: heap.azimuths,
        skipped_views: angles.skipped_views,
        flanks: angles.paper_flanks,
        azimuth_flanks: angles.azimuth_flanks,
        final_ke_per_clump_j: w.bodies().kinetic_energy() / clumps.max(1) as f64,
        final_mean_omega_rad_s: omega_sum / clumps.max(1) as f64,
        peak_overlap_fraction: w.peak_pair_overlap(),
        clumps,
        spheres: spheres.len(),
        removed: w.removed_bodies,
        steps: w.steps,
        neighbor_builds: w.neighbor_builds(),
        dt_s: w.config().dt_s,
        sim_time_s: w.time_s,
        wall_time_s: outcome.wall_time_s,
        seed: preset.preset.numerics.seed,
        threads,
        heap_height_m: paper_views.iter().map(|v| v.measurement.height).collect(),
        band_m: paper_views.iter().map(|v| v.measurement.band).collect(),
        phases: outcome.phases.clone(),
        engine_phases_s: w.times.since(&PhaseTimes::default(), |d| d.as_secs_f64()),
        files: outcome
            .recording
            .iter()
            .cloned()
            .chain(column_out.filter(|p| p.is_file()))
            .collect(),
    };
    if let Some(dir) = out {
        for v in &paper_views {
            let path = dir.join(format!("overlay-{}.png", v.view.name()));
            let mut png = Vec::new();
            overlay_png(v)
                .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                .map_err(|e| RunFailure::Write {
                    file: path.display().to_string(),
                    source: std::io::Error::other(e),
                })?;
            write(&path, &png)?;
            result.files.push(path);
        }
        let path = dir.join("result.json");
        result.files.push(path.clone());
        let json = serde_json::to_vec_pretty(&result).map_err(|e| RunFailure::Write {
            file: path.display().to_string(),
            source: e.into(),
        })?;
        write(&path, &json)?;
    }
    Ok(result)
}
