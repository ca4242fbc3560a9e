//! Design of experiments and its analysis: orthogonal arrays and full factorials, range analysis,
//! least-squares regression with significance tests, the inverse solve, and the friction statistics.
#![doc = include_str!("README.md")]

pub mod analysis;
pub mod arrays;
pub mod calibrate;
pub mod design;
pub mod effects;
pub mod friction;
pub mod json_nan;
pub mod noise;
pub mod regression;
pub mod replicates;
pub mod sequential;
pub mod solve;
pub mod surface;

/// Errors of the analysis.
#[derive(Debug, thiserror::Error)]
pub enum DoeError {
    /// Input that cannot be analysed (names the file or field and what is allowed).
    #[error("{0}")]
    BadInput(String),
}

/// A p value as a reader wants it: four decimals, or two significant digits below 0.001, or the bound
/// below which the t and F distributions' tails are not resolved.
pub fn p_text(p: f64) -> String {
    if !p.is_finite() {
        "-".to_string()
    } else if p < 1e-15 {
        "< 1e-15".to_string()
    } else if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}
