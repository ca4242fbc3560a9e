//! The geometry stage: where two spheres, or a sphere and a wall, touch, and what their contact's
//! stages need of that (overlap, normal, relative velocity at the contact point, R*, m*).

use glam::DVec3;
use wide::{CmpLt, CmpNe};

use super::lanes::{self, Batch, LANES, Real, Vec3};
use super::{ContactScratch, Side};

/// True when two spheres, given as (x, y, z, R), overlap: |x_i − x_j| < R_i + R_j, and they are not at
/// the same point (the one case without a normal). The batched kernel evaluates only such pairs.
#[inline(always)]
pub fn spheres_touch(i: [f64; 4], j: [f64; 4]) -> bool {
    let d = [i[0] - j[0], i[1] - j[1], i[2] - j[2]];
    let sum_r = i[3] + j[3];
    let dist_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    (dist_sq < sum_r * sum_r) & (dist_sq != 0.0)
}

/// [`spheres_touch`] for [`LANES`] pairs at once, as bits: bit `l` is set when pair `l` touches. Each
/// lane does the scalar test's IEEE operations in its order, so the bits are the scalar answers.
#[inline(always)]
pub fn spheres_touch_lanes(i: [&[f64; 4]; LANES], j: [&[f64; 4]; LANES]) -> u32 {
    let [xi, yi, zi, ri] = lanes::columns_of(i);
    let [xj, yj, zj, rj] = lanes::columns_of(j);
    let (dx, dy, dz) = (xi - xj, yi - yj, zi - zj);
    let sum_r = ri + rj;
    let dist_sq = dx * dx + dy * dy + dz * dz;
    let touch = dist_sq.cmp_lt(sum_r * sum_r) & dist_sq.cmp_ne(Batch::splat(0.0));
    touch.move_mask() as u32
}

/// What a sphere pair's contacts need of its radii and masses, which never change:
/// R* = R_i R_j/(R_i + R_j), m, and √m* with m* = m_i m_j/(m_i + m_j), kg (docs/physics.md §1.2; m* of the
/// owning bodies' masses, §1.6).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairConstants<T = f64> {
    /// R*, m.
    pub r_eff_m: T,
    /// √m*, kg^½.
    pub sqrt_m_eff: T,
}

impl<T: Real> PairConstants<T> {
    /// R* and √m* of radii R_i, R_j (m) and body masses m_i, m_j (kg).
    #[inline(always)]
    pub fn of(radius_i_m: T, radius_j_m: T, mass_i_kg: T, mass_j_kg: T) -> Self {
        Self {
            r_eff_m: radius_i_m * radius_j_m / (radius_i_m + radius_j_m),
            sqrt_m_eff: (mass_i_kg * mass_j_kg / (mass_i_kg + mass_j_kg)).sqrt(),
        }
    }
}

/// Geometry stage for two overlapping spheres (see [`spheres_touch`]):
///
/// d = x_i − x_j, δn = R_i + R_j − |d|, en = d/|d|, c = R − δn/2,
/// v_tr = v_t − (c_i ω_i + c_j ω_j) × en, R* = R_i R_j/(R_i + R_j), m* = m_i m_j/(m_i + m_j)
/// (docs/physics.md §1.1, §1.2).
#[inline(always)]
pub fn sphere_sphere<T: Real>(i: &Side<T>, j: &Side<T>) -> ContactScratch<T> {
    let constants = PairConstants::of(i.radius_m, j.radius_m, i.body_mass_kg, j.body_mass_kg);
    sphere_sphere_with(i, j, constants)
}

