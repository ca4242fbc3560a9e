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

/// Errors of the analysis. The wording names what is wrong in the analysis' own terms; a shell that
/// asks with flags or fields words the typed variants for itself (`repose analyze` names `--solve`,
/// `--fix`, `--target`).
#[derive(Debug, thiserror::Error)]
pub enum DoeError {
    /// Input that cannot be analysed (names the file or field and what is allowed).
    #[error("{0}")]
    BadInput(String),
    /// The target angle is not an angle of repose.
    #[error("the target angle = {0} is out of range (allowed: 0 < target < 90 degrees)")]
    TargetOutOfRange(f64),
    /// The factor to solve for is not one of the analysis' factors.
    #[error("there is no factor '{factor}' to solve for (factors: {factors})")]
    UnknownFactor {
        /// The factor asked for.
        factor: String,
        /// The analysis' factors, comma-separated.
        factors: String,
    },
    /// Solving for `factor` needs the value another factor is held at.
    #[error("solving for {factor} needs the value {missing} is held at")]
    MissingHeld {
        /// The factor solved for.
        factor: String,
        /// The factor without a value.
        missing: String,
    },
    /// A value was given for a name that is no other factor of the analysis.
    #[error("'{name}' is not a factor that can be held here")]
    NotHoldable {
        /// The name given.
        name: String,
    },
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
