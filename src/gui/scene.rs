//! A small orthographic 3D view of a recorded frame: shaded spheres, the plate and the cylinder outlines.
//! Drag to orbit, right-drag (or Shift+drag) to pan, scroll to zoom at the pointer, double-click for the
//! whole view.
//!
//! The spheres are rasterised on the CPU into one texture, and only when the frame, the camera or the size
//! changes: thousands of anti-aliased circles are too slow to tessellate every frame on a software GL.
//! While the camera moves the texture is drawn at half resolution (a quarter of the pixels to shade and
//! upload), and at full resolution again as soon as the camera rests.
//!
//! The texture is opaque, with the view's background painted into it, and at full resolution it is
//! sampled without filtering (one texel per pixel): the view is then one layer of the cheapest shading a
//! software GL has. Measured under Xvfb on the 2-core machine while the paper lift simulates, a
//! transparent texture over a separately filled background held the app at 14-15 fps, the opaque one
//! at 22.

use std::sync::Arc;

use eframe::egui::{self, Color32, Pos2, Stroke, Vec2};
use glam::Vec3;

use crate::experiment::formats::recording::{Frame, Header};

/// How spheres are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColourBy {
    /// Speed of the clump between this frame and the previous one.
    Speed,
    /// A colour per clump.
    Clump,
}

/// Camera of the view.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Turn about the vertical, rad.
    pub yaw: f32,
    /// Elevation, rad.
    pub pitch: f32,
    /// Magnification relative to fitting the plate.
    pub zoom: f32,
    /// Shift of the picture from its framed place, points (a pan, or a zoom kept on the pointer).
    pub pan: Vec2,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            yaw: 0.6,
            pitch: 0.35,
            zoom: 1.0,
            pan: Vec2::ZERO,
        }
    }
}

impl Camera {
    /// Level, looking along +y (x across, z up).
    pub fn front() -> Self {
        Self {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            pan: Vec2::ZERO,
        }
    }

    /// Looking along −x, level (y across, z up).
    pub fn side() -> Self {
        Self {
            yaw: std::f32::consts::FRAC_PI_2,
            pitch: 0.0,
            zoom: 1.0,
            pan: Vec2::ZERO,
        }
    }

    /// Looking down on the plate.
    pub fn top() -> Self {
        Self {
            yaw: 0.0,
            pitch: MAX_PITCH,
            zoom: 1.0,
            pan: Vec2::ZERO,
        }
    }

    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let right = Vec3::new(cy, sy, 0.0);
        let forward = Vec3::new(-sy * cp, cy * cp, -sp);
        let up = right.cross(forward).normalize();
        (right, up, forward)
    }
}

/// The steepest look down, rad (just short of straight down, where the orbit's basis degenerates).
const MAX_PITCH: f32 = 1.55;

/// What a rasterised scene depends on: frame time, camera (yaw, pitch, zoom, pan bits), colouring, size,
/// and whether it was drawn at the moving-camera resolution.
type SceneKey = (u64, [u32; 5], ColourBy, [u32; 2], bool);

/// The rasterised spheres of the last drawn frame.
#[derive(Default)]
pub struct SceneCache {
    key: Option<SceneKey>,
    texture: Option<egui::TextureHandle>,
    /// The last picture drawn at full resolution, for "Save picture" (shared with its texture).
    picture: Option<Arc<egui::ColorImage>>,
    /// The speed colour scale's top, m/s (see `steady_scale`).
    v_max: f32,
    /// Where the last frame was drawn: the view's rectangle, the plate's centre on screen, and points per
    /// metre.
    pub shown: Option<(egui::Rect, Pos2, f32)>,
}

