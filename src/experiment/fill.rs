//! The particle factory: a stream of clumps through a horizontal face above the cylinder, at the preset's
//! rate, whose every size, place, orientation and release time follows from the seed alone, never from the
//! state of the simulation.
//!
//! It works as LIGGGHTS' `insert/stream` with `all_in yes` and an overlap check does: every
//! `extrude_m / insert_speed_m_s` seconds a batch of `rate_per_s` × that interval clumps is placed above
//! the face, each centre at a random place inside the face's square shrunk by the clump's bounding radius
//! r and at a height from r to r + `extrude_m` above the face, with a random orientation, overlapping no
//! sphere of the clumps placed before it (the batch shares [`MAX_ATTEMPTS`] draws per clump; a clump that
//! finds no place before they run out waits for the next batch). A placed clump moves down at the insertion speed, without gravity and
//! without contacts, until its centre of mass reaches the face, and is released into the world there, at
//! that speed. Because the slab's motion is ballistic, every clump's place and release time are known when
//! the batch is made: the stream is a function of the seed, and two design points run with the same seed
//! are filled with the same clumps at the same times (common random numbers), while the delivered rate is
//! the preset's. A clump whose release place is taken by a body of the world (one bouncing up to the face)
//! waits, still moving down ballistically, until it is free.

use std::collections::VecDeque;

use glam::{DQuat, DVec3};

use crate::rng::SeededRng;

/// Draws of a place per clump of a batch, shared by the batch (LIGGGHTS' `maxattempt` default).
pub const MAX_ATTEMPTS: u64 = 50;

/// The factory's geometry, rate and clump shape.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamSpec {
    /// Seed of the stream.
    pub seed: u64,
    /// Smallest and largest template scale (uniform in between).
    pub scale_range: (f64, f64),
    /// Sphere centres relative to the centre of mass, in the template frame, at scale 1, m.
    pub sphere_offsets_m: Vec<DVec3>,
    /// Sphere radii at scale 1, m.
    pub sphere_radii_m: Vec<f64>,
    /// Half side of the square face, m.
    pub half_side_m: f64,
    /// Height of the face, m.
    pub face_z_m: f64,
    /// Thickness of the slab above the face in which clumps are placed, m.
    pub extrude_m: f64,
    /// Clumps per second.
    pub rate_per_s: f64,
    /// Downward speed in the slab and at release, m/s (> 0).
    pub insert_speed_m_s: f64,
}

impl StreamSpec {
    /// Seconds between batches: the time a clump takes to cross the slab.
    pub fn batch_interval_s(&self) -> f64 {
        self.extrude_m / self.insert_speed_m_s
    }

    /// Radius of the sphere about the centre of mass that bounds the clump at scale 1, m.
    pub fn bound_m(&self) -> f64 {
        self.sphere_offsets_m
            .iter()
            .zip(&self.sphere_radii_m)
            .map(|(o, r)| o.length() + r)
            .fold(0.0, f64::max)
    }
}

/// One clump of the stream, as it enters the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Release {
    /// Index in the stream (0-based, the order in which places were drawn).
    pub index: usize,
    /// Template scale.
    pub scale: f64,
    /// Time at which the centre of mass reaches the face, s.
    pub time_s: f64,
    /// Centre of mass at the face, m (z is the face's height).
    pub position_m: DVec3,
    /// Orientation of the template.
    pub orientation: DQuat,
}

impl Release {
    /// The centre of mass at time `t_s` ≥ the release time, still moving down ballistically.
    pub fn position_at(&self, t_s: f64, speed_m_s: f64) -> DVec3 {
        self.position_m - DVec3::Z * (speed_m_s * (t_s - self.time_s).max(0.0))
    }
}

/// A clump placed in the slab: where its spheres are at the batch's time.
struct Placed {
    centre: DVec3,
    bound: f64,
    spheres: Vec<(DVec3, f64)>,
}

/// The stream, made batch by batch as time goes on.
pub struct Stream {
    spec: StreamSpec,
    bound_ref_m: f64,
    next_batch: u64,
    next_index: usize,
    owed: f64,
    /// Clumps of the last two batches, at the time of the batch being made (for the overlap test).
    slab: Vec<(u64, Placed)>,
    /// Placed clumps not yet released, by release time.
    pending: VecDeque<Release>,
}

