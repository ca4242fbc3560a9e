//! Renders the last frame of a lift's recording as a side photograph would show the heap: dark,
//! shaded lumps seen from +X against a light wall, on a steel plate, with sensor noise and a slight blur.
//! It makes the Photo view's sample (`assets/samples/simulated-heap.png`), which stands in for a real
//! photograph and is labelled as rendered wherever the app shows it.
//!
//!   cargo run --release --example sample_photo -- RUN_DIR/recording.rpr OUT.png

use std::path::PathBuf;

use image::{GrayImage, Luma};
use repose::experiment::formats::recording::Recording;
use repose::rng::SeededRng;

/// Pixel size, m.
const PIXEL_M: f64 = 0.0006;
/// Half the picture's width about the heap's axis, m.
const HALF_WIDTH_M: f64 = 0.25;
/// Height of the picture above the plate's top, m, and the plate's thickness shown below it.
const HEIGHT_M: f64 = 0.16;
const PLATE_M: f64 = 0.012;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args_os().skip(1);
    let (Some(input), Some(output)) = (args.next(), args.next()) else {
        return Err("usage: sample_photo RECORDING OUT.png".into());
    };
    let recording = Recording::read(&PathBuf::from(input))?;
    let frame = recording
        .frames
        .last()
        .ok_or("the recording has no frame")?;
    let spheres = frame.spheres(&recording.header);
    let cols = (2.0 * HALF_WIDTH_M / PIXEL_M).round() as u32;
    let rows = ((HEIGHT_M + PLATE_M) / PIXEL_M).round() as u32;
    let plate_row = (HEIGHT_M / PIXEL_M).round() as u32;
    // The wall: light, a little darker towards the top; the plate: a grey steel band.
    let mut img = GrayImage::from_fn(cols, rows, |_, y| {
        if y >= plate_row {
            Luma([150])
        } else {
            Luma([(196.0 + 20.0 * f64::from(y) / f64::from(plate_row)) as u8])
        }
    });
    let mut depth = vec![f64::NEG_INFINITY; (cols * rows) as usize];
    // Light from the camera's side, above and to the left.
    let light = glam::DVec3::new(0.75, -0.35, 0.55).normalize();
    for (c, r) in &spheres {
        let (c, r) = (c.as_dvec3(), f64::from(*r));
        let u = (c.y + HALF_WIDTH_M) / PIXEL_M;
        let v = (HEIGHT_M - c.z) / PIXEL_M;
        let rp = r / PIXEL_M;
        let (x0, x1) = (
            (u - rp).floor().max(0.0) as u32,
            ((u + rp).ceil() as u32).min(cols),
        );
        let (y0, y1) = (
            (v - rp).floor().max(0.0) as u32,
            ((v + rp).ceil() as u32).min(plate_row),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let du = (f64::from(x) + 0.5 - u) * PIXEL_M;
                let dv = (f64::from(y) + 0.5 - v) * PIXEL_M;
                let d2 = r * r - du * du - dv * dv;
                if d2 <= 0.0 {
                    continue;
                }
                let dx = d2.sqrt();
                let k = (y * cols + x) as usize;
                if c.x + dx <= depth[k] {
                    continue;
                }
                depth[k] = c.x + dx;
                let normal = glam::DVec3::new(dx, du, -dv) / r;
                let lit = normal.dot(light).max(0.0);
                let shine = lit.powi(24);
                img.put_pixel(
                    x,
                    y,
                    Luma([(28.0 + 52.0 * lit + 90.0 * shine).min(255.0) as u8]),
                );
            }
        }
    }
    let mut rng = SeededRng::new(1);
    for p in img.pixels_mut() {
        let noise = rng.range(-6.0, 6.0);
        p.0[0] = (f64::from(p.0[0]) + noise).round().clamp(0.0, 255.0) as u8;
    }
    let img = imageproc::filter::gaussian_blur_f32(&img, 0.7);
    img.save(&output)?;
    eprintln!(
        "{} spheres, {cols} x {rows} px at {} mm a pixel -> {}",
        spheres.len(),
        PIXEL_M * 1e3,
        PathBuf::from(output).display()
    );
    Ok(())
}