impl SceneCache {
    /// Writes the last full-resolution picture of the view as a PNG (to a temporary name, then
    /// renamed).
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), String> {
        let Some(p) = &self.picture else {
            return Err("nothing drawn yet: run a lift or open a recording".into());
        };
        let [w, h] = p.size;
        let rgba: Vec<u8> = p.pixels.iter().flat_map(|c| c.to_array()).collect();
        let img = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
            .ok_or_else(|| "the picture's size does not match its pixels".to_string())?;
        let mut bytes = std::io::Cursor::new(Vec::new());
        img.write_to(&mut bytes, image::ImageFormat::Png)
            .map_err(|e| e.to_string())?;
        crate::fsutil::atomic_write(path, bytes.get_ref())
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The view's background.
const BACKGROUND: Color32 = Color32::from_gray(22);
/// The plate's outline.
const PLATE: Color32 = Color32::from_gray(110);

fn clump_colour(k: usize) -> Color32 {
    let h = (k as u32).wrapping_mul(2_654_435_761);
    Color32::from_rgb(
        80 + (h & 0x7f) as u8,
        80 + ((h >> 8) & 0x7f) as u8,
        80 + ((h >> 16) & 0x7f) as u8,
    )
}

fn speed_colour(v: f32, v_max: f32) -> Color32 {
    let t = (v / v_max).clamp(0.0, 1.0);
    Color32::from_rgb(
        (60.0 + 195.0 * t) as u8,
        (90.0 + 80.0 * (1.0 - t)) as u8,
        (200.0 * (1.0 - t) + 30.0) as u8,
    )
}

/// Where world points land on the screen.
struct Projection {
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    centre: Pos2,
    scale: f32,
}

impl Projection {
    fn at(&self, p: Vec3) -> Pos2 {
        self.centre + Vec2::new(p.dot(self.right), -p.dot(self.up)) * self.scale
    }
}

/// Draws `frame` (with `previous` for speeds) and handles orbit and zoom.
pub fn show(
    ui: &mut egui::Ui,
    header: &Header,
    frame: &Frame,
    previous: Option<&Frame>,
    camera: &mut Camera,
    colour: ColourBy,
    cache: &mut SceneCache,
) {
    let size = ui.available_size().max(Vec2::new(200.0, 200.0));
    let (resp, painter) = ui.allocate_painter(size, egui::Sense::click_and_drag());
    let rect = resp.rect;
    let panning = resp.dragged_by(egui::PointerButton::Secondary)
        || resp.dragged_by(egui::PointerButton::Middle)
        || (resp.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift));
    if panning {
        camera.pan += resp.drag_delta();
    } else if resp.dragged_by(egui::PointerButton::Primary) {
        let d = resp.drag_delta();
        camera.yaw -= d.x * 0.01;
        camera.pitch = (camera.pitch + d.y * 0.01).clamp(-0.2, MAX_PITCH);
    }
    if resp.double_clicked() {
        // Back to the framed plate and cylinder, from the same direction.
        camera.zoom = 1.0;
        camera.pan = Vec2::ZERO;
    }
    if let Some(pointer) = resp.hover_pos() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            zoom_at(header, camera, rect, pointer, 1.0 + scroll * 0.002);
        }
    }
    let proj = framing(header, camera, rect);
    cache.shown = Some((rect, proj.at(Vec3::ZERO), proj.scale));
    let line = |a: Vec3, b: Vec3, c: Color32| {
        painter.line_segment([proj.at(a), proj.at(b)], Stroke::new(1.0, c))
    };
    let view = [
        camera.yaw.to_bits(),
        camera.pitch.to_bits(),
        camera.zoom.to_bits(),
        camera.pan.x.to_bits(),
        camera.pan.y.to_bits(),
    ];
    let moving = cache.key.is_some_and(|k| k.1 != view);
    let key = (
        frame.time_s.to_bits(),
        view,
        colour,
        [rect.width() as u32, rect.height() as u32],
        moving,
    );
    if cache.key != Some(key) {
        let resolution = if moving { 0.5 } else { 1.0 };
        // Speeds only for a new picture: a redraw of the cached one needs just their scale.
        let (speeds, fastest) = body_speeds(frame, previous);
        cache.v_max = steady_scale(cache.v_max, fastest);
        let image = rasterise(
            header,
            frame,
            &speeds,
            cache.v_max,
            colour,
            rect,
            &proj,
            resolution,
        );
        let filter = if moving {
            egui::TextureOptions::LINEAR
        } else {
            egui::TextureOptions::NEAREST
        };
        let image = Arc::new(image);
        if !moving {
            cache.picture = Some(Arc::clone(&image));
        }
        cache.texture = Some(ui.ctx().load_texture("scene", image, filter));
        cache.key = Some(key);
    }
    if let Some(t) = &cache.texture {
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        painter.image(t.id(), rect, uv, Color32::WHITE);
    }
    if frame.cylinder_present {
        let (z0, r, hgt) = (
            frame.cylinder_base_z_m as f32,
            header.cylinder_radius_m as f32,
            header.cylinder_height_m as f32,
        );
        let tube = Color32::from_rgba_unmultiplied(120, 160, 200, 170);
        for z in [z0, z0 + hgt] {
            let pts: Vec<Pos2> = (0..=48)
                .map(|k| {
                    let a = k as f32 / 48.0 * std::f32::consts::TAU;
                    proj.at(Vec3::new(r * a.cos(), r * a.sin(), z))
                })
                .collect();
            painter.add(egui::Shape::line(pts, Stroke::new(1.0, tube)));
        }
        for k in 0..4 {
            let a = k as f32 * std::f32::consts::FRAC_PI_2 + camera.yaw;
            let (x, y) = (r * a.cos(), r * a.sin());
            line(Vec3::new(x, y, z0), Vec3::new(x, y, z0 + hgt), tube);
        }
    }
    painter.text(
        rect.left_top() + Vec2::new(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        "drag: orbit · right-drag or Shift+drag: pan · scroll: zoom at the pointer · double-click: whole view",
        egui::FontId::proportional(12.0),
        Color32::GRAY,
    );
    axes_triad(&painter, &proj, rect);
    if colour == ColourBy::Speed {
        speed_scale(&painter, rect, cache.v_max);
    }
}

