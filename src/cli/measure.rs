//! `repose measure IMAGE`: the angle of repose of a heap in a photo or silhouette image.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::{BadInput, print_json};
use repose::experiment::heap::HeapAngles;
use repose::fsutil::atomic_write;
use repose::imaging::overlay;
use repose::imaging::photo::{PhotoOptions, load_gray, measure_gray};
use repose::imaging::profile::Frame;
use repose::imaging::{FitBand, FlankFit, ImagingError};

/// Flags of `repose measure`.
#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// The image (PNG or JPEG), a run's recording (.rpr), a LIGGGHTS/LAMMPS dump (text starting with
    /// `ITEM:`) or a CSV of spheres (.csv).
    image: PathBuf,
    /// Write an overlay PNG here (a recording: one per paper view, `NAME-x.png`, `NAME-z.png`).
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Lower edge of the fit band as a fraction of the heap height (default: the recording's own rule,
    /// 0.1 for a photo).
    #[arg(long)]
    band_low_fraction: Option<f64>,
    /// Upper edge of the fit band as a fraction of the heap height (default: the recording's, 0.85 for a
    /// photo).
    #[arg(long)]
    band_high_fraction: Option<f64>,
    /// For a recording (.rpr): the frame to measure (default: the last).
    #[arg(long)]
    frame: Option<usize>,
    /// For a recording: the band's floor in metres above the plate (the band starts at the larger of this
    /// and the fraction rule; default: the recording's own floor).
    #[arg(long)]
    band_low_m: Option<f64>,
    /// For a recording: silhouette pixel size, m (default: the recording's).
    #[arg(long)]
    pixel_m: Option<f64>,
    /// For a recording or a particle file: number of azimuths (default: the recording's, 8 for a file).
    #[arg(long)]
    azimuths: Option<usize>,
    /// For a particle file (LIGGGHTS/LAMMPS dump or CSV): its vertical axis, x, y or z.
    #[arg(long, default_value = "z")]
    up: String,
    /// For a particle file: its length unit, m or mm.
    #[arg(long, default_value = "m")]
    units: String,
    /// For a particle file: the height of the plate's top along the vertical axis, in the file's unit.
    #[arg(long, default_value_t = 0.0)]
    plate_height: f64,
    /// For a particle file: the side of the square imaged about the vertical axis through the origin, m.
    #[arg(long, default_value_t = 0.6)]
    plate_size_m: f64,
    /// For a particle file: the largest lump size, m (the band's floor is 1.2 times it, as for a simulated
    /// heap; default: the largest sphere's diameter).
    #[arg(long)]
    size_max_m: Option<f64>,
    /// For a CSV particle file: the columns of the centre and the radius, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "x,y,z,radius")]
    columns: Vec<String>,
    /// For a CSV particle file: the sizes are diameters, not radii.
    #[arg(long)]
    diameters: bool,
    /// Print one JSON document on stdout.
    #[arg(long)]
    json: bool,
}

impl MeasureArgs {
    /// `base` with the band flags given on the command line.
    fn band(&self, base: FitBand) -> Result<FitBand, BadInput> {
        let band = FitBand {
            low_fraction: self.band_low_fraction.unwrap_or(base.low_fraction),
            floor: self.band_low_m.unwrap_or(base.floor),
            high_fraction: self.band_high_fraction.unwrap_or(base.high_fraction),
        };
        band.check().map_err(|m| {
            BadInput(format!(
                "--band-low-fraction / --band-high-fraction / --band-low-m: {m}"
            ))
        })?;
        Ok(band)
    }
}

#[derive(Serialize)]
struct RecordingResult {
    #[serde(flatten)]
    angles: HeapAngles,
    azimuths: usize,
    frame: usize,
    time_s: f64,
    heap_height_m: Vec<f64>,
    band_m: Vec<repose::imaging::Band>,
}

/// Writes one overlay per view beside `path`: `NAME-x.png`, `NAME-z.png`.
fn write_view_overlays(
    path: &std::path::Path,
    views: &[&repose::experiment::heap::ViewMeasurement],
) -> anyhow::Result<()> {
    for v in views {
        let p = path.with_file_name(format!(
            "{}-{}.png",
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            v.view.name()
        ));
        let mut png = Vec::new();
        repose::experiment::heap::overlay_png(v)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        atomic_write(&p, &png)?;
    }
    Ok(())
}

