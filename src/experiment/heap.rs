//! Imaging the simulated heap: silhouettes from +X and +Z, flank fits, overlays.

use glam::DVec3;
use serde::Serialize;

use super::preset::Preset;
use crate::dem::World;
use crate::imaging::profile::{Frame, measure_binary};
use crate::imaging::silhouette::{Silhouette, View};
use crate::imaging::{Band, HeapMeasurement, ImagingError, overlay};

/// One view of the heap, measured.
pub struct ViewMeasurement {
    /// The view.
    pub view: View,
    /// Its silhouette.
    pub silhouette: Silhouette,
    /// The measurement (lengths in m).
    pub measurement: HeapMeasurement,
}

/// A flank in the run's JSON.
#[derive(Clone, Debug, Serialize)]
pub struct FlankRecord {
    /// "x" or "z".
    pub view: &'static str,
    /// "left" or "right".
    pub side: crate::imaging::Side,
    /// Slope of height against horizontal position.
    pub slope: f64,
    /// Angle, degrees.
    pub angle_deg: f64,
    /// R² of the fit.
    pub r2: f64,
}

/// Sphere centres and radii of the active bodies.
pub fn heap_spheres(world: &World) -> Vec<(DVec3, f64)> {
    (0..world.spheres.pos.len())
        .filter(|&s| world.bodies.active[world.spheres.body[s] as usize])
        .map(|s| (world.spheres.pos[s], world.spheres.radius_m[s]))
        .collect()
}

/// Measures both views of spheres (centre, radius) above the plate with a pixel size and a band rule.
pub fn measure_spheres(
    spheres: &[(DVec3, f64)],
    pixel_m: f64,
    half_width_m: f64,
    band_of: &dyn Fn(f64) -> Band,
) -> Result<Vec<ViewMeasurement>, ImagingError> {
    [View::X, View::Z]
        .into_iter()
        .map(|view| {
            let silhouette = Silhouette::of_spheres(spheres, view, pixel_m, half_width_m);
            let measurement = measure_binary(&silhouette.image, frame(&silhouette), band_of)?;
            Ok(ViewMeasurement {
                view,
                silhouette,
                measurement,
            })
        })
        .collect()
}

/// Measures both views with the preset's imaging settings and band rule.
pub fn measure_views(
    spheres: &[(DVec3, f64)],
    preset: &Preset,
) -> Result<Vec<ViewMeasurement>, ImagingError> {
    let band_of = |h: f64| Band {
        low: preset.band_low_m(h),
        high: preset.imaging.band_high_fraction * h,
    };
    measure_spheres(
        spheres,
        preset.imaging.pixel_m,
        0.5 * preset.plate.size_m,
        &band_of,
    )
}

/// The metric frame of a silhouette.
pub fn frame(s: &Silhouette) -> Frame {
    Frame {
        u0: s.u0_m,
        scale: s.pixel_m,
        base_row: s.image.height() - 1,
    }
}

/// The overlay of one view, cropped to the heap with a margin of a tenth of its width.
pub fn overlay_png(v: &ViewMeasurement) -> image::RgbImage {
    let px = v.silhouette.pixel_m;
    let (lo, hi) = v
        .measurement
        .profile
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.0), a.1.max(p.0))
        });
    let margin = 0.1 * (hi - lo);
    let width = v.silhouette.image.width();
    let c0 = (((lo - margin - v.silhouette.u0_m) / px).floor().max(0.0) as u32)
        .min(width.saturating_sub(1));
    let c1 = (((hi + margin - v.silhouette.u0_m) / px).ceil().max(0.0) as u32).min(width);
    let cropped = image::imageops::crop_imm(
        &v.silhouette.image,
        c0,
        0,
        c1.saturating_sub(c0).max(1),
        v.silhouette.image.height(),
    )
    .to_image();
    let mut f = frame(&v.silhouette);
    f.u0 += c0 as f64 * px;
    overlay::draw(&cropped, f, &v.measurement)
}

/// Flatten the views into the JSON flank list.
pub fn flank_records(views: &[ViewMeasurement]) -> Vec<FlankRecord> {
    views
        .iter()
        .flat_map(|v| {
            v.measurement.flanks.iter().map(|f| FlankRecord {
                view: v.view.name(),
                side: f.side,
                slope: f.slope,
                angle_deg: f.angle_deg,
                r2: f.r2,
            })
        })
        .collect()
}

/// Measures both views of a recorded frame with an explicit band rule and pixel size.
pub fn measure_recorded_frame(
    frame: &super::recording::Frame,
    header: &super::recording::Header,
    pixel_m: f64,
    band_of: &dyn Fn(f64) -> Band,
) -> Result<Vec<ViewMeasurement>, ImagingError> {
    let spheres: Vec<(DVec3, f64)> = frame
        .spheres(header)
        .iter()
        .map(|(p, r)| (p.as_dvec3(), f64::from(*r)))
        .collect();
    measure_spheres(&spheres, pixel_m, 0.5 * header.plate_size_m, band_of)
}