/// Zooms by `factor` keeping the point under `pointer` where it is on screen.
fn zoom_at(header: &Header, camera: &mut Camera, rect: egui::Rect, pointer: Pos2, factor: f32) {
    let before = framing(header, camera, rect);
    let zoom = (camera.zoom * factor).clamp(MIN_ZOOM, MAX_ZOOM);
    let k = zoom / camera.zoom;
    camera.zoom = zoom;
    let after = framing(header, camera, rect);
    // The projected point under the pointer, (pointer − centre) / scale, lands at
    // after.centre + (pointer − before.centre)·k: shift it back onto the pointer.
    let lands = after.centre + (pointer - before.centre) * k;
    camera.pan += pointer - lands;
}

/// The zoom's range: from a third of the framed view to a single lump filling it.
const MIN_ZOOM: f32 = 0.3;
const MAX_ZOOM: f32 = 40.0;

/// The projection that fits the plate and the cylinder at its start (the box of the plate's square up to
/// 1.2 cylinder heights) in `rect` from the camera's direction, at the camera's zoom.
fn framing(header: &Header, camera: &Camera, rect: egui::Rect) -> Projection {
    let (right, up, forward) = camera.basis();
    let half = 0.5 * header.plate_size_m as f32;
    let top = 1.2 * header.cylinder_height_m as f32;
    let unit = Projection {
        right,
        up,
        forward,
        centre: Pos2::ZERO,
        scale: 1.0,
    };
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    for x in [-half, half] {
        for y in [-half, half] {
            for z in [0.0, top] {
                let p = unit.at(Vec3::new(x, y, z)).to_vec2();
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
    }
    let extent = (hi - lo).max(Vec2::splat(1e-6));
    let scale = camera.zoom * 0.92 * (rect.width() / extent.x).min(rect.height() / extent.y);
    Projection {
        right,
        up,
        forward,
        centre: rect.center() - 0.5 * (lo + hi) * scale + camera.pan,
        scale,
    }
}

/// The speed colour scale's top, m/s: a 1-2-5 value that holds while the fastest body stays between a
/// quarter of it and it, so the colours keep their meaning from frame to frame and change only when
/// the flow does (the fill, the lift, the rest).
fn steady_scale(previous: f32, fastest: f32) -> f32 {
    if previous > 0.0 && fastest <= previous && fastest >= 0.25 * previous {
        previous
    } else {
        super::plot_axes::nice_step(f64::from(fastest)) as f32
    }
}

/// Each body's speed between the previous frame and this one (m/s), and the colour scale's top: the
/// fastest, but at least 0.05 m/s so that a heap at rest does not show its round-off as colour.
fn body_speeds(frame: &Frame, previous: Option<&Frame>) -> (Vec<f32>, f32) {
    let mut v_max = 0.05f32;
    let speeds = frame
        .bodies
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let v = previous
                .and_then(|p| {
                    p.bodies.get(k).map(|q| {
                        (b.pos - q.pos).length() / ((frame.time_s - p.time_s) as f32).max(1e-6)
                    })
                })
                .unwrap_or(0.0);
            v_max = v_max.max(v);
            v
        })
        .collect();
    (speeds, v_max)
}

/// The world's x (red), y (green) and z (blue) axes as seen by the camera, in the lower left corner.
fn axes_triad(painter: &egui::Painter, proj: &Projection, rect: egui::Rect) {
    let origin = rect.left_bottom() + Vec2::new(40.0, -40.0);
    for (axis, name, c) in [
        (Vec3::X, "x", Color32::from_rgb(230, 80, 80)),
        (Vec3::Y, "y", Color32::from_rgb(90, 200, 90)),
        (Vec3::Z, "z", Color32::from_rgb(100, 150, 255)),
    ] {
        let d = Vec2::new(axis.dot(proj.right), -axis.dot(proj.up)) * 28.0;
        painter.line_segment([origin, origin + d], Stroke::new(2.0, c));
        painter.text(
            origin + d * 1.25,
            egui::Align2::CENTER_CENTER,
            name,
            egui::FontId::proportional(12.0),
            c,
        );
    }
}

