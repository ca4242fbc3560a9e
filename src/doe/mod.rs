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
