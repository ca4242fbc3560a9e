//! Overlay pictures: silhouette, boundary, fit band, fitted lines, and the angles written on the image.

use ab_glyph::{FontRef, PxScale};
use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{draw_filled_rect_mut, draw_line_segment_mut, draw_text_mut, text_size};
use imageproc::rect::Rect;

use super::profile::Frame;
use super::{FlankFit, HeapMeasurement, Side};

const BOUNDARY: Rgb<u8> = Rgb([255, 200, 0]);
/// The fit band's lines (also drawn over the app's pictures, so one colour means the band everywhere).
pub const BAND: Rgb<u8> = Rgb([0, 190, 255]);
const FIT: Rgb<u8> = Rgb([230, 30, 30]);
const TEXT: Rgb<u8> = Rgb([255, 255, 255]);
const BACKDROP: Rgb<u8> = Rgb([20, 20, 20]);

/// Draws the measurement over `base` (the silhouette or the photo, as grey) with the angles written on
/// it: each flank's at its top corner, their mean at the top centre (a saved overlay).
pub fn draw(base: &GrayImage, frame: Frame, m: &HeapMeasurement) -> RgbImage {
    let mut img = draw_unlabelled(base, frame, m);
    let Some(font) = label_font() else {
        return img;
    };
    let size = (img.height() as f32 / 14.0).clamp(12.0, 40.0);
    for f in &m.flanks {
        let label = format!("{:.2}°", f.angle_deg);
        let (w, _) = text_size(PxScale::from(size), &font, &label);
        let x = if f.side == Side::Left {
            4
        } else {
            img.width().saturating_sub(4 + w)
        };
        write_label(&mut img, &font, size, (x, 4), &label);
    }
    let mean = format!("θ {:.2}°", m.angle_deg);
    let big = 1.3 * size;
    let (w, _) = text_size(PxScale::from(big), &font, &mean);
    let x = (img.width() / 2).saturating_sub(w / 2);
    write_label(&mut img, &font, big, (x, 4), &mean);
    img
}

/// [`draw`] without the angles, for a caller that writes them as text of its own (the app).
pub fn draw_unlabelled(base: &GrayImage, frame: Frame, m: &HeapMeasurement) -> RgbImage {
    let mut img = RgbImage::from_fn(base.width(), base.height(), |x, y| {
        let v = base.get_pixel(x, y).0[0] / 2 + 40;
        Rgb([v, v, v])
    });
    for &(u, h) in &m.profile {
        let (x, y) = frame_px(frame, u, h);
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, BOUNDARY);
        }
    }
    let (u_min, u_max) = profile_extent(m);
    for h in [m.band.low, m.band.high] {
        draw_line_segment_mut(
            &mut img,
            frame_px(frame, u_min, h),
            frame_px(frame, u_max, h),
            BAND,
        );
    }
    for f in &m.flanks {
        if let Some([a, b]) = fit_segment(m, f) {
            draw_line_segment_mut(
                &mut img,
                frame_px(frame, a.0, a.1),
                frame_px(frame, b.0, b.1),
                FIT,
            );
        }
    }
    img
}

/// The pixel (column, row) of a point `u` across and `h` up, in the frame's units.
pub fn frame_px(frame: Frame, u: f64, h: f64) -> (f32, f32) {
    (
        ((u - frame.u0) / frame.scale - 0.5) as f32,
        (frame.base_row as f64 + 0.5 - h / frame.scale) as f32,
    )
}

/// The part of a flank's fitted line h = c + k u that is drawn, as (u, h) ends: across the band, but
/// no further out than the flank's side of the profile (a nearly flat fit would otherwise run far off
/// the picture); none for a flat line.
pub fn fit_segment(m: &HeapMeasurement, f: &FlankFit) -> Option<[(f64, f64); 2]> {
    if f.slope == 0.0 || !f.slope.is_finite() {
        return None;
    }
    let (u_min, u_max) = profile_extent(m);
    let (lo, hi) = match f.side {
        Side::Left => (u_min, m.apex.max(u_min)),
        Side::Right => (m.apex.min(u_max), u_max),
    };
    let end = |h: f64| {
        let u = ((h - f.intercept) / f.slope).clamp(lo, hi);
        (u, f.intercept + f.slope * u)
    };
    Some([end(m.band.low), end(m.band.high)])
}

/// The horizontal extent of the measured profile (leftmost, rightmost column position).
pub fn profile_extent(m: &HeapMeasurement) -> (f64, f64) {
    m.profile
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.0), a.1.max(p.0))
        })
}

/// The font of the written angles: egui's monospace (Hack), built into the binary.
fn label_font() -> Option<FontRef<'static>> {
    FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR).ok()
}

/// Writes `text` at `at` (top left, pixels) on a dark backdrop, so it reads over any part of the picture.
fn write_label(img: &mut RgbImage, font: &FontRef<'_>, size: f32, at: (u32, u32), text: &str) {
    let scale = PxScale::from(size);
    let (w, h) = text_size(scale, font, text);
    let pad = (size / 6.0).ceil() as u32;
    draw_filled_rect_mut(
        img,
        Rect::at(
            at.0.saturating_sub(pad) as i32,
            at.1.saturating_sub(pad) as i32,
        )
        .of_size(w + 2 * pad, h + 2 * pad),
        BACKDROP,
    );
    draw_text_mut(img, TEXT, at.0 as i32, at.1 as i32, scale, font, text);
}
