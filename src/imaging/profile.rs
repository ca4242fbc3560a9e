//! From a binary image to flank fits: blob on the base, outer contour, upper profile, apex split, fits.

use image::{GrayImage, Luma};
use imageproc::contours::{BorderType, find_contours};
use imageproc::region_labelling::{Connectivity, connected_components};

use super::fit::fit_line;
use super::{Band, FlankFit, HeapMeasurement, ImagingError, Side};

/// How image pixels map to lengths: column x is at horizontal u0 + (x + ½)·scale, row y at height
/// (base_row − y + ½)·scale above the base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Horizontal position of the left edge of column 0.
    pub u0: f64,
    /// Length per pixel (1 for plain pixel units).
    pub scale: f64,
    /// The lowest row of the heap (the row resting on the base).
    pub base_row: u32,
}

impl Frame {
    /// Horizontal position of column `x`.
    pub fn u(&self, x: u32) -> f64 {
        self.u0 + (x as f64 + 0.5) * self.scale
    }

    /// Height of row `y` above the base.
    pub fn h(&self, y: u32) -> f64 {
        (self.base_row as f64 - y as f64 + 0.5) * self.scale
    }
}

/// The largest 8-connected blob of `binary` (255 = heap) that reaches the base row (within two rows).
pub fn heap_blob(binary: &GrayImage, base_row: u32) -> Result<GrayImage, ImagingError> {
    let labels = connected_components(binary, Connectivity::Eight, Luma([0u8]));
    let max_label = labels.pixels().map(|p| p.0[0]).max().unwrap_or(0) as usize;
    let mut size = vec![0usize; max_label + 1];
    let mut on_base = vec![false; max_label + 1];
    for (_, y, p) in labels.enumerate_pixels() {
        let l = p.0[0] as usize;
        if l > 0 {
            size[l] += 1;
            if y + 2 >= base_row && y <= base_row {
                on_base[l] = true;
            }
        }
    }
    let best = (1..=max_label)
        .filter(|&l| on_base[l])
        .max_by_key(|&l| (size[l], std::cmp::Reverse(l)));
    let Some(best) = best else {
        return Err(ImagingError::NoHeap(
            "no blob stands on the base line".into(),
        ));
    };
    let mut blob = GrayImage::new(binary.width(), binary.height());
    for (x, y, p) in labels.enumerate_pixels() {
        if p.0[0] as usize == best {
            blob.put_pixel(x, y, Luma([255]));
        }
    }
    Ok(blob)
}

/// The upper profile of a blob from its outer contour: for each column, the top-most contour point.
pub fn upper_profile(blob: &GrayImage) -> Vec<(u32, u32)> {
    let mut top = vec![u32::MAX; blob.width() as usize];
    for contour in find_contours::<u32>(blob)
        .iter()
        .filter(|c| c.border_type == BorderType::Outer)
    {
        for p in &contour.points {
            let t = &mut top[p.x as usize];
            *t = (*t).min(p.y);
        }
    }
    top.iter()
        .enumerate()
        .filter(|(_, y)| **y != u32::MAX)
        .map(|(x, y)| (x as u32, *y))
        .collect()
}

/// Measures a heap in a binary image: `band_of` turns the heap height into the fit band.
pub fn measure_binary(
    binary: &GrayImage,
    frame: Frame,
    band_of: impl Fn(f64) -> Band,
) -> Result<HeapMeasurement, ImagingError> {
    let blob = heap_blob(binary, frame.base_row)?;
    let columns = upper_profile(&blob);
    let profile: Vec<(f64, f64)> = columns
        .iter()
        .map(|&(x, y)| (frame.u(x), frame.h(y)))
        .collect();
    let height = profile
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max)
        + 0.5 * frame.scale;
    if !height.is_finite() || height <= 0.0 {
        return Err(ImagingError::NoHeap(
            "the heap has no height above the base".into(),
        ));
    }
    let tops: Vec<f64> = profile
        .iter()
        .filter(|p| p.1 + 0.5 * frame.scale >= height)
        .map(|p| p.0)
        .collect();
    let apex = tops.iter().sum::<f64>() / tops.len() as f64;
    let band = band_of(height);
    let mut flanks = Vec::new();
    for side in [Side::Left, Side::Right] {
        let points: Vec<(f64, f64)> = profile
            .iter()
            .copied()
            .filter(|&(u, h)| {
                (if side == Side::Left {
                    u < apex
                } else {
                    u > apex
                }) && h >= band.low
                    && h <= band.high
            })
            .collect();
        let fit = fit_line(&points).ok_or_else(|| {
            ImagingError::NoHeap(format!(
                "the {} flank has {} profile points in the band {:.4}..{:.4} (heap height {:.4}); widen the band",
                if side == Side::Left { "left" } else { "right" },
                points.len(),
                band.low,
                band.high,
                height
            ))
        })?;
        flanks.push(FlankFit {
            side,
            slope: fit.slope,
            intercept: fit.intercept,
            angle_deg: fit.slope.abs().atan().to_degrees(),
            r2: fit.r2,
            points: points.len(),
        });
    }
    let angle_deg = flanks.iter().map(|f| f.angle_deg).sum::<f64>() / flanks.len() as f64;
    Ok(HeapMeasurement {
        flanks,
        angle_deg,
        height,
        apex,
        band,
        profile,
    })
}
