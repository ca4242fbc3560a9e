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
    /// The image (PNG or JPEG) or a run's recording (.rpr).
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
    /// For a recording (.rpr): the frame to measure (default: the last).
    #[arg(long)]
    frame: Option<usize>,
    /// For a recording: lowest band edge in metres above the plate (the band starts at the larger of this and
    /// the fraction rule).
    #[arg(long, default_value_t = 0.0)]
    band_low_m: f64,
    /// For a recording: silhouette pixel size, m.
    #[arg(long, default_value_t = 0.0005)]
    pixel_m: f64,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct RecordingResult {
    angle_deg: f64,
    flanks: Vec<repose::experiment::heap::FlankRecord>,
    frame: usize,
    time_s: f64,
    heap_height_m: Vec<f64>,
    band_m: Vec<repose::imaging::Band>,
}

/// Measures a frame of a recording.
fn measure_recording(a: &MeasureArgs) -> anyhow::Result<i32> {
    use repose::experiment::heap::{flank_records, measure_recorded_frame, overlay_png};
    use repose::experiment::recording::Recording;
    if !(a.pixel_m > 0.0 && a.pixel_m <= 0.01) || !(a.band_low_m >= 0.0) {
        return Err(BadInput(format!(
            "--pixel-m = {} (allowed: 0 < p <= 0.01) / --band-low-m = {} (allowed: >= 0)",
            a.pixel_m, a.band_low_m
        ))
        .into());
    }
    let rec = Recording::read(&a.image).map_err(|e| BadInput(e.to_string()))?;
    let n = rec.frames.len();
    let index = a.frame.unwrap_or(n.saturating_sub(1));
    let frame = rec.frames.get(index).ok_or_else(|| {
        BadInput(format!(
            "--frame = {index} is out of range (allowed: 0..{n})"
        ))
    })?;
    let (lo, hi, floor) = (a.band_low_fraction, a.band_high_fraction, a.band_low_m);
    let band_of = move |h: f64| repose::imaging::Band {
        low: (lo * h).max(floor),
        high: hi * h,
    };
    let views = measure_recorded_frame(frame, &rec.header, a.pixel_m, &band_of)
        .map_err(|e| BadInput(format!("{}: {e}", a.image.display())))?;
    if let Some(path) = &a.overlay {
        for v in &views {
            let p = path.with_file_name(format!(
                "{}-{}.png",
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                v.view.name()
            ));
            let mut png = Vec::new();
            overlay_png(v)
                .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
            atomic_write(&p, &png)?;
        }
    }
    let flanks = flank_records(&views);
    let result = RecordingResult {
        angle_deg: flanks.iter().map(|f| f.angle_deg).sum::<f64>() / flanks.len() as f64,
        flanks,
        frame: index,
        time_s: frame.time_s,
        heap_height_m: views.iter().map(|v| v.measurement.height).collect(),
        band_m: views.iter().map(|v| v.measurement.band).collect(),
    };
    if a.json {
        print_json(&result)?;
    } else {
        for f in &result.flanks {
            println!(
                "view {} {:<5} angle {:6.2}°  r² {:.3}",
                f.view,
                format!("{:?}", f.side).to_lowercase(),
                f.angle_deg,
                f.r2
            );
        }
        println!(
            "angle of repose {:.2}° at frame {index} (t = {:.3} s)",
            result.angle_deg, result.time_s
        );
    }
    Ok(0)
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
    let is_recording = std::fs::File::open(&a.image)
        .and_then(|mut f| {
            let mut magic = [0u8; 8];
            std::io::Read::read_exact(&mut f, &mut magic).map(|_| magic)
        })
        .is_ok_and(|m| &m == b"REPOSREC");
    if is_recording {
        return measure_recording(&a);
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
