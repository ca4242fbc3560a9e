//! Validation: replicate lifts at calibrated parameters against the real tests' angles (the paper's
//! section 3, 30.77° simulated against 31.47° real). One report for `repose validate` and the app's
//! Validate view: both check the same inputs, run the same replicates and show the same numbers.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::preset::LoadedPreset;
use super::replicates::{ReplicateEvent, ReplicateRun, run_replicates};
use super::run::RunFailure;
use crate::doe::DoeError;
use crate::doe::friction::{Spread, spread};
use crate::doe::noise::{NoiseBudget, noise_budget};

/// The most replicates a validation runs.
pub const MAX_REPLICATES: usize = 1000;

/// What a validation asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationRequest {
    /// The real tests' angles, degrees.
    pub measured_deg: Vec<f64>,
    /// Simulated replicates (common seeds: replicate r has the seed of every design's replicate r).
    pub replicates: usize,
    /// The wanted 95 % half-width of the simulated mean, degrees (the noise budget's target).
    pub half_width_deg: f64,
}

/// A request that cannot be run; each shell words the setting its own way (a flag, a field).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValidationProblem {
    /// No measured angle.
    #[error("no measured angle given (at least one is needed)")]
    NoMeasured,
    /// A measured angle that is not a number (the text as typed).
    #[error("measured angle {0:?} is not a number")]
    NotANumber(String),
    /// A measured angle outside 0..90°.
    #[error("measured angle {0} is out of range (allowed: 0 < angle < 90)")]
    MeasuredOutOfRange(f64),
    /// The number of replicates.
    #[error("{0} replicates is out of range (allowed: 1..={MAX_REPLICATES})")]
    Replicates(usize),
    /// The noise budget's half-width.
    #[error("half-width {0} is out of range (allowed: > 0 degrees)")]
    HalfWidth(f64),
}

impl ValidationRequest {
    /// Every rule of a request, checked in the order a user reads the inputs.
    pub fn check(&self) -> Result<(), ValidationProblem> {
        if self.measured_deg.is_empty() {
            return Err(ValidationProblem::NoMeasured);
        }
        if let Some(&m) = self
            .measured_deg
            .iter()
            .find(|m| !(**m > 0.0 && **m < 90.0))
        {
            return Err(ValidationProblem::MeasuredOutOfRange(m));
        }
        if self.replicates == 0 || self.replicates > MAX_REPLICATES {
            return Err(ValidationProblem::Replicates(self.replicates));
        }
        if !(self.half_width_deg > 0.0 && self.half_width_deg.is_finite()) {
            return Err(ValidationProblem::HalfWidth(self.half_width_deg));
        }
        Ok(())
    }
}

/// Measured angles typed as text, separated by commas (or spaces): every part must be a number, so a
/// typo is refused rather than left out of the mean.
pub fn parse_angles(text: &str) -> Result<Vec<f64>, ValidationProblem> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| ValidationProblem::NotANumber(s.to_string()))
        })
        .collect()
}

/// One group of angles with its spread.
#[derive(Clone, Debug, Serialize)]
pub struct AngleGroup {
    /// The angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Their mean.
    pub mean: f64,
    /// Population SD (as the paper reports).
    pub std: f64,
    /// Sample SD (n − 1).
    pub std_sample: f64,
}

impl AngleGroup {
    fn of(angles: Vec<f64>) -> Result<Self, DoeError> {
        let Spread {
            mean,
            std,
            std_population,
        } = spread(&angles)?;
        Ok(Self {
            angles_deg: angles,
            mean,
            std: std_population,
            std_sample: std,
        })
    }
}

/// The validation's numbers (docs/interfaces.md `repose validate`).
#[derive(Clone, Debug, Serialize)]
pub struct ValidationReport {
    /// The simulated heaps' angles (every azimuth).
    pub simulated: AngleGroup,
    /// The paper's four-flank angles of the same heaps.
    pub simulated_paper_views: AngleGroup,
    /// The real tests.
    pub measured: AngleGroup,
    /// |simulated mean − measured mean| / measured mean.
    pub relative_error: f64,
    /// The replicates' seeds.
    pub seeds: Vec<u64>,
    /// The replicates.
    pub runs: Vec<ReplicateRun>,
    /// Between- and within-heap scatter and the replicates the half-width needs (two replicates or
    /// more).
    pub noise: Option<NoiseBudget>,
}

