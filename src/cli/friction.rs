//! `repose friction`: static friction from inclined-plate slide angles.

use clap::Args;

use super::{BadInput, print_json};
use repose::doe::friction::friction_from_angles;

/// Flags of `repose friction`.
#[derive(Debug, Args)]
pub struct FrictionArgs {
    /// Slide angles in degrees, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    angles: Vec<f64>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(a: FrictionArgs) -> anyhow::Result<i32> {
    let r = friction_from_angles(&a.angles).map_err(|e| BadInput(format!("--angles: {e}")))?;
    if a.json {
        print_json(&r)?;
    } else {
        println!(
            "mean slide angle {:.3}° (sample SD {:.3}°, population SD {:.3}°) -> mu = tan(mean) = {:.4}",
            r.mean_angle_deg, r.std_angle_deg, r.std_angle_deg_population, r.mu
        );
    }
    Ok(0)
}