impl Stream {
    /// A new stream (nothing placed yet).
    pub fn new(spec: StreamSpec) -> Self {
        let bound_ref_m = spec.bound_m();
        Self {
            spec,
            bound_ref_m,
            next_batch: 0,
            next_index: 0,
            owed: 0.0,
            slab: Vec::new(),
            pending: VecDeque::new(),
        }
    }

    /// The stream's set-up.
    pub fn spec(&self) -> &StreamSpec {
        &self.spec
    }

    /// The time of the next batch not yet made, s.
    fn next_batch_time_s(&self) -> f64 {
        self.next_batch as f64 * self.spec.batch_interval_s()
    }

    /// Makes batches until every clump released by `t_s` is known.
    fn make_until(&mut self, t_s: f64) {
        // A clump of a batch made at t_b is released by t_b + interval, so batches up to t_s are enough.
        while self.next_batch_time_s() <= t_s {
            self.make_batch();
        }
    }

    /// The earliest release time still to come, making batches as needed (None: never, for a zero rate).
    pub fn next_release_s(&mut self, after_s: f64) -> f64 {
        loop {
            if let Some(r) = self.pending.front() {
                return r.time_s;
            }
            if self.next_batch_time_s() > after_s + 1e6 {
                return f64::INFINITY;
            }
            self.make_batch();
        }
    }

    /// Takes the clumps released at or before `t_s`, earliest first.
    pub fn released_by(&mut self, t_s: f64) -> Vec<Release> {
        self.make_until(t_s);
        let mut out = Vec::new();
        while self.pending.front().is_some_and(|r| r.time_s <= t_s) {
            if let Some(r) = self.pending.pop_front() {
                out.push(r);
            }
        }
        out
    }

    /// Puts back a clump that could not be released yet (its place in the world is taken); it stays first.
    pub fn hold(&mut self, release: Release) {
        self.pending.push_front(release);
    }

    fn make_batch(&mut self) {
        let spec = &self.spec;
        let interval = spec.batch_interval_s();
        let t_b = self.next_batch as f64 * interval;
        let batch = self.next_batch;
        self.next_batch += 1;
        // Earlier clumps moved down one slab per batch; older than two batches they are out of reach.
        let drop = spec.insert_speed_m_s * interval;
        self.slab.retain(|(b, _)| batch - b <= 2);
        for (_, placed) in &mut self.slab {
            placed.centre.z -= drop;
            for (c, _) in &mut placed.spheres {
                c.z -= drop;
            }
        }
        self.slab
            .retain(|(_, p)| p.centre.z + p.bound > spec.face_z_m);
        self.owed += spec.rate_per_s * interval;
        let mut budget = self.owed.floor().max(0.0) as u64 * MAX_ATTEMPTS;
        let mut batch_releases = Vec::new();
        while self.owed >= 1.0 {
            let Some(placed) = self.place(self.next_index, &mut budget) else {
                break;
            };
            let (scale, orientation, centre) = placed.0;
            let time_s = t_b + (centre.z - spec.face_z_m) / spec.insert_speed_m_s;
            batch_releases.push(Release {
                index: self.next_index,
                scale,
                time_s,
                position_m: DVec3::new(centre.x, centre.y, spec.face_z_m),
                orientation,
            });
            self.slab.push((batch, placed.1));
            self.next_index += 1;
            self.owed -= 1.0;
        }
        batch_releases.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.index.cmp(&b.index)));
        self.pending.extend(batch_releases);
    }

    /// Draws places for clump `index`, each from the batch's `budget`, until one is free in the slab; its
    /// scale, orientation and centre.
    #[allow(clippy::type_complexity)]
    fn place(&self, index: usize, budget: &mut u64) -> Option<((f64, DQuat, DVec3), Placed)> {
        let spec = &self.spec;
        let mut rng = SeededRng::stream(spec.seed, index as u64);
        let scale = rng.range(spec.scale_range.0, spec.scale_range.1);
        let bound = self.bound_ref_m * scale;
        let half = (spec.half_side_m - bound).max(0.0);
        let z_lo = spec.face_z_m + bound;
        let z_hi = z_lo + spec.extrude_m;
        while *budget > 0 {
            *budget -= 1;
            let centre = DVec3::new(
                rng.range(-half, half),
                rng.range(-half, half),
                rng.range(z_lo, z_hi),
            );
            let orientation = random_orientation(&mut rng);
            let spheres: Vec<(DVec3, f64)> = spec
                .sphere_offsets_m
                .iter()
                .zip(&spec.sphere_radii_m)
                .map(|(o, r)| (centre + orientation * (*o * scale), r * scale))
                .collect();
            let free = self.slab.iter().all(|(_, other)| {
                (other.centre - centre).length() >= other.bound + bound
                    || spheres.iter().all(|(c, r)| {
                        other
                            .spheres
                            .iter()
                            .all(|(oc, or)| (*oc - *c).length() >= or + r)
                    })
            });
            if free {
                return Some((
                    (scale, orientation, centre),
                    Placed {
                        centre,
                        bound,
                        spheres,
                    },
                ));
            }
        }
        None
    }
}

