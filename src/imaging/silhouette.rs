//! Orthographic silhouettes of a heap of spheres.

use glam::DVec3;
use image::{GrayImage, Luma};
use serde::Serialize;

/// A view direction. Repose's vertical is +z. The paper images the heap "from +X and +Z" in EDEM, whose
/// vertical is Y, i.e. from two perpendicular horizontal directions; Repose keeps those names: view `x`
/// looks from +X (image axis: world y), view `z` looks from the second horizontal axis (image axis: world x).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum View {
    /// From +X: horizontal image axis is world y.
    X,
    /// From +Y (the paper's +Z): horizontal image axis is world x.
    Z,
}

impl View {
    /// The horizontal image coordinate of a world point, m.
    pub fn horizontal(self, p: DVec3) -> f64 {
        match self {
            View::X => p.y,
            View::Z => p.x,
        }
    }

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            View::X => "x",
            View::Z => "z",
        }
    }
}

/// A binary silhouette with its metric frame: pixel (col, row) covers horizontal
/// [u0 + col·px, u0 + (col+1)·px) and height [(rows − 1 − row)·px, (rows − row)·px) above the base z = 0.
#[derive(Clone, Debug)]
pub struct Silhouette {
    /// 255 inside the heap, 0 outside; the last row is the base.
    pub image: GrayImage,
    /// Horizontal position of the left edge of column 0, m.
    pub u0_m: f64,
    /// Pixel size, m.
    pub pixel_m: f64,
    /// The view.
    pub view: View,
}

impl Silhouette {
    /// Rasterises spheres (centre, radius) above z = 0 seen along `view`; a pixel is set when its centre lies
    /// inside a projected disc. `half_width_m` bounds the horizontal extent (the plate's half size).
    pub fn of_spheres(
        spheres: &[(DVec3, f64)],
        view: View,
        pixel_m: f64,
        half_width_m: f64,
    ) -> Self {
        let top = spheres.iter().map(|(c, r)| c.z + r).fold(pixel_m, f64::max);
        let cols = ((2.0 * half_width_m / pixel_m).ceil() as u32).max(1);
        // 30 % headroom above the apex leaves room for the overlay's labels.
        let rows = ((1.3 * top / pixel_m).ceil() as u32).max(1) + 1;
        let u0 = -half_width_m;
        let mut image = GrayImage::new(cols, rows);
        for (c, r) in spheres {
            let (u, z) = (view.horizontal(*c), c.z);
            let row_of = |h: f64| rows as f64 - 1.0 - (h / pixel_m).floor();
            let r_lo = row_of(z + r).max(0.0) as u32;
            let r_hi = row_of((z - r).max(0.0)).min(rows as f64 - 1.0).max(0.0) as u32;
            for row in r_lo..=r_hi {
                let h = (rows - 1 - row) as f64 * pixel_m + 0.5 * pixel_m;
                let dz = h - z;
                let half = r * r - dz * dz;
                if half <= 0.0 {
                    continue;
                }
                let half = half.sqrt();
                let c_lo = (((u - half - u0) / pixel_m - 0.5).ceil()).max(0.0) as u32;
                let c_hi = (((u + half - u0) / pixel_m - 0.5).floor()).min(cols as f64 - 1.0);
                if c_hi < 0.0 {
                    continue;
                }
                for col in c_lo..=(c_hi as u32) {
                    image.put_pixel(col, row, Luma([255]));
                }
            }
        }
        Self {
            image,
            u0_m: u0,
            pixel_m,
            view,
        }
    }
}
