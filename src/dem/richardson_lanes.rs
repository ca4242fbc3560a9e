//! The Richardson rotation ([`richardson`]) of four bodies at once, one per SIMD lane.
//!
//! A clump's rotation is a chain of four normalisations, each a square root then a division, with the
//! angular velocity at the half step between them: one body's chain leaves the divider and the square-root
//! unit mostly idle, and the out-of-order window holds little more than one body. Four bodies in the
//! lanes of one chain take about the latency of one. Every operation is glam's `DQuat` / `DVec3`
//! arithmetic spelled out term by term in glam's order (no fused multiply-add, no reassociation), so each
//! lane gives the bits of [`richardson`] for its body (the tests below).

use glam::{DQuat, DVec3};

use crate::dem::contact::lanes::{LANES, Real, Vec3, gather};
#[cfg(doc)]
use crate::dem::integrate::richardson;

/// A quaternion of lanes: vector part `v` (x, y, z) and scalar part `w`.
#[derive(Clone, Copy, Debug)]
struct Quat<T> {
    v: Vec3<T>,
    w: T,
}

impl<T: Real> Quat<T> {
    /// glam's `q + p`.
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            w: self.w + o.w,
        }
    }

    /// glam's `q - p`.
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            w: self.w - o.w,
        }
    }

    /// glam's `q * s`.
    #[inline(always)]
    fn scale(self, s: T) -> Self {
        Self {
            v: self.v.scale(s),
            w: self.w * s,
        }
    }

    /// glam's `DQuat::mul_quat`, term by term.
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let (x0, y0, z0, w0) = (self.v.x, self.v.y, self.v.z, self.w);
        let (x1, y1, z1, w1) = (o.v.x, o.v.y, o.v.z, o.w);
        Self {
            v: Vec3 {
                x: w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
                y: w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
                z: w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
            },
            w: w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
        }
    }

    /// glam's `DQuat::normalize`: q · (1 / √(((x² + y²) + z²) + w²)).
    #[inline(always)]
    fn normalize(self) -> Self {
        let (x, y, z, w) = (self.v.x, self.v.y, self.v.z, self.w);
        let length = (x * x + y * y + z * z + w * w).sqrt();
        self.scale(T::splat(1.0) / length)
    }

    /// glam's `DQuat::inverse` of a unit quaternion (the conjugate).
    #[inline(always)]
    fn inverse(self) -> Self {
        Self {
            v: self.v.negate(),
            w: self.w,
        }
    }

    /// glam's `DQuat::mul_vec3`: v (w² − b·b) + b (2 v·b) + (b × v) 2w, with b the vector part.
    #[inline(always)]
    fn rotate(self, r: Vec3<T>) -> Vec3<T> {
        let (b, w) = (self.v, self.w);
        let two = T::splat(2.0);
        r.scale(w * w - b.dot(b)) + b.scale(r.dot(b) * two) + b.cross(r).scale(w * two)
    }

    /// The pure quaternion (ω, 0) times q, as `integrate::omega_times`.
    #[inline(always)]
    fn omega_times(omega: Vec3<T>, q: Self) -> Self {
        Self {
            v: omega,
            w: T::splat(0.0),
        }
        .mul(q)
    }
}

/// glam's `a * b` of two `DVec3`, lane-wise per component.
#[inline(always)]
fn times<T: Real>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    Vec3 {
        x: a.x * b.x,
        y: a.y * b.y,
        z: a.z * b.z,
    }
}

/// [`richardson`] for anisotropic bodies (whose ω at the half step is q I⁻¹ q⁻¹ L), in any lanes.
#[inline(always)]
fn rotate_lanes<T: Real>(
    q: Quat<T>,
    ang_mom: Vec3<T>,
    omega: Vec3<T>,
    inv_inertia: Vec3<T>,
    dt_s: f64,
) -> Quat<T> {
    let dtq = 0.5 * dt_s;
    let wq = Quat::omega_times(omega, q);
    let q_full = q.add(wq.scale(T::splat(dtq))).normalize();
    let mut q_half = q.add(wq.scale(T::splat(0.5 * dtq))).normalize();
    let w_half = q_half.rotate(times(inv_inertia, q_half.inverse().rotate(ang_mom)));
    q_half = q_half
        .add(Quat::omega_times(w_half, q_half).scale(T::splat(0.5 * dtq)))
        .normalize();
    q_half.scale(T::splat(2.0)).sub(q_full).normalize()
}

/// Up to [`LANES`] anisotropic bodies waiting for their Richardson rotation.
#[derive(Clone, Copy, Debug, Default)]
pub struct RichardsonBatch {
    len: usize,
    index: [usize; LANES],
    quat: [DQuat; LANES],
    ang_mom: [DVec3; LANES],
    omega: [DVec3; LANES],
    inv_inertia: [DVec3; LANES],
}