/// Measures a frame of a recording, by default exactly as the run that wrote it did.
fn measure_recording(a: &MeasureArgs) -> anyhow::Result<i32> {
    use repose::experiment::formats::recording::Recording;
    use repose::experiment::heap::{HeapImaging, frame_spheres, measure_heap};
    let rec = Recording::read(&a.image).map_err(|e| BadInput(e.to_string()))?;
    let mut imaging = HeapImaging::of_recording(&rec.header);
    imaging.band = a.band(imaging.band)?;
    imaging.pixel_m = a.pixel_m.unwrap_or(imaging.pixel_m);
    imaging.azimuths = a.azimuths.unwrap_or(imaging.azimuths);
    imaging.check().map_err(flag_words)?;
    let n = rec.frames.len();
    let index = a.frame.unwrap_or(n.saturating_sub(1));
    let frame = rec.frames.get(index).ok_or_else(|| {
        BadInput(format!(
            "--frame = {index} is out of range (allowed: 0..{n})"
        ))
    })?;
    let heap = measure_heap(&frame_spheres(frame, &rec.header), &imaging)
        .map_err(|e| BadInput(format!("{}: {e}", a.image.display())))?;
    let paper = heap.paper_views();
    if let Some(path) = &a.overlay {
        write_view_overlays(path, &paper)?;
    }
    let result = RecordingResult {
        angles: heap.angles(),
        azimuths: heap.azimuths,
        frame: index,
        time_s: frame.time_s,
        heap_height_m: paper.iter().map(|v| v.measurement.height).collect(),
        band_m: paper.iter().map(|v| v.measurement.band).collect(),
    };
    if a.json {
        print_json(&result)?;
    } else {
        for f in &result.angles.azimuth_flanks {
            println!(
                "view {:<6} {:<5} angle {:6.2}°  r² {:.3}",
                f.view,
                format!("{:?}", f.side).to_lowercase(),
                f.angle_deg,
                f.r2
            );
        }
        let g = &result.angles;
        println!(
            "angle of repose {:.2}° (flank SD {:.2}°, {} azimuths); paper's +X/+Z views {:.2}°; frame {index} (t = {:.3} s)",
            g.angle_deg, g.flank_sd_deg, result.azimuths, g.paper_views_angle_deg, result.time_s
        );
    }
    Ok(0)
}

/// The two particle-file formats.
#[derive(Clone, Copy, PartialEq)]
enum ParticleKind {
    Dump,
    Csv,
}

/// A CSV by its extension, a dump by its first bytes (`ITEM:`).
fn particle_file_kind(path: &std::path::Path) -> Option<ParticleKind> {
    use repose::experiment::formats::particle_file::looks_like_dump;
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        return Some(ParticleKind::Csv);
    }
    let mut head = [0u8; 5];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .ok()?;
    looks_like_dump(&head[..n]).then_some(ParticleKind::Dump)
}

#[derive(Serialize)]
struct ParticleResult {
    #[serde(flatten)]
    angles: HeapAngles,
    azimuths: usize,
    spheres: usize,
    heap_height_m: Vec<f64>,
    band_m: Vec<repose::imaging::Band>,
}

