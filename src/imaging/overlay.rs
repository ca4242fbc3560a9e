//! Overlay pictures: silhouette, boundary, fit band, fitted lines, and the angles written on the image.

use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{draw_filled_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;

use super::profile::Frame;
use super::{HeapMeasurement, Side};

const BOUNDARY: Rgb<u8> = Rgb([255, 200, 0]);
const BAND: Rgb<u8> = Rgb([0, 190, 255]);
const FIT: Rgb<u8> = Rgb([230, 30, 30]);
const TEXT: Rgb<u8> = Rgb([255, 255, 255]);

/// Draws the measurement over `base` (the silhouette or the photo, as grey).
pub fn draw(base: &GrayImage, frame: Frame, m: &HeapMeasurement) -> RgbImage {
    let mut img = RgbImage::from_fn(base.width(), base.height(), |x, y| {
        let v = base.get_pixel(x, y).0[0] / 2 + 40;
        Rgb([v, v, v])
    });
    let to_px = |u: f64, h: f64| -> (f32, f32) {
        (
            ((u - frame.u0) / frame.scale - 0.5) as f32,
            (frame.base_row as f64 + 0.5 - h / frame.scale) as f32,
        )
    };
    for &(u, h) in &m.profile {
        let (x, y) = to_px(u, h);
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, BOUNDARY);
        }
    }
    let (u_min, u_max) = m
        .profile
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.0), a.1.max(p.0))
        });
    for h in [m.band.low, m.band.high] {
        draw_line_segment_mut(&mut img, to_px(u_min, h), to_px(u_max, h), BAND);
    }
    for f in &m.flanks {
        // Draw the fitted line across the band: u = (h − c)/k at both band edges.
        if f.slope == 0.0 {
            continue;
        }
        let ends = [m.band.low, m.band.high].map(|h| to_px((h - f.intercept) / f.slope, h));
        draw_line_segment_mut(&mut img, ends[0], ends[1], FIT);
        let label = format!("{:.2}", f.angle_deg);
        let scale = (img.height() / 60).clamp(2, 6);
        let x = if f.side == Side::Left {
            4
        } else {
            img.width().saturating_sub(4 + text_width(&label, scale))
        };
        draw_text(&mut img, x, 4, scale, &label);
    }
    let mean = format!("{:.2}", m.angle_deg);
    let scale = (img.height() / 40).clamp(2, 8);
    let x = (img.width() / 2).saturating_sub(text_width(&mean, scale) / 2);
    draw_text(&mut img, x, 4, scale, &mean);
    img
}

/// 3 x 5 bitmaps of the characters the overlay writes (digits, '.', '-'), one row per 3 bits.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        _ => [0; 5],
    }
}

fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * 4 * scale
}

fn draw_text(img: &mut RgbImage, x0: u32, y0: u32, scale: u32, text: &str) {
    for (k, c) in text.chars().enumerate() {
        let g = glyph(c);
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    let x = x0 + (k as u32 * 4 + col) * scale;
                    let y = y0 + row as u32 * scale;
                    if x + scale <= img.width() && y + scale <= img.height() {
                        draw_filled_rect_mut(
                            img,
                            Rect::at(x as i32, y as i32).of_size(scale, scale),
                            TEXT,
                        );
                    }
                }
            }
        }
    }
}
