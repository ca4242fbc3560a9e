//! `repose measure IMAGE`: the angle of repose of a heap in a photo or silhouette image.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::{BadInput, print_json};
use repose::fsutil::atomic_write;
use repose::imaging::overlay;
use repose::imaging::photo::{PhotoOptions, load_gray, measure_gray};
use repose::imaging::profile::Frame;
use repose::imaging::{FlankFit, ImagingError};

/// Flags of `repose measure`.
#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// The image (PNG or JPEG).
    image: PathBuf,
    /// Write an overlay PNG here.
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Lower edge of the fit band as a fraction of the heap height.
    #[arg(long, default_value_t = 0.1)]
    band_low_fraction: f64,
    /// Upper edge of the fit band as a fraction of the heap height.
    #[arg(long, default_value_t = 0.85)]
    band_high_fraction: f64,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct MeasureResult<'a> {
    angle_deg: f64,
    flanks: &'a [FlankFit],
    threshold: u8,
    heap_is_dark: bool,
    base_row: u32,
    plate_found: bool,
    heap_height_px: f64,
}

/// Runs the subcommand.
pub fn run(a: MeasureArgs) -> anyhow::Result<i32> {
    if !(0.0..1.0).contains(&a.band_low_fraction)
        || !(a.band_high_fraction > a.band_low_fraction && a.band_high_fraction <= 1.0)
    {
        return Err(BadInput(format!(
            "--band-low-fraction = {} / --band-high-fraction = {} out of range (allowed: 0 <= low < high <= 1)",
            a.band_low_fraction, a.band_high_fraction
        ))
        .into());
    }
    let gray = load_gray(&a.image).map_err(|e| match e {
        ImagingError::Unreadable { .. } | ImagingError::TooLarge { .. } => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => other.into(),
    })?;
    let options = PhotoOptions {
        band_low_fraction: a.band_low_fraction,
        band_high_fraction: a.band_high_fraction,
    };
    let (m, smooth) = measure_gray(&gray, options)
        .map_err(|e| BadInput(format!("{}: {e}", a.image.display())))?;
    if let Some(path) = &a.overlay {
        let frame = Frame {
            u0: 0.0,
            scale: 1.0,
            base_row: m.base_row,
        };
        let img = overlay::draw(&smooth, frame, &m.measurement);
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        atomic_write(path, &png)?;
    }
    let result = MeasureResult {
        angle_deg: m.measurement.angle_deg,
        flanks: &m.measurement.flanks,
        threshold: m.threshold,
        heap_is_dark: m.heap_is_dark,
        base_row: m.base_row,
        plate_found: m.plate_found,
        heap_height_px: m.measurement.height,
    };
    if a.json {
        print_json(&result)?;
    } else {
        for f in result.flanks {
            println!(
                "{:<5} slope {:+.4}  angle {:6.2}°  r² {:.3}",
                format!("{:?}", f.side).to_lowercase(),
                f.slope,
                f.angle_deg,
                f.r2
            );
        }
        println!(
            "angle of repose {:.2}°, Otsu threshold {}, heap {}",
            result.angle_deg,
            result.threshold,
            if result.heap_is_dark {
                "darker"
            } else {
                "lighter"
            }
        );
    }
    Ok(0)
}