/// The report of finished replicates `runs` (at least one) against the measured angles; the app
/// shows it while the replicates come in.
pub fn report(
    measured_deg: &[f64],
    runs: Vec<ReplicateRun>,
    half_width_deg: f64,
) -> Result<ValidationReport, DoeError> {
    let angles: Vec<f64> = runs.iter().map(|r| r.heap.summary.angle_deg).collect();
    let paper: Vec<f64> = (runs.iter())
        .map(|r| r.heap.summary.paper_views_angle_deg)
        .collect();
    let simulated = AngleGroup::of(angles)?;
    let measured = AngleGroup::of(measured_deg.to_vec())?;
    let noise = if runs.len() >= 2 {
        let samples: Vec<_> = runs.iter().map(|r| r.heap.sample()).collect();
        Some(noise_budget(&samples, half_width_deg)?)
    } else {
        None
    };
    Ok(ValidationReport {
        relative_error: (simulated.mean - measured.mean).abs() / measured.mean,
        simulated,
        simulated_paper_views: AngleGroup::of(paper)?,
        measured,
        seeds: runs.iter().map(|r| r.seed).collect(),
        runs,
        noise,
    })
}

/// Errors of a validation run.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// The request.
    #[error(transparent)]
    Request(#[from] ValidationProblem),
    /// A replicate's lift.
    #[error(transparent)]
    Run(#[from] RunFailure),
    /// The statistics.
    #[error(transparent)]
    Statistics(#[from] DoeError),
}

/// Checks `request`, runs its replicates of `preset` (`jobs` at a time on `threads_per_job` threads
/// each, `events` as they finish) and reports them.
pub fn validate(
    preset: &LoadedPreset,
    request: &ValidationRequest,
    (jobs, threads_per_job): (usize, usize),
    cancel: Option<&AtomicBool>,
    events: &(dyn Fn(ReplicateEvent) + Sync),
) -> Result<ValidationReport, ValidationError> {
    request.check()?;
    let runs = run_replicates(
        preset,
        request.replicates,
        jobs,
        threads_per_job,
        cancel,
        events,
    )?;
    Ok(report(&request.measured_deg, runs, request.half_width_deg)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_angles_are_all_numbers_or_refused_by_the_part_that_is_not() {
        assert_eq!(
            parse_angles("31.2, 30.8 32").unwrap(),
            vec![31.2, 30.8, 32.0]
        );
        assert_eq!(parse_angles(" ").unwrap(), Vec::<f64>::new());
        assert_eq!(
            parse_angles("31.2, 3O.8, 32"),
            Err(ValidationProblem::NotANumber("3O.8".into()))
        );
        assert_eq!(
            parse_angles("31.2, NaN"),
            Err(ValidationProblem::NotANumber("NaN".into()))
        );
    }

    #[test]
    fn a_request_is_refused_by_its_first_bad_input() {
        let ok = ValidationRequest {
            measured_deg: vec![31.0, 32.0],
            replicates: 3,
            half_width_deg: 0.5,
        };
        assert_eq!(ok.check(), Ok(()));
        let with = |f: &dyn Fn(&mut ValidationRequest)| {
            let mut r = ok.clone();
            f(&mut r);
            r.check()
        };
        assert_eq!(
            with(&|r| r.measured_deg.clear()),
            Err(ValidationProblem::NoMeasured)
        );
        assert_eq!(
            with(&|r| r.measured_deg.push(95.0)),
            Err(ValidationProblem::MeasuredOutOfRange(95.0))
        );
        assert_eq!(
            with(&|r| r.replicates = 0),
            Err(ValidationProblem::Replicates(0))
        );
        assert_eq!(
            with(&|r| r.half_width_deg = -1.0),
            Err(ValidationProblem::HalfWidth(-1.0))
        );
    }
}