/// [`sphere_sphere`] with the pair's R* and √m* given, computed once per pair at each layout refresh
/// (after each neighbour rebuild) by the same operations, so the same bits. On Zen 1 the two divisions
/// and the square root per contact cost the pair phase about 4 % (short bench, one thread).
#[inline(always)]
pub fn sphere_sphere_with<T: Real>(
    i: &Side<T>,
    j: &Side<T>,
    constants: PairConstants<T>,
) -> ContactScratch<T> {
    let d = i.pos - j.pos;
    let sum_r = i.radius_m + j.radius_m;
    let dist = d.length_squared().sqrt();
    let en = d.scale(T::splat(1.0) / dist);
    let delta_n = sum_r - dist;
    let half = T::splat(0.5);
    let lever_i = i.radius_m - half * delta_n;
    let lever_j = j.radius_m - half * delta_n;
    let v_rel = i.vel - j.vel;
    let vn = v_rel.dot(en);
    let vt = v_rel - en.scale(vn);
    let vtr = vt - (i.omega.scale(lever_i) + j.omega.scale(lever_j)).cross(en);
    let contact = i.pos - en.scale(lever_i);
    let zero = T::splat(0.0);
    ContactScratch {
        en,
        delta_n_m: delta_n,
        r_eff_m: constants.r_eff_m,
        sqrt_m_eff: constants.sqrt_m_eff,
        vn_m_s: vn,
        vtr_m_s: vtr,
        lever_i_m: lever_i,
        lever_j_m: lever_j,
        radius_i_m: i.radius_m,
        radius_j_m: j.radius_m,
        mass_i_kg: i.body_mass_kg,
        mass_j_kg: j.body_mass_kg,
        omega_i: i.omega,
        omega_j: j.omega,
        omega_unit_i: i.omega_unit,
        omega_unit_j: j.omega_unit,
        com_to_contact_i: contact - i.body_com,
        com_to_contact_j: contact - j.body_com,
        is_wall: false,
        sqrt_r_delta: zero,
        damping_root: zero,
        kn_n_m: zero,
        fn_elastic_n: zero,
        fn_total_n: zero,
    }
}

/// The normal (from the wall point to the centre) and overlap of a sphere (centre `pos`, radius
/// `radius_m`) against a wall surface point `closest`, or `None` when they do not touch or the centre
/// is on the point (docs/physics.md §1.1).
#[inline(always)]
pub fn sphere_point_normal(pos: DVec3, radius_m: f64, closest: DVec3) -> Option<(DVec3, f64)> {
    let d = pos - closest;
    let dist_sq = d.length_squared();
    if dist_sq >= radius_m * radius_m || dist_sq == 0.0 {
        return None;
    }
    let dist = dist_sq.sqrt();
    Some((d * (1.0 / dist), radius_m - dist))
}

/// Wall contact with a known normal and overlap: R* = R_i, m* = m_i, the wall's mass infinite
/// (docs/physics.md §1.1). Generic over the number type, so a batch of wall contacts gives each lane the
/// scalar contact's bits.
#[inline(always)]
pub fn sphere_wall_with_normal<T: Real>(
    i: &Side<T>,
    en: Vec3<T>,
    delta_n: T,
    wall_vel: Vec3<T>,
) -> ContactScratch<T> {
    let lever_i = i.radius_m - T::splat(0.5) * delta_n;
    let v_rel = i.vel - wall_vel;
    let vn = v_rel.dot(en);
    let vt = v_rel - en.scale(vn);
    let vtr = vt - i.omega.scale(lever_i).cross(en);
    let zero = T::splat(0.0);
    ContactScratch {
        en,
        delta_n_m: delta_n,
        r_eff_m: i.radius_m,
        sqrt_m_eff: i.body_mass_kg.sqrt(),
        vn_m_s: vn,
        vtr_m_s: vtr,
        lever_i_m: lever_i,
        lever_j_m: zero,
        radius_i_m: i.radius_m,
        radius_j_m: zero,
        mass_i_kg: i.body_mass_kg,
        mass_j_kg: T::splat(f64::INFINITY),
        omega_i: i.omega,
        omega_j: Vec3::zero(),
        omega_unit_i: i.omega_unit,
        omega_unit_j: Vec3::zero(),
        com_to_contact_i: i.pos - en.scale(lever_i) - i.body_com,
        com_to_contact_j: Vec3::zero(),
        is_wall: true,
        sqrt_r_delta: zero,
        damping_root: zero,
        kn_n_m: zero,
        fn_elastic_n: zero,
        fn_total_n: zero,
    }
}