/// The speed colours as a bar on the right, from 0 to `v_max` m/s.
fn speed_scale(painter: &egui::Painter, rect: egui::Rect, v_max: f32) {
    let bar = egui::Rect::from_min_size(
        rect.right_top() + Vec2::new(-34.0, 40.0),
        Vec2::new(14.0, (0.4 * rect.height()).max(60.0)),
    );
    let steps = 32;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let t1 = (k + 1) as f32 / steps as f32;
        let slice = egui::Rect::from_x_y_ranges(
            bar.x_range(),
            egui::Rangef::new(
                bar.bottom() - t1 * bar.height(),
                bar.bottom() - t0 * bar.height(),
            ),
        );
        painter.rect_filled(slice, 0.0, speed_colour(t0 + 0.5 / steps as f32, 1.0));
    }
    let font = egui::FontId::proportional(11.0);
    painter.text(
        bar.center_top() - Vec2::new(0.0, 4.0),
        egui::Align2::CENTER_BOTTOM,
        format!("{v_max:.2} m/s"),
        font.clone(),
        Color32::GRAY,
    );
    painter.text(
        bar.center_bottom() + Vec2::new(0.0, 4.0),
        egui::Align2::CENTER_TOP,
        "0",
        font.clone(),
        Color32::GRAY,
    );
    painter.text(
        bar.left_center() - Vec2::new(4.0, 0.0),
        egui::Align2::RIGHT_CENTER,
        "speed",
        font,
        Color32::GRAY,
    );
}

