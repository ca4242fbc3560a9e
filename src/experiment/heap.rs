//! Imaging the simulated heap: silhouettes from +X and +Z, flank fits, overlays.

use glam::DVec3;
use serde::Serialize;

use crate::dem::World;
use crate::experiment::formats::recording::Header;
use crate::experiment::preset::Preset;
use crate::imaging::profile::{Frame, measure_binary};
use crate::imaging::silhouette::{Silhouette, View};
use crate::imaging::{FitBand, HeapMeasurement, ImagingError, overlay};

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
    /// "x", "z" (the paper's views) or "a<azimuth>".
    pub view: String,
    /// Azimuth of the view, degrees.
    pub azimuth_deg: f64,
    /// "left" or "right".
    pub side: crate::imaging::Side,
    /// Slope of height against horizontal position.
    pub slope: f64,
    /// Angle, degrees.
    pub angle_deg: f64,
    /// R² of the fit.
    pub r2: f64,
}

/// The default silhouette pixel, m: 0.5 mm, a fiftieth of the paper's 24–26 mm lumps.
pub const DEFAULT_PIXEL_M: f64 = 0.0005;
/// The largest silhouette pixel any heap is imaged with, m (a preset asks for more: at most a quarter
/// of its smallest lump, `imaging.pixel_m`).
pub const MAX_PIXEL_M: f64 = 0.01;
/// The default number of azimuths (views over 180°).
pub const DEFAULT_AZIMUTHS: usize = 8;
/// The most azimuths a heap is imaged from (2° apart).
pub const MAX_AZIMUTHS: usize = 90;

/// Imaging settings out of their limits ([`HeapImaging::check`]); each shell words the setting its own
/// way (a flag, a preset key, a recording's header).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImagingLimit {
    /// The pixel size, m.
    #[error("pixel size {0} m is out of range (allowed: 0 < pixel <= {MAX_PIXEL_M} m)")]
    Pixel(f64),
    /// The number of azimuths.
    #[error("{0} azimuths is out of range (allowed: 1..={MAX_AZIMUTHS})")]
    Azimuths(usize),
    /// The fit band, in words.
    #[error("{0}")]
    Band(String),
}

impl ImagingLimit {
    /// Whether a pixel size is allowed, m.
    pub fn pixel_allowed(pixel_m: f64) -> bool {
        pixel_m > 0.0 && pixel_m <= MAX_PIXEL_M
    }

    /// Whether a number of azimuths is allowed.
    pub fn azimuths_allowed(azimuths: usize) -> bool {
        (1..=MAX_AZIMUTHS).contains(&azimuths)
    }
}

/// How a simulated heap is imaged: pixel size, extent, band rule and number of azimuths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeapImaging {
    /// Pixel size, m.
    pub pixel_m: f64,
    /// Half the horizontal extent of every silhouette (the plate's half side), m.
    pub half_width_m: f64,
    /// The fit-band rule, m.
    pub band: FitBand,
    /// Views evenly spaced over 180° of azimuth.
    pub azimuths: usize,
}

impl HeapImaging {
    /// The default imaging of spheres on a plate of side `plate_size_m` whose largest lump is
    /// `size_max_m`: the default pixel and azimuths, the default band above the lumps.
    pub fn default_for(plate_size_m: f64, size_max_m: f64) -> Self {
        Self {
            pixel_m: DEFAULT_PIXEL_M,
            half_width_m: 0.5 * plate_size_m,
            band: FitBand::above_lumps(size_max_m),
            azimuths: DEFAULT_AZIMUTHS,
        }
    }

    /// The one check of imaging settings, wherever they come from: a pixel in 0 < p <= 0.01 m, 1 to 90
    /// azimuths, a valid band.
    pub fn check(&self) -> Result<(), ImagingLimit> {
        check_limits(self.pixel_m, self.azimuths, &self.band)
    }

    /// The imaging a preset asks for.
    pub fn of_preset(preset: &Preset) -> Self {
        Self {
            pixel_m: preset.imaging.pixel_m,
            half_width_m: 0.5 * preset.plate.size_m,
            band: preset.fit_band(),
            azimuths: preset.imaging.azimuths,
        }
    }

