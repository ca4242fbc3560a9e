//! A recording as time series, for the plot beside the silhouettes: per frame the clumps' mean speed
//! since the frame before and the height of the heap's top.

use crate::experiment::formats::recording::{Frame, Header};

/// Per-frame quantities of a recording, aligned with its frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameSeries {
    /// Simulated time, s.
    pub time_s: Vec<f64>,
    /// Mean speed of the active clumps between the previous frame and this one, m/s (0 for the first
    /// frame). A recording keeps positions only, so this is what it can say of the motion.
    pub mean_speed_m_s: Vec<f64>,
    /// Top of the highest sphere of the active clumps, m above the plate (z = 0).
    pub top_m: Vec<f64>,
}

/// The series of `frames`.
pub fn frame_series(header: &Header, frames: &[Frame]) -> FrameSeries {
    let mut s = FrameSeries::default();
    s.extend(header, frames);
    s
}

impl FrameSeries {
    /// Frames in the series.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether it has no frame.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Adds the frames of `frames` past the ones the series has (a recording that grows while its lift
    /// runs costs one frame's work per new frame).
    pub fn extend(&mut self, header: &Header, frames: &[Frame]) {
        for k in self.len()..frames.len() {
            self.push(header, frames, k);
        }
    }

    fn push(&mut self, header: &Header, frames: &[Frame], k: usize) {
        let f = &frames[k];
        self.time_s.push(f.time_s);
        let speed = k
            .checked_sub(1)
            .and_then(|j| frames.get(j))
            .map_or(0.0, |p| mean_speed(p, f));
        self.mean_speed_m_s.push(speed);
        let top = f
            .spheres(header)
            .iter()
            .map(|(p, r)| f64::from(p.z + r))
            .fold(0.0, f64::max);
        self.top_m.push(top);
    }
}

/// Mean displacement per time of the bodies active in both frames, m/s.
fn mean_speed(previous: &Frame, frame: &Frame) -> f64 {
    let dt = frame.time_s - previous.time_s;
    if dt <= 0.0 {
        return 0.0;
    }
    let (sum, n) = frame
        .bodies
        .iter()
        .zip(&previous.bodies)
        .filter(|(b, p)| b.active && p.active)
        .fold((0.0, 0usize), |(sum, n), (b, p)| {
            (sum + f64::from((b.pos - p.pos).length()), n + 1)
        });
    if n == 0 { 0.0 } else { sum / n as f64 / dt }
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;
    use crate::experiment::formats::recording::{RecordedBody, RecordedTemplate};

    /// Two clumps of one unit sphere (radius 0.01): one falls 0.02 m per 0.1 s, one rests on the plate.
    #[test]
    fn speeds_and_tops_of_a_falling_and_a_resting_clump() {
        let header = Header {
            templates: vec![RecordedTemplate {
                spheres: vec![(Vec3::ZERO, 0.01)],
            }],
            dt_s: 1e-5,
            cylinder_radius_m: 0.065,
            cylinder_height_m: 0.39,
            plate_size_m: 0.6,
            imaging: Header::V1_IMAGING,
        };
        let body = |z: f32| RecordedBody {
            template: 0,
            active: true,
            scale: 1.0,
            pos: Vec3::new(0.0, 0.0, z),
            quat: Quat::IDENTITY,
        };
        let frame = |t: f64, z: f32| Frame {
            time_s: t,
            phase: 0,
            cylinder_base_z_m: 0.0,
            cylinder_present: true,
            bodies: vec![body(z), body(0.01)],
        };
        let frames = [frame(0.0, 0.10), frame(0.1, 0.08), frame(0.2, 0.06)];
        let s = frame_series(&header, &frames);
        assert_eq!(s.time_s, vec![0.0, 0.1, 0.2]);
        assert_eq!(s.mean_speed_m_s[0], 0.0);
        // (0.2 m/s + 0) / 2 for each later frame, to f32 round-off.
        for v in &s.mean_speed_m_s[1..] {
            assert!((v - 0.1).abs() < 1e-5, "{v}");
        }
        for (top, want) in s.top_m.iter().zip([0.11, 0.09, 0.07]) {
            assert!((top - want).abs() < 1e-6, "{top} vs {want}");
        }
        // Grown frame by frame, as while a lift runs, it is the same series.
        let mut grown = FrameSeries::default();
        for k in 1..=frames.len() {
            grown.extend(&header, &frames[..k]);
        }
        assert_eq!(grown, s);
    }
}