impl RichardsonBatch {
    /// Queues body `index` (orientation, angular momentum, ω at the start of the rotation and reciprocal
    /// principal moments, none of them equal to the others' as [`richardson`] needs); true when the batch
    /// is full.
    #[inline]
    pub fn push(
        &mut self,
        index: usize,
        quat: DQuat,
        ang_mom: DVec3,
        omega: DVec3,
        inv_inertia: DVec3,
    ) -> bool {
        let l = self.len;
        self.index[l] = index;
        self.quat[l] = quat;
        self.ang_mom[l] = ang_mom;
        self.omega[l] = omega;
        self.inv_inertia[l] = inv_inertia;
        self.len += 1;
        self.len == LANES
    }

    /// Rotates the queued bodies over `dt_s`, hands each `(index, new orientation)` to `done` in the order
    /// queued, and empties the batch. Lanes of a part-filled batch repeat the first body, unread.
    #[inline]
    pub fn rotate(&mut self, dt_s: f64, mut done: impl FnMut(usize, DQuat)) {
        let n = std::mem::take(&mut self.len);
        if n == 0 {
            return;
        }
        let pick = |l: usize| if l < n { l } else { 0 };
        let vec = |a: &[DVec3; LANES]| Vec3::gather(std::array::from_fn(|l| a[pick(l)]));
        let comp = |f: fn(&DQuat) -> f64| gather(std::array::from_fn(|l| f(&self.quat[pick(l)])));
        let q = Quat {
            v: Vec3 {
                x: comp(|q| q.x),
                y: comp(|q| q.y),
                z: comp(|q| q.z),
            },
            w: comp(|q| q.w),
        };
        let r = rotate_lanes(
            q,
            vec(&self.ang_mom),
            vec(&self.omega),
            vec(&self.inv_inertia),
            dt_s,
        );
        let (x, y, z, w) = (
            r.v.x.to_array(),
            r.v.y.to_array(),
            r.v.z.to_array(),
            r.w.to_array(),
        );
        for l in 0..n {
            done(self.index[l], DQuat::from_xyzw(x[l], y[l], z[l], w[l]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::integrate::richardson;

    fn bodies() -> Vec<(DQuat, DVec3, DVec3, DVec3)> {
        // Orientations, momenta and moments of all sizes and signs, from a fixed little generator.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..64)
            .map(|k| {
                let q = DQuat::from_xyzw(next(), next(), next(), next()).normalize();
                let scale = 10f64.powi(k % 7 - 3);
                let l = DVec3::new(next(), next(), next()) * scale;
                let inv = DVec3::new(1.0 + next().abs(), 2.0 + next().abs(), 3.0 + next().abs())
                    * 10f64.powi(k % 5);
                let omega = DVec3::new(next(), next(), next()) * scale * 3.0;
                (q, l, omega, inv)
            })
            .collect()
    }

    #[test]
    fn each_lane_gives_the_bits_of_the_scalar_rotation() {
        let dt = 3.7e-5;
        let all = bodies();
        // Batches of every fill, 1 to 4 bodies.
        let mut k = 0;
        let mut fill = 1;
        while k + fill <= all.len() {
            let mut batch = RichardsonBatch::default();
            for (j, &(q, l, w, inv)) in all[k..k + fill].iter().enumerate() {
                let full = batch.push(k + j, q, l, w, inv);
                assert_eq!(full, j + 1 == LANES);
            }
            let mut seen = Vec::new();
            batch.rotate(dt, |i, q_new| {
                let (q, l, w, inv) = all[i];
                let expected = richardson(q, l, w, inv, dt);
                let bits = |q: DQuat| q.to_array().map(f64::to_bits);
                assert_eq!(bits(q_new), bits(expected), "body {i}");
                seen.push(i);
            });
            assert_eq!(seen, (k..k + fill).collect::<Vec<_>>());
            k += fill;
            fill = fill % LANES + 1;
        }
        // The scalar instance too: the same formula written once.
        for &(q, l, w, inv) in &all {
            let lane = |v: DVec3| Vec3::<f64>::from(v);
            let r = rotate_lanes(
                Quat {
                    v: Vec3 {
                        x: q.x,
                        y: q.y,
                        z: q.z,
                    },
                    w: q.w,
                },
                lane(l),
                lane(w),
                lane(inv),
                dt,
            );
            let expected = richardson(q, l, w, inv, dt);
            assert_eq!(
                [r.v.x, r.v.y, r.v.z, r.w].map(f64::to_bits),
                expected.to_array().map(f64::to_bits)
            );
        }
        // An emptied batch does nothing.
        let mut empty = RichardsonBatch::default();
        empty.rotate(dt, |_, _| panic!("nothing was queued"));
    }
}