    /// The imaging of the run that wrote a recording.
    pub fn of_recording(header: &Header) -> Self {
        Self {
            pixel_m: header.imaging.pixel_m,
            half_width_m: 0.5 * header.plate_size_m,
            band: header.imaging.band,
            azimuths: header.imaging.azimuths as usize,
        }
    }
}

/// [`HeapImaging::check`] of the settings alone (a recording's header holds no extent).
pub fn check_limits(pixel_m: f64, azimuths: usize, band: &FitBand) -> Result<(), ImagingLimit> {
    if !ImagingLimit::pixel_allowed(pixel_m) {
        return Err(ImagingLimit::Pixel(pixel_m));
    }
    if !ImagingLimit::azimuths_allowed(azimuths) {
        return Err(ImagingLimit::Azimuths(azimuths));
    }
    band.check().map_err(ImagingLimit::Band)
}

/// Every view of one heap: the azimuths first, then the paper's views where the azimuths miss them.
pub struct HeapViews {
    /// The measured views.
    pub views: Vec<ViewMeasurement>,
    /// How many of `views` are the evenly spaced azimuths (those measured).
    pub azimuths: usize,
    /// Azimuths that could not be measured (a flank with too few points in the band), with the reason;
    /// they are left out of the mean. The paper's two views are never left out: the heap then fails.
    pub skipped: Vec<SkippedView>,
}

/// An azimuth left out of a heap's angle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkippedView {
    /// Azimuth, degrees.
    pub azimuth_deg: f64,
    /// Why.
    pub reason: String,
}

/// The angle of a heap from its views (all angles in degrees).
#[derive(Clone, Debug, Serialize)]
pub struct HeapAngles {
    /// Mean of every flank of every azimuth: the headline angle.
    pub angle_deg: f64,
    /// Standard deviation of those flanks (within-heap scatter).
    pub flank_sd_deg: f64,
    /// flank_sd_deg / √(flanks). Neighbouring views share lumps, so this understates the uncertainty of
    /// the heap's own angle; the scatter between heaps is what replicates measure.
    pub angle_sem_deg: f64,
    /// Mean of the four flanks of the paper's two views (+X, +Z).
    pub paper_views_angle_deg: f64,
    /// The four flanks of the paper's views: x left, x right, z left, z right.
    pub paper_flanks: Vec<FlankRecord>,
    /// Every flank of every azimuth.
    pub azimuth_flanks: Vec<FlankRecord>,
    /// Azimuths left out.
    pub skipped_views: Vec<SkippedView>,
}

impl HeapViews {
    /// The paper's +X and +Z views, in that order.
    pub fn paper_views(&self) -> Vec<&ViewMeasurement> {
        [View::X, View::Z]
            .into_iter()
            .filter_map(|want| self.views.iter().find(|v| v.view == want))
            .collect()
    }

