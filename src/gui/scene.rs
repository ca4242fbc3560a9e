//! A small orthographic 3D view of a recorded frame: spheres as shaded discs drawn back to front, the
//! plate and the cylinder as outlines. Drag to orbit, scroll to zoom.

use eframe::egui::{self, Color32, Pos2, Stroke, Vec2};
use glam::Vec3;

use crate::experiment::recording::{Frame, Header};

/// How spheres are coloured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    /// Pixels per metre relative to fitting the plate.
    pub zoom: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            yaw: 0.6,
            pitch: 0.35,
            zoom: 1.6,
        }
    }
}

impl Camera {
    fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let right = Vec3::new(cy, sy, 0.0);
        let forward = Vec3::new(-sy * cp, cy * cp, -sp);
        let up = right.cross(forward).normalize();
        (right, up, forward)
    }
}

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

/// Draws `frame` (with `previous` for speeds) and handles orbit and zoom.
pub fn show(
    ui: &mut egui::Ui,
    header: &Header,
    frame: &Frame,
    previous: Option<&Frame>,
    camera: &mut Camera,
    colour: ColourBy,
) {
    let size = ui.available_size().max(Vec2::new(200.0, 200.0));
    let (resp, painter) = ui.allocate_painter(size, egui::Sense::drag());
    if resp.dragged() {
        let d = resp.drag_delta();
        camera.yaw -= d.x * 0.01;
        camera.pitch = (camera.pitch + d.y * 0.01).clamp(-0.2, 1.5);
    }
    if resp.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        camera.zoom = (camera.zoom * (1.0 + scroll * 0.002)).clamp(0.3, 20.0);
    }
    let rect = resp.rect;
    painter.rect_filled(rect, 0.0, Color32::from_gray(22));
    let (right, up, forward) = camera.basis();
    let scale = camera.zoom * rect.width().min(rect.height()) / header.plate_size_m as f32;
    let centre = rect.center() + Vec2::new(0.0, 0.25 * rect.height());
    let project = |p: Vec3| -> Pos2 { centre + Vec2::new(p.dot(right), -p.dot(up)) * scale };
    // Plate outline.
    let h = 0.5 * header.plate_size_m as f32;
    let corners = [
        Vec3::new(-h, -h, 0.0),
        Vec3::new(h, -h, 0.0),
        Vec3::new(h, h, 0.0),
        Vec3::new(-h, h, 0.0),
    ];
    for k in 0..4 {
        painter.line_segment(
            [project(corners[k]), project(corners[(k + 1) % 4])],
            Stroke::new(1.0, Color32::from_gray(110)),
        );
    }
    // Cylinder: two rims and four generators.
    let cyl = if frame.cylinder_present {
        Some(frame.cylinder_base_z_m as f32)
    } else {
        None
    };
    let r = header.cylinder_radius_m as f32;
    let hgt = header.cylinder_height_m as f32;
    if let Some(z0) = cyl {
        for z in [z0, z0 + hgt] {
            let pts: Vec<Pos2> = (0..=48)
                .map(|k| {
                    let a = k as f32 / 48.0 * std::f32::consts::TAU;
                    project(Vec3::new(r * a.cos(), r * a.sin(), z))
                })
                .collect();
            painter.add(egui::Shape::line(
                pts,
                Stroke::new(1.0, Color32::from_rgb(120, 160, 200)),
            ));
        }
        for k in 0..4 {
            let a = k as f32 * std::f32::consts::FRAC_PI_2 + camera.yaw;
            let (x, y) = (r * a.cos(), r * a.sin());
            painter.line_segment(
                [
                    project(Vec3::new(x, y, z0)),
                    project(Vec3::new(x, y, z0 + hgt)),
                ],
                Stroke::new(1.0, Color32::from_rgb(120, 160, 200)),
            );
        }
    }
    // Spheres, back to front.
    let mut discs: Vec<(f32, Pos2, f32, Color32)> = Vec::new();
    let mut v_max = 0.05f32;
    let speeds: Vec<f32> = frame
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
    for (k, b) in frame.bodies.iter().enumerate().filter(|(_, b)| b.active) {
        let base = match colour {
            ColourBy::Clump => clump_colour(k),
            ColourBy::Speed => speed_colour(speeds[k], v_max),
        };
        if let Some(t) = header.templates.get(b.template as usize) {
            for (offset, radius) in &t.spheres {
                let p = b.pos + b.quat * (*offset * b.scale);
                discs.push((p.dot(forward), project(p), radius * b.scale * scale, base));
            }
        }
    }
    discs.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, p, r, c) in discs {
        painter.circle_filled(p, r, c);
        painter.circle_stroke(p, r, Stroke::new(0.5, Color32::from_black_alpha(120)));
    }
    painter.text(
        rect.left_top() + Vec2::new(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        "drag: orbit · scroll: zoom",
        egui::FontId::proportional(12.0),
        Color32::GRAY,
    );
}