/// A uniformly distributed random orientation (Shoemake 1992).
fn random_orientation(rng: &mut SeededRng) -> DQuat {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    DQuat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(seed: u64, rate: f64) -> StreamSpec {
        // A two-sphere lump about 25 mm long.
        StreamSpec {
            seed,
            scale_range: (0.96, 1.04),
            sphere_offsets_m: vec![DVec3::new(-0.005, 0.0, 0.0), DVec3::new(0.005, 0.0, 0.0)],
            sphere_radii_m: vec![0.007, 0.007],
            half_side_m: 0.045,
            face_z_m: 0.4,
            extrude_m: 0.06,
            rate_per_s: rate,
            insert_speed_m_s: 2.0,
        }
    }

    fn releases(s: StreamSpec, until_s: f64) -> Vec<Release> {
        let mut stream = Stream::new(s);
        stream.released_by(until_s)
    }

    #[test]
    fn the_stream_depends_on_the_seed_only_and_keeps_its_rate() {
        let a = releases(spec(7, 400.0), 1.0);
        let b = releases(spec(7, 400.0), 1.0);
        assert_eq!(a, b);
        assert_ne!(releases(spec(8, 400.0), 1.0)[0], a[0]);
        // 400 a second for a second, within one batch (12 clumps).
        assert!(
            (388..=412).contains(&a.len()),
            "{} released in 1 s",
            a.len()
        );
        for w in a.windows(2) {
            assert!(w[0].time_s <= w[1].time_s);
        }
        // Taken in pieces, the same stream.
        let mut stream = Stream::new(spec(7, 400.0));
        let mut pieces = Vec::new();
        for k in 1..=100 {
            pieces.extend(stream.released_by(k as f64 * 0.01));
        }
        assert_eq!(pieces, a);
    }

    #[test]
    fn placed_clumps_overlap_nothing_in_the_slab() {
        let s = spec(3, 400.0);
        let all = releases(s.clone(), 0.5);
        // Two clumps released within the slab's crossing time were in the slab together: at any common
        // time their spheres (moving at the same speed) must not overlap.
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                if b.time_s - a.time_s > s.batch_interval_s() * 2.0 {
                    continue;
                }
                let t = b.time_s;
                let (pa, pb) = (
                    a.position_m + DVec3::Z * (s.insert_speed_m_s * (a.time_s - t)),
                    b.position_m,
                );
                for (oa, ra) in s.sphere_offsets_m.iter().zip(&s.sphere_radii_m) {
                    for (ob, rb) in s.sphere_offsets_m.iter().zip(&s.sphere_radii_m) {
                        let ca = pa + a.orientation * (*oa * a.scale);
                        let cb = pb + b.orientation * (*ob * b.scale);
                        assert!(
                            (ca - cb).length() >= ra * a.scale + rb * b.scale - 1e-12,
                            "clumps {} and {} overlap",
                            a.index,
                            b.index
                        );
                    }
                }
            }
            assert!(a.position_m.x.abs() <= s.half_side_m && a.position_m.y.abs() <= s.half_side_m);
        }
    }
}
