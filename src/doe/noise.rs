//! The noise budget of one parameter set, from replicate heaps: how much a heap's angle scatters between
//! fills and between the directions it is seen from, and how many replicates a wanted precision needs.
//!
//! Between heaps: the sample SD of the replicates' angles (each the mean of every azimuth's flanks), and
//! the same for the paper's four-flank angle. Within a heap: the flanks' SD about their heap's mean, pooled
//! over the heaps (√ of the mean variance), for every azimuth and for the paper's two views alone. The
//! replicates needed for a 95 % half-width h of the mean angle are the least n with
//! t(0.975, n − 1) · s / √n ≤ h, s the between-heap SD (n ≥ 2).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

use super::DoeError;

/// One heap as the budget reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct HeapSample {
    /// Mean of every azimuth's flanks, degrees.
    pub angle_deg: f64,
    /// SD of those flanks, degrees.
    pub flank_sd_deg: f64,
    /// How many flanks.
    pub flanks: usize,
    /// The paper's four flanks, degrees.
    pub paper_flanks_deg: Vec<f64>,
}

/// The noise budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseBudget {
    /// Heaps.
    pub heaps: usize,
    /// Mean angle over the heaps, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub mean_deg: f64,
    /// SD of the heaps' angles (every azimuth), degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub between_heap_sd_deg: f64,
    /// SD of the heaps' paper-view angles (+X, +Z), degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub between_heap_sd_paper_views_deg: f64,
    /// Pooled SD of the flanks within a heap, every azimuth, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub within_heap_sd_deg: f64,
    /// Pooled SD of the four paper flanks within a heap, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub within_heap_sd_paper_views_deg: f64,
    /// Flanks per heap (every azimuth).
    pub flanks_per_heap: usize,
    /// The half-width asked for, degrees.
    #[serde(deserialize_with = "crate::doe::json_nan::f64_or_nan")]
    pub half_width_deg: f64,
    /// Replicates for that 95 % half-width of the mean angle (every azimuth).
    pub replicates_needed: usize,
    /// The same with the paper's two views only.
    pub replicates_needed_paper_views: usize,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sample_sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Least n >= 2 with t(0.975, n − 1) s / √n <= h (capped at 10 000).
pub fn replicates_for_half_width(sd: f64, half_width: f64) -> usize {
    if !(sd.is_finite() && half_width > 0.0) {
        return usize::MAX;
    }
    (2..=10_000)
        .find(|&n| {
            let t = StudentsT::new(0.0, 1.0, (n - 1) as f64)
                .map(|d| d.inverse_cdf(0.975))
                .unwrap_or(f64::INFINITY);
            t * sd / (n as f64).sqrt() <= half_width
        })
        .unwrap_or(10_000)
}

/// The budget of `heaps` (at least two) for a wanted half-width of the mean angle, degrees.
pub fn noise_budget(heaps: &[HeapSample], half_width_deg: f64) -> Result<NoiseBudget, DoeError> {
    if heaps.len() < 2 {
        return Err(DoeError::BadInput(format!(
            "{} replicate(s): the scatter between heaps needs at least 2",
            heaps.len()
        )));
    }
    if !(half_width_deg > 0.0 && half_width_deg.is_finite()) {
        return Err(DoeError::BadInput(format!(
            "half-width = {half_width_deg} (allowed: > 0 degrees)"
        )));
    }
    let angles: Vec<f64> = heaps.iter().map(|h| h.angle_deg).collect();
    let paper: Vec<f64> = heaps.iter().map(|h| mean(&h.paper_flanks_deg)).collect();
    let within = mean(
        &heaps
            .iter()
            .map(|h| h.flank_sd_deg * h.flank_sd_deg)
            .collect::<Vec<_>>(),
    )
    .sqrt();
    let within_paper = mean(
        &heaps
            .iter()
            .map(|h| sample_sd(&h.paper_flanks_deg).powi(2))
            .collect::<Vec<_>>(),
    )
    .sqrt();
    let between = sample_sd(&angles);
    let between_paper = sample_sd(&paper);
    Ok(NoiseBudget {
        heaps: heaps.len(),
        mean_deg: mean(&angles),
        between_heap_sd_deg: between,
        between_heap_sd_paper_views_deg: between_paper,
        within_heap_sd_deg: within,
        within_heap_sd_paper_views_deg: within_paper,
        flanks_per_heap: heaps[0].flanks,
        half_width_deg,
        replicates_needed: replicates_for_half_width(between, half_width_deg),
        replicates_needed_paper_views: replicates_for_half_width(between_paper, half_width_deg),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replicates_follow_student_t() {
        // s = 1, h = 1: n = 7 gives t(0.975, 6) / √7 = 2.447 / 2.646 = 0.925; n = 6 gives 2.571 / 2.449 = 1.05.
        assert_eq!(replicates_for_half_width(1.0, 1.0), 7);
        assert!(replicates_for_half_width(2.0, 1.0) > 7);
    }

    #[test]
    fn budget_separates_between_and_within() {
        let heap = |angle: f64, paper: [f64; 4]| HeapSample {
            angle_deg: angle,
            flank_sd_deg: 3.0,
            flanks: 16,
            paper_flanks_deg: paper.to_vec(),
        };
        let b = noise_budget(
            &[
                heap(30.0, [28.0, 32.0, 30.0, 30.0]),
                heap(32.0, [30.0, 34.0, 32.0, 32.0]),
            ],
            1.0,
        )
        .expect("two heaps");
        assert!((b.between_heap_sd_deg - 2f64.sqrt()).abs() < 1e-12);
        assert!((b.within_heap_sd_deg - 3.0).abs() < 1e-12);
        // Each heap's paper flanks: deviations −2, 2, 0, 0 → variance 8/3.
        assert!((b.within_heap_sd_paper_views_deg - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(noise_budget(&[heap(30.0, [30.0; 4])], 1.0).is_err());
    }
}