/// Paints shaded discs back to front into an image covering `rect` at `resolution` pixels per point, on
/// the view's background colour.
#[allow(clippy::too_many_arguments)] // one call site; the pieces are what a picture depends on
fn rasterise(
    header: &Header,
    frame: &Frame,
    speeds: &[f32],
    v_max: f32,
    colour: ColourBy,
    rect: egui::Rect,
    proj: &Projection,
    resolution: f32,
) -> egui::ColorImage {
    let (w, h) = (
        (rect.width() * resolution).max(1.0) as usize,
        (rect.height() * resolution).max(1.0) as usize,
    );
    let [r, g, b, _] = BACKGROUND.to_array();
    let mut canvas = image::RgbaImage::from_pixel(w as u32, h as u32, image::Rgba([r, g, b, 255]));
    // The plate's outline first, so the spheres on it hide it.
    let to_image = |p: Pos2| {
        (
            (p.x - rect.left()) * resolution,
            (p.y - rect.top()) * resolution,
        )
    };
    let half = 0.5 * header.plate_size_m as f32;
    let corners = [(-half, -half), (half, -half), (half, half), (-half, half)].map(|(x, y)| {
        let (x, y) = to_image(proj.at(Vec3::new(x, y, 0.0)));
        (x.round() as i32, y.round() as i32)
    });
    let [r, g, b, _] = PLATE.to_array();
    for k in 0..4 {
        imageproc::drawing::draw_antialiased_line_segment_mut(
            &mut canvas,
            corners[k],
            corners[(k + 1) % 4],
            image::Rgba([r, g, b, 255]),
            imageproc::pixelops::interpolate,
        );
    }
    let mut discs: Vec<(f32, Pos2, f32, Color32)> = Vec::new();
    for (k, b) in frame.bodies.iter().enumerate().filter(|(_, b)| b.active) {
        let base = match colour {
            ColourBy::Clump => clump_colour(k),
            ColourBy::Speed => speed_colour(speeds[k], v_max),
        };
        if let Some(t) = header.templates.get(b.template as usize) {
            for (offset, radius) in &t.spheres {
                let p = b.pos + b.quat * (*offset * b.scale);
                discs.push((
                    p.dot(proj.forward),
                    proj.at(p),
                    radius * b.scale * proj.scale,
                    base,
                ));
            }
        }
    }
    discs.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, c, r, base) in discs {
        let (cx, cy) = to_image(c);
        let r = r * resolution;
        let (x0, x1) = (
            (cx - r).floor().max(0.0) as usize,
            ((cx + r).ceil().max(0.0) as usize).min(w),
        );
        let (y0, y1) = (
            (cy - r).floor().max(0.0) as usize,
            ((cy + r).ceil().max(0.0) as usize).min(h),
        );
        for y in y0..y1 {
            let dy = (y as f32 + 0.5 - cy) / r;
            for x in x0..x1 {
                let dx = (x as f32 + 0.5 - cx) / r;
                let d2 = dx * dx + dy * dy;
                if d2 < 1.0 {
                    // Lambert shading, light from the upper left of the viewer.
                    let nz = (1.0 - d2).sqrt();
                    let light =
                        (0.35 + 0.65 * (0.55 * nz - 0.45 * dx - 0.5 * dy).max(0.0)).min(1.0);
                    let shade = |c: u8| (f32::from(c) * light) as u8;
                    let [r, g, b] = [base.r(), base.g(), base.b()].map(shade);
                    canvas.put_pixel(x as u32, y as u32, image::Rgba([r, g, b, 255]));
                }
            }
        }
    }
    // Opaque pixels: unmultiplied and premultiplied alpha are the same bytes.
    egui::ColorImage::from_rgba_premultiplied([w, h], canvas.as_raw())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rasterised_header(plate_size_m: f64) -> Header {
        Header {
            templates: Vec::new(),
            dt_s: 1e-5,
            cylinder_radius_m: 0.065,
            cylinder_height_m: 0.39,
            plate_size_m,
            imaging: Header::V1_IMAGING,
        }
    }

    fn rasterised(plate_size_m: f64) -> egui::ColorImage {
        let header = rasterised_header(plate_size_m);
        let frame = Frame {
            time_s: 0.0,
            phase: 0,
            cylinder_base_z_m: 0.0,
            cylinder_present: true,
            bodies: Vec::new(),
        };
        let rect = egui::Rect::from_min_size(Pos2::ZERO, Vec2::new(64.0, 48.0));
        let (right, up, forward) = Camera::default().basis();
        let proj = Projection {
            right,
            up,
            forward,
            centre: rect.center(),
            scale: 40.0,
        };
        rasterise(
            &header,
            &frame,
            &[],
            0.05,
            ColourBy::Speed,
            rect,
            &proj,
            1.0,
        )
    }

    /// From every camera preset the plate and the whole cylinder (the issue was its top cut off) fit in
    /// the view at zoom 1.
    #[test]
    fn the_framing_shows_the_plate_and_the_cylinder_from_every_preset() {
        let header = rasterised_header(0.6);
        let rect = egui::Rect::from_min_size(Pos2::new(10.0, 20.0), Vec2::new(900.0, 500.0));
        for camera in [
            Camera::default(),
            Camera::front(),
            Camera::side(),
            Camera::top(),
        ] {
            let proj = framing(&header, &camera, rect);
            let (h, r) = (
                header.cylinder_height_m as f32,
                header.cylinder_radius_m as f32,
            );
            for p in [
                Vec3::new(0.3, 0.3, 0.0),
                Vec3::new(-0.3, -0.3, 0.0),
                Vec3::new(r, 0.0, h),
                Vec3::new(-r, 0.0, h),
                Vec3::new(0.0, r, h),
            ] {
                assert!(
                    rect.contains(proj.at(p)),
                    "{camera:?}: {p} at {:?}",
                    proj.at(p)
                );
            }
        }
    }

    /// The colour scale holds while the fastest speed wanders within it, and moves once when the flow
    /// changes (a fill at 2 m/s, then a lift's 0.03 m/s).
    #[test]
    fn the_speed_scale_holds_between_frames() {
        let mut scale = 0.0;
        let mut seen = Vec::new();
        for fastest in [1.7, 1.9, 1.2, 1.95, 0.8, 0.03, 0.05, 0.04, 0.05] {
            scale = steady_scale(scale, fastest);
            if seen.last() != Some(&scale) {
                seen.push(scale);
            }
        }
        assert_eq!(seen, [2.0, 0.05]);
    }

    #[test]
    fn the_scene_texture_is_opaque_and_shows_the_plate() {
        // Opaque: the view draws nothing under it (one layer to shade on a software GL).
        let image = rasterised(1.0);
        assert_eq!(image.size, [64, 48]);
        assert!(image.pixels.iter().all(|p| p.a() == 255));
        let lit = image.pixels.iter().filter(|p| **p != BACKGROUND).count();
        assert!(lit > 64, "the plate outline covers {lit} pixels");
        // A plate far larger than the view leaves its outline off the image.
        let off = rasterised(100.0);
        assert!(off.pixels.iter().all(|p| *p == BACKGROUND));
    }
}