/// Measures the heap in another code's particle file, as a simulated heap is measured.
fn measure_particles(a: &MeasureArgs, kind: ParticleKind) -> anyhow::Result<i32> {
    use repose::experiment::formats::particle_file::{
        CsvColumns, FileFrame, Up, read_csv, read_dump, spheres_in_frame,
    };
    use repose::experiment::heap::{HeapImaging, measure_heap};
    let name = a.image.display().to_string();
    let up =
        Up::parse(&a.up).ok_or_else(|| BadInput(format!("--up {}: allowed x, y or z", a.up)))?;
    let metres_per_unit = match a.units.as_str() {
        "m" => 1.0,
        "mm" => 0.001,
        other => return Err(BadInput(format!("--units {other}: allowed m or mm")).into()),
    };
    if !a.plate_height.is_finite() {
        return Err(BadInput(format!(
            "--plate-height = {} (allowed: a finite number)",
            a.plate_height
        ))
        .into());
    }
    if !(a.plate_size_m > 0.0 && a.plate_size_m <= 100.0) {
        return Err(BadInput(format!(
            "--plate-size-m = {} (allowed: 0 < size <= 100)",
            a.plate_size_m
        ))
        .into());
    }
    let file = std::fs::File::open(&a.image).map_err(|e| BadInput(format!("{name}: {e}")))?;
    let raw = match kind {
        ParticleKind::Dump => read_dump(std::io::BufReader::new(file), &name),
        ParticleKind::Csv => {
            let [x, y, z, r] = a.columns.as_slice() else {
                return Err(BadInput(format!(
                    "--columns {}: four names are needed (centre x, y, z and the radius or diameter)",
                    a.columns.join(",")
                ))
                .into());
            };
            let size = Some(r.clone());
            let columns = CsvColumns {
                xyz: [x.clone(), y.clone(), z.clone()],
                radius: if a.diameters { None } else { size.clone() },
                diameter: if a.diameters { size } else { None },
            };
            read_csv(file, &name, &columns)
        }
    }
    .map_err(|e| BadInput(e.to_string()))?;
    let frame = FileFrame {
        up,
        metres_per_unit,
        plate_height: a.plate_height,
    };
    let spheres = spheres_in_frame(&raw, &frame);
    if spheres.is_empty() {
        return Err(BadInput(format!(
            "{name}: no sphere has its centre above the plate (--plate-height {} along {})",
            a.plate_height, a.up
        ))
        .into());
    }
    let size_max = a
        .size_max_m
        .unwrap_or_else(|| 2.0 * spheres.iter().map(|s| s.1).fold(0.0, f64::max));
    if !(size_max > 0.0 && size_max.is_finite()) {
        return Err(BadInput(format!("--size-max-m = {size_max} (allowed: > 0)")).into());
    }
    let mut imaging = HeapImaging::default_for(a.plate_size_m, size_max);
    imaging.band = a.band(imaging.band)?;
    imaging.pixel_m = a.pixel_m.unwrap_or(imaging.pixel_m);
    imaging.azimuths = a.azimuths.unwrap_or(imaging.azimuths);
    imaging.check().map_err(flag_words)?;
    let heap = measure_heap(&spheres, &imaging).map_err(|e| BadInput(format!("{name}: {e}")))?;
    let paper = heap.paper_views();
    if let Some(path) = &a.overlay {
        write_view_overlays(path, &paper)?;
    }
    let result = ParticleResult {
        angles: heap.angles(),
        azimuths: heap.azimuths,
        spheres: spheres.len(),
        heap_height_m: paper.iter().map(|v| v.measurement.height).collect(),
        band_m: paper.iter().map(|v| v.measurement.band).collect(),
    };
    if a.json {
        print_json(&result)?;
    } else {
        let g = &result.angles;
        println!(
            "angle of repose {:.2}° (flank SD {:.2}°, {} azimuths); the paper's +X/+Z views {:.2}°; {} spheres above the plate",
            g.angle_deg, g.flank_sd_deg, result.azimuths, g.paper_views_angle_deg, result.spheres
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
    let is_recording = std::fs::File::open(&a.image)
        .and_then(|mut f| {
            let mut magic = [0u8; 8];
            std::io::Read::read_exact(&mut f, &mut magic).map(|_| magic)
        })
        .is_ok_and(|m| &m == b"REPOSREC");
    if is_recording {
        return measure_recording(&a);
    }
    if let Some(kind) = particle_file_kind(&a.image) {
        return measure_particles(&a, kind);
    }
    let gray = load_gray(&a.image).map_err(|e| match e {
        ImagingError::Unreadable { .. } | ImagingError::TooLarge { .. } => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => other.into(),
    })?;
    if a.band_low_m.is_some() || a.pixel_m.is_some() || a.azimuths.is_some() || a.frame.is_some() {
        return Err(BadInput(
            "--band-low-m, --pixel-m, --azimuths and --frame apply to recordings (.rpr), not to photographs".into(),
        )
        .into());
    }
    let options = PhotoOptions {
        band: a.band(FitBand::default())?,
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

/// An imaging limit in the words of this subcommand's flags.
fn flag_words(e: repose::experiment::heap::ImagingLimit) -> anyhow::Error {
    use repose::experiment::heap::{ImagingLimit, MAX_AZIMUTHS, MAX_PIXEL_M};
    BadInput(match e {
        ImagingLimit::Pixel(v) => format!("--pixel-m = {v} (allowed: 0 < p <= {MAX_PIXEL_M})"),
        ImagingLimit::Azimuths(n) => format!("--azimuths = {n} (allowed: 1..={MAX_AZIMUTHS})"),
        ImagingLimit::Band(m) => m,
    })
    .into()
}