    /// Mean, scatter and flanks.
    pub fn angles(&self) -> HeapAngles {
        let azimuth_flanks = flank_records(&self.views[..self.azimuths.min(self.views.len())]);
        let paper: Vec<&ViewMeasurement> = self.paper_views();
        let paper_flanks: Vec<FlankRecord> = paper.iter().flat_map(|v| view_flanks(v)).collect();
        let angles: Vec<f64> = azimuth_flanks.iter().map(|f| f.angle_deg).collect();
        let n = angles.len().max(1) as f64;
        let mean = angles.iter().sum::<f64>() / n;
        let sd = if angles.len() > 1 {
            (angles.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let paper_mean = paper_flanks.iter().map(|f| f.angle_deg).sum::<f64>()
            / paper_flanks.len().max(1) as f64;
        HeapAngles {
            angle_deg: mean,
            flank_sd_deg: sd,
            angle_sem_deg: sd / n.sqrt(),
            paper_views_angle_deg: paper_mean,
            paper_flanks,
            azimuth_flanks,
            skipped_views: self.skipped.clone(),
        }
    }
}

/// Sphere centres and radii of the active bodies.
pub fn heap_spheres(world: &World) -> Vec<(DVec3, f64)> {
    let (spheres, bodies) = (world.spheres(), world.bodies());
    (0..spheres.pos.len())
        .filter(|&s| bodies.active[spheres.body[s] as usize])
        .map(|s| (spheres.pos[s], spheres.radius_m[s]))
        .collect()
}

/// Measures one view of spheres (centre, radius) above the plate.
pub fn measure_view(
    spheres: &[(DVec3, f64)],
    view: View,
    imaging: &HeapImaging,
) -> Result<ViewMeasurement, ImagingError> {
    let silhouette = Silhouette::of_spheres(spheres, view, imaging.pixel_m, imaging.half_width_m);
    let measurement = measure_binary(&silhouette.image, frame(&silhouette), |h| {
        imaging.band.band(h)
    })
    .map_err(|e| ImagingError::NoHeap(format!("view {}: {e}", view.name())))?;
    Ok(ViewMeasurement {
        view,
        silhouette,
        measurement,
    })
}

/// Measures a heap of spheres from every azimuth of `imaging` and from the paper's two views.
pub fn measure_heap(
    spheres: &[(DVec3, f64)],
    imaging: &HeapImaging,
) -> Result<HeapViews, ImagingError> {
    let mut wanted: Vec<View> = (0..imaging.azimuths)
        .map(|k| View::of_n(k, imaging.azimuths))
        .collect();
    for paper in [View::X, View::Z] {
        if !wanted.contains(&paper) {
            wanted.push(paper);
        }
    }
    let mut views = Vec::new();
    let mut skipped = Vec::new();
    let mut measured_azimuths = 0;
    for (k, view) in wanted.into_iter().enumerate() {
        match measure_view(spheres, view, imaging) {
            Ok(v) => {
                views.push(v);
                if k < imaging.azimuths {
                    measured_azimuths += 1;
                }
            }
            Err(e) if !view.is_paper_view() => skipped.push(SkippedView {
                azimuth_deg: view.azimuth_deg(),
                reason: e.to_string(),
            }),
            Err(e) => return Err(e),
        }
    }
    Ok(HeapViews {
        views,
        azimuths: measured_azimuths,
        skipped,
    })
}

/// The heap's upper boundary seen from `view`, as (across, up) in m with the apex at 0 across: what
/// the app overlays to compare the heaps of several runs. None when the view finds no heap.
pub fn apex_profile(
    spheres: &[(DVec3, f64)],
    view: View,
    imaging: &HeapImaging,
) -> Option<Vec<(f64, f64)>> {
    let v = measure_view(spheres, view, imaging).ok()?;
    let apex = v.measurement.apex;
    Some(
        v.measurement
            .profile
            .iter()
            .map(|&(u, h)| (u - apex, h))
            .collect(),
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
    let (cropped, f) = cropped_to_heap(v);
    overlay::draw(&cropped, f, &v.measurement)
}

/// [`overlay_png`] without the angles written on it, for the app, which writes them as text.
pub fn overlay_unlabelled(v: &ViewMeasurement) -> image::RgbImage {
    let (cropped, f) = cropped_to_heap(v);
    overlay::draw_unlabelled(&cropped, f, &v.measurement)
}

/// The silhouette cropped to the heap with a margin of a tenth of its width, and its frame.
fn cropped_to_heap(v: &ViewMeasurement) -> (image::GrayImage, Frame) {
    let px = v.silhouette.pixel_m;
    let (lo, hi) = overlay::profile_extent(&v.measurement);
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
    (cropped, f)
}

/// The flanks of one view.
fn view_flanks(v: &ViewMeasurement) -> Vec<FlankRecord> {
    v.measurement
        .flanks
        .iter()
        .map(|f| FlankRecord {
            view: v.view.name(),
            azimuth_deg: v.view.azimuth_deg(),
            side: f.side,
            slope: f.slope,
            angle_deg: f.angle_deg,
            r2: f.r2,
        })
        .collect()
}

/// Flatten the views into the JSON flank list.
pub fn flank_records(views: &[ViewMeasurement]) -> Vec<FlankRecord> {
    views.iter().flat_map(view_flanks).collect()
}

/// The spheres of a recorded frame, as the heap measurement reads them.
pub fn frame_spheres(
    frame: &crate::experiment::formats::recording::Frame,
    header: &crate::experiment::formats::recording::Header,
) -> Vec<(DVec3, f64)> {
    frame
        .spheres(header)
        .iter()
        .map(|(p, r)| (p.as_dvec3(), f64::from(*r)))
        .collect()
}
