//! Contact models built from stages, LIGGGHTS style: normal → tangential → rolling.
//!
//! Each stage reads and writes one shared [`ContactScratch`] (geometry and the normal force computed
//! once per contact) and its slice of the per-contact [`ContactHistory`]. Sign conventions are those of
//! docs/physics.md §1.1: `en` points from body j to body i, forces are those acting on i.

mod geometry;
mod history;
pub mod lanes;
mod normal;
mod rolling;
mod tangential;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use geometry::{
    PairConstants, sphere_point_normal, sphere_sphere, sphere_sphere_with, sphere_wall_with_normal,
    spheres_touch, spheres_touch_lanes,
};
pub use history::{ContactHistory, HistoryColumns, HistoryLanes, HistoryRows};
pub use normal::HertzNormal;
pub use rolling::{
    CdtOptions, EpsdOptions, LeverArm, RollingForce, RollingModel, RollingOmega, RollingTorques,
};
pub use tangential::{CoulombReference, MindlinTangential};

use crate::dem::mixing::PairParams;
use lanes::{Batch, LANES, Real, Row, Vec3, columns, gather};

/// The state of one side of a contact, as the geometry stage needs it.
#[derive(Clone, Copy, Debug)]
pub struct ContactSide {
    /// Sphere-element centre, m.
    pub pos: DVec3,
    /// Velocity of the sphere-element centre, m/s.
    pub vel: DVec3,
    /// Angular velocity of the owning body, rad/s.
    pub omega: DVec3,
    /// ω/|ω| of the owning body (zero when ω = 0), computed once per body and step for the rolling stage.
    pub omega_unit: DVec3,
    /// Sphere-element radius, m.
    pub radius_m: f64,
    /// Mass of the whole owning body (clump), kg: m* uses parent masses (docs/physics.md §1.2).
    pub body_mass_kg: f64,
    /// Centre of mass of the owning body, m.
    pub body_com: DVec3,
}

/// Everything the stages share about one active contact (or, with `T` = [`Batch`], about
/// [`LANES`](lanes::LANES) contacts at once).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactScratch<T = f64> {
    /// Unit normal from j to i.
    pub en: Vec3<T>,
    /// Normal overlap δn, m (> 0).
    pub delta_n_m: T,
    /// Effective radius R*, m (wall: the sphere radius).
    pub r_eff_m: T,
    /// √m* of the effective mass m*, kg^½ (wall: m* = the body mass).
    pub sqrt_m_eff: T,
    /// Normal relative velocity vn = (v_i − v_j)·en, m/s (< 0 approaching).
    pub vn_m_s: T,
    /// Tangential relative velocity of the contact points, m/s.
    pub vtr_m_s: Vec3<T>,
    /// Lever arms c = R − δn/2 from each centre to the contact point, m (c_j = 0 for a wall).
    pub lever_i_m: T,
    /// See `lever_i_m`.
    pub lever_j_m: T,
    /// Sphere radii, m (radius_j = 0 for a wall).
    pub radius_i_m: T,
    /// See `radius_i_m`.
    pub radius_j_m: T,
    /// Body masses, kg (`f64::INFINITY` for a wall).
    pub mass_i_kg: T,
    /// See `mass_i_kg`.
    pub mass_j_kg: T,
    /// Angular velocities of the two bodies, rad/s (zero for a wall).
    pub omega_i: Vec3<T>,
    /// See `omega_i`.
    pub omega_j: Vec3<T>,
    /// Unit angular velocities ω/|ω| of the two bodies (zero for ω = 0 or a wall).
    pub omega_unit_i: Vec3<T>,
    /// See `omega_unit_i`.
    pub omega_unit_j: Vec3<T>,
    /// Contact point minus each body's centre of mass, m.
    pub com_to_contact_i: Vec3<T>,
    /// See `com_to_contact_i`.
    pub com_to_contact_j: Vec3<T>,
    /// True when j is a wall (the same for every lane: pairs and walls are batched apart).
    pub is_wall: bool,
    /// √(R* δn), m, shared by the stiffnesses.
    pub sqrt_r_delta: T,
    /// (√(R* δn) m*)^½, (m·kg)^½, shared by the two damping coefficients (see [`Coefficients`]).
    pub damping_root: T,
    /// Elastic normal stiffness kn = (4/3) E* √(R* δn), N/m.
    pub kn_n_m: T,
    /// Elastic Hertz force kn δn, N.
    pub fn_elastic_n: T,
    /// Total normal force including damping, N (may be < 0 at the end of a damped contact).
    pub fn_total_n: T,
}

/// The pair parameters the stages read, per lane: [`PairParams`] with the damping prefactors worked out
/// once per material pair instead of once per contact.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients<T = f64> {
    /// Effective Young's modulus E*, Pa.
    pub e_eff_pa: T,
    /// Effective shear modulus G*, Pa.
    pub g_eff_pa: T,
    /// −2 √(5/6) β √(2 E*), so that γ_n = this · (√(R* δn) m*)^½ equals −2 √(5/6) β √(S_n m*) with
    /// S_n = 2 E* √(R* δn), Pa^½ (≥ 0 because β ≤ 0).
    pub normal_damping: T,
    /// −2 √(5/6) β √(8 G*): the same for γ_t with S_t = 8 G* √(R* δn).
    pub tangential_damping: T,
    /// Coulomb friction coefficient μs.
    pub static_friction: T,
    /// Rolling friction coefficient μr.
    pub rolling_friction: T,
}

impl From<&PairParams> for Coefficients<f64> {
    fn from(p: &PairParams) -> Self {
        let prefactor = -2.0 * normal::SQRT_FIVE_SIXTHS * p.beta;
        Self {
            e_eff_pa: p.e_eff_pa,
            g_eff_pa: p.g_eff_pa,
            normal_damping: prefactor * (2.0 * p.e_eff_pa).sqrt(),
            tangential_damping: prefactor * (8.0 * p.g_eff_pa).sqrt(),
            static_friction: p.static_friction,
            rolling_friction: p.rolling_friction,
        }
    }
}

impl Coefficients<Batch> {
    /// The same coefficients in every lane.
    #[inline(always)]
    pub fn splat(p: &Coefficients) -> Self {
        Self::gather([p; LANES])
    }

    /// The coefficients of material pairs `kinds` (indices in `dense`), one per lane: usually one
    /// material pair throughout, so its coefficients once instead of four lanes packed.
    #[inline(always)]
    pub fn of_kinds(dense: &[Coefficients], kinds: [usize; LANES]) -> Self {
        if kinds.iter().all(|&q| q == kinds[0]) {
            Self::splat(&dense[kinds[0]])
        } else {
            Self::gather(kinds.map(|q| &dense[q]))
        }
    }

    /// The coefficients of each lane's pair, packed.
    #[inline(always)]
    pub fn gather(p: [&Coefficients; LANES]) -> Self {
        Self {
            e_eff_pa: gather(p.map(|q| q.e_eff_pa)),
            g_eff_pa: gather(p.map(|q| q.g_eff_pa)),
            normal_damping: gather(p.map(|q| q.normal_damping)),
            tangential_damping: gather(p.map(|q| q.tangential_damping)),
            static_friction: gather(p.map(|q| q.static_friction)),
            rolling_friction: gather(p.map(|q| q.rolling_friction)),
        }
    }
}

/// ω/|ω|, zero for ω = 0 (the CDT torque direction of the EDEM variant): [`unit_or_zero_lanes`] of
/// one vector, its three quotients in one packed division.
///
/// Why packed: this runs once per body and step, and as three scalar divisions after the square root
/// it keeps the divider busy long enough that the fused pass of lone spheres stalls on it (about a
/// third of that pass's profile samples). Each lane is the IEEE quotient of the
/// scalar code, so the bits are the same.
#[inline(always)]
pub fn unit_or_zero(omega: DVec3) -> DVec3 {
    let norm_sq = Vec3::from(omega).length_squared();
    if norm_sq == 0.0 {
        return DVec3::ZERO;
    }
    let [x, y, z, _] =
        (Batch::new([omega.x, omega.y, omega.z, 0.0]) / Batch::splat(norm_sq.sqrt())).to_array();
    DVec3::new(x, y, z)
}

/// Sets each record's ω̂ row to [`unit_or_zero`] of its ω row, [`LANES`] records at a time.
///
/// Why in lanes: in the fused pass of lone spheres, one sphere's ω̂ (a scalar square root, then a packed
/// division) held about half of that pass's cpu-clock samples, the samples right after the square root
/// about 23 % and right after the division about 26 % (on Zen 1, whose divider takes one of them at a
/// time). Here four spheres share one packed square root and three packed divisions, which takes about
/// 3 ns per sphere-step off gather and walls (short bench, one thread). Each lane does the
/// scalar function's IEEE operations, so the bits are the same.
#[inline(always)]
pub fn write_omega_units(records: &mut [SideRows]) {
    let mut quads = records.chunks_exact_mut(LANES);
    for quad in &mut quads {
        let [x, y, z, _] = lanes::columns_of([
            &quad[0].omega_material.0,
            &quad[1].omega_material.0,
            &quad[2].omega_material.0,
            &quad[3].omega_material.0,
        ]);
        let units = lanes::rows(unit_or_zero_lanes(Vec3 { x, y, z }));
        for (record, unit) in quad.iter_mut().zip(units) {
            record.omega_unit = unit;
        }
    }
    for record in quads.into_remainder() {
        record.omega_unit = Row::new(unit_or_zero(record.omega_material.vector()), 0.0);
    }
}

/// [`unit_or_zero`] lane by lane.
#[inline(always)]
pub fn unit_or_zero_lanes<T: Real>(omega: Vec3<T>) -> Vec3<T> {
    let norm_sq = omega.length_squared();
    lanes::choose::<T, _>(norm_sq.equal(T::splat(0.0)), Vec3::zero, || {
        omega.divided_by(norm_sq.sqrt())
    })
}

/// Forces and torques of one contact (or of each lane's contact).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForces<T = f64> {
    /// Force on i (on j: the opposite), N.
    pub force_i: Vec3<T>,
    /// Torque of the tangential force about i's sphere centre, N·m.
    pub torque_i: Vec3<T>,
    /// Torque of the tangential force about j's sphere centre, N·m.
    pub torque_j: Vec3<T>,
    /// Rolling-resistance torque on body i, N·m (zero when the model gives sizes, below).
    pub roll_i: Vec3<T>,
    /// Rolling-resistance torque on body j, N·m (zero when the model gives sizes).
    pub roll_j: Vec3<T>,
    /// For a model whose rolling torques lie along each body's own ω̂ ([`RollingModel::along_own_omega`]),
    /// the torque on body i as a multiple of ω̂_i, N·m (else zero; see [`RollingTorques`]).
    pub roll_size_i: T,
    /// The same for body j.
    pub roll_size_j: T,
}

/// The composed contact model: Hertz normal, Mindlin tangential with history, a rolling model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactModel {
    /// Normal stage.
    #[serde(default)]
    pub normal: HertzNormal,
    /// Tangential stage.
    #[serde(default)]
    pub tangential: MindlinTangential,
    /// Rolling stage.
    #[serde(default)]
    pub rolling: RollingModel,
}

impl ContactModel {
    /// EDEM's Hertz–Mindlin (no slip) with its standard rolling friction: the default model, spelt out
    /// as a constant so that the pair kernel can be compiled for it alone (`pair_kernel.rs`).
    pub const EDEM: Self = Self {
        normal: HertzNormal,
        tangential: MindlinTangential {
            coulomb_reference: CoulombReference::ElasticNormalForce,
        },
        rolling: RollingModel::Cdt(CdtOptions {
            omega: RollingOmega::Own,
            force: RollingForce::Total,
            lever_arm: LeverArm::ElementRadius,
            remove_torsion: false,
        }),
    };

    /// The LIGGGHTS `hertz tangential history rolling_friction cdt` variant (docs/physics.md §0 switches).
    pub fn liggghts() -> Self {
        Self {
            normal: HertzNormal,
            tangential: MindlinTangential {
                coulomb_reference: CoulombReference::TotalNormalForce,
            },
            rolling: RollingModel::Cdt(CdtOptions::liggghts()),
        }
    }

    /// True when a stage reads the contact point relative to the body centres (the CDT lever arm
    /// `contact_to_com`).
    pub fn needs_body_centres(&self) -> bool {
        matches!(
            self.rolling,
            RollingModel::Cdt(CdtOptions {
                lever_arm: LeverArm::ContactToCom,
                ..
            })
        )
    }

    /// True when the rolling stage gives torque vectors ([`PairForces::roll_i`]), false when it gives
    /// none or only sizes along each body's ω̂ ([`PairForces::roll_size_i`]).
    pub fn rolling_vectors(&self) -> bool {
        !matches!(self.rolling, RollingModel::None) && !self.rolling.along_own_omega()
    }

    /// What the stages read of a contact side beyond its motion and size.
    pub fn side_fields(&self) -> SideFields {
        SideFields {
            body_centre: self.needs_body_centres(),
            omega_unit: self.rolling.reads_omega_unit(),
        }
    }

    /// Runs the stages in order on one contact (or a batch) and returns its forces.
    #[inline(always)]
    pub fn evaluate<T: Real>(
        &self,
        params: &Coefficients<T>,
        scratch: &mut ContactScratch<T>,
        history: &mut HistoryLanes<T>,
        dt_s: f64,
    ) -> PairForces<T> {
        let dt = T::splat(dt_s);
        self.normal.apply(params, scratch);
        let ft = self
            .tangential
            .apply(params, scratch, &mut history.shear_m, dt);
        let roll = self
            .rolling
            .apply(params, scratch, &mut history.roll_torque_nm, dt);
        let en_x_ft = scratch.en.cross(ft);
        PairForces {
            force_i: scratch.en.scale(scratch.fn_total_n) + ft,
            torque_i: en_x_ft.scale(scratch.lever_i_m.negate()),
            torque_j: en_x_ft.scale(scratch.lever_j_m.negate()),
            roll_i: roll.roll_i,
            roll_j: roll.roll_j,
            roll_size_i: roll.size_i,
            roll_size_j: roll.size_j,
        }
    }
}

/// Where a kernel takes its contact model from: a value read at run time, or [`EdemModel`], a constant
/// whose switches the compiler resolves, leaving one straight path through the stages (the pair kernel
/// has a copy for each; a wall-stage copy measured slower, `src/dem/README.md`).
pub(crate) trait ModelSource: Copy {
    /// The model.
    fn model(self) -> ContactModel;
}

impl ModelSource for &ContactModel {
    #[inline(always)]
    fn model(self) -> ContactModel {
        *self
    }
}

/// The default model, [`ContactModel::EDEM`], known when a kernel is compiled.
#[derive(Clone, Copy)]
pub(crate) struct EdemModel;

impl ModelSource for EdemModel {
    #[inline(always)]
    fn model(self) -> ContactModel {
        ContactModel::EDEM
    }
}

/// One side of a contact in the stages' number type.
#[derive(Clone, Copy, Debug)]
pub struct Side<T> {
    /// Sphere-element centre, m.
    pub pos: Vec3<T>,
    /// Velocity of the sphere-element centre, m/s.
    pub vel: Vec3<T>,
    /// Angular velocity of the owning body, rad/s.
    pub omega: Vec3<T>,
    /// ω/|ω| of the owning body.
    pub omega_unit: Vec3<T>,
    /// Sphere-element radius, m.
    pub radius_m: T,
    /// Mass of the whole owning body, kg.
    pub body_mass_kg: T,
    /// Centre of mass of the owning body, m.
    pub body_com: Vec3<T>,
}

impl From<&ContactSide> for Side<f64> {
    #[inline(always)]
    fn from(c: &ContactSide) -> Self {
        Self {
            pos: c.pos.into(),
            vel: c.vel.into(),
            omega: c.omega.into(),
            omega_unit: c.omega_unit.into(),
            radius_m: c.radius_m,
            body_mass_kg: c.body_mass_kg,
            body_com: c.body_com.into(),
        }
    }
}

/// One contact side in [`Row`]s, the record the pair kernel keeps per slot: four slots' records become
/// a [`Side<Batch>`] by transposes ([`Side::from_rows`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideRows {
    /// Sphere-element centre (m) and radius (m).
    pub ball: Row,
    /// Velocity of the element centre (m/s) and the mass of the owning body (kg).
    pub vel_mass: Row,
    /// Angular velocity of the owning body (rad/s) and the element's material index.
    pub omega_material: Row,
    /// ω/|ω| of the owning body (fourth value unused).
    pub omega_unit: Row,
    /// Centre of mass of the owning body, m (fourth value unused).
    pub body_com: Row,
}

impl SideRows {
    /// The rows of `side`, made of material `material`: all five ([`SideRows::write`] with every field).
    #[inline(always)]
    pub fn new(side: &ContactSide, material: usize) -> Self {
        let mut rows = Self::default();
        let all = SideFields {
            body_centre: true,
            omega_unit: true,
        };
        rows.write(side, material, all);
        rows
    }

    /// Stores the rows of `side` that are read before the next store: always the ball, velocity and ω
    /// rows, ω̂ and the body centre only when `fields` asks for them (the others keep stale values, which
    /// nothing reads: [`Side::from_rows`] takes the same `fields`). For the default model that is 96 of
    /// the record's 160 bytes.
    #[inline(always)]
    pub fn write(&mut self, side: &ContactSide, material: usize, fields: SideFields) {
        self.ball = Row::new(side.pos, side.radius_m);
        self.vel_mass = Row::new(side.vel, side.body_mass_kg);
        // A material index is a small integer, exact as an f64.
        self.omega_material = Row::new(side.omega, material as f64);
        if fields.omega_unit {
            self.omega_unit = Row::new(side.omega_unit, 0.0);
        }
        if fields.body_centre {
            self.body_com = Row::new(side.body_com, 0.0);
        }
    }

    /// The element's material index.
    #[inline(always)]
    pub fn material(&self) -> usize {
        self.omega_material.0[3] as usize
    }
}

/// The optional parts of a contact side that a model reads ([`ContactModel::side_fields`]); the pair
/// kernel transposes only those (the others are left zero).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SideFields {
    /// The centre of mass of the owning body.
    pub body_centre: bool,
    /// ω/|ω| of the owning body.
    pub omega_unit: bool,
}

impl Side<Batch> {
    /// Each lane's side, transposed from its rows; the body centre and ω̂ only when `fields` asks for
    /// them (else zero: the default model reads neither).
    #[inline(always)]
    pub fn from_rows(r: [&SideRows; LANES], fields: SideFields) -> Self {
        let vector = |c: [Batch; 4]| Vec3 {
            x: c[0],
            y: c[1],
            z: c[2],
        };
        let ball = columns(r.map(|s| &s.ball));
        let vel_mass = columns(r.map(|s| &s.vel_mass));
        Self {
            pos: vector(ball),
            vel: vector(vel_mass),
            omega: vector(columns(r.map(|s| &s.omega_material))),
            omega_unit: if fields.omega_unit {
                vector(columns(r.map(|s| &s.omega_unit)))
            } else {
                Vec3::zero()
            },
            radius_m: ball[3],
            body_mass_kg: vel_mass[3],
            body_com: if fields.body_centre {
                vector(columns(r.map(|s| &s.body_com)))
            } else {
                Vec3::zero()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched touch test answers as the scalar one, lane by lane, also at the edges: spheres just
    /// touching, just apart, at exactly R_i + R_j (binary fractions, so the distance is exact), at the
    /// same point, and with a NaN coordinate.
    #[test]
    fn batched_touch_test_is_the_scalar_test_lane_by_lane() {
        let r = 0.006;
        let i = [0.1, -0.2, 0.3, r];
        let at = |dx: f64| [0.1 + dx, -0.2, 0.3, r];
        let cases = [
            (i, at(2.0 * r * (1.0 - 1e-12))),
            (i, at(2.0 * r * (1.0 + 1e-12))),
            ([0.0, 0.0, 0.0, 0.25], [0.5, 0.0, 0.0, 0.25]),
            (i, at(0.0)),
            (i, [f64::NAN, -0.2, 0.3, r]),
            (i, at(0.5 * r)),
            (i, [0.1, -0.2 + 1.5 * r, 0.3 + 1.5 * r, r]),
            (i, [0.1, -0.2, 0.3 - 0.7 * r, 0.5 * r]),
        ];
        for group in cases.chunks(LANES) {
            let i: [[f64; 4]; LANES] = std::array::from_fn(|l| group[l].0);
            let j: [[f64; 4]; LANES] = std::array::from_fn(|l| group[l].1);
            let bits = spheres_touch_lanes(i.each_ref(), j.each_ref());
            for l in 0..LANES {
                let scalar = spheres_touch(i[l], j[l]);
                assert_eq!(bits >> l & 1 == 1, scalar, "lane {l}: {:?}", group[l]);
            }
        }
        // The cases hold both answers, so the comparison could fail either way.
        let answers: Vec<bool> = cases.iter().map(|&(i, j)| spheres_touch(i, j)).collect();
        assert!(answers.contains(&true) && answers.contains(&false));
    }

    /// The rolling spring's column is there exactly while the model has the spring, and a spring that
    /// comes back starts from zero.
    #[test]
    fn the_rolling_column_exists_only_with_the_spring() {
        let mut h = HistoryColumns::default();
        h.resize(3);
        h.keep_spring(true);
        h.roll_torque_nm[1] = DVec3::X;
        h.shear_m[1] = DVec3::Y;
        h.keep_spring(true);
        h.resize(4);
        assert_eq!(h.get(1).roll_torque_nm, DVec3::X);
        assert_eq!(h.roll_torque_nm.len(), 4);
        h.resize(3);
        h.keep_spring(false);
        assert!(h.roll_torque_nm.is_empty());
        assert_eq!(
            h.get(1),
            ContactHistory {
                shear_m: DVec3::Y,
                roll_torque_nm: DVec3::ZERO
            }
        );
        let mut rows = HistoryRows {
            shear_m: &mut h.shear_m,
            roll_torque_nm: &mut h.roll_torque_nm,
        };
        rows.set(
            2,
            ContactHistory {
                shear_m: DVec3::Z,
                roll_torque_nm: DVec3::X,
            },
        );
        assert_eq!(h.get(2).shear_m, DVec3::Z);
        h.keep_spring(true);
        assert_eq!(h.roll_torque_nm, vec![DVec3::ZERO; 3]);
    }

    /// The packed ω/|ω| gives the bits of the lane-generic one, which the contact stages use.
    #[test]
    fn packed_unit_vector_is_the_lane_generic_one() {
        for w in [
            DVec3::new(0.3, -7.0, 1e-9),
            DVec3::new(-0.0, 0.0, 5e-310),
            DVec3::new(1e154, -3e153, 2e150),
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::ZERO,
        ] {
            let generic: DVec3 = unit_or_zero_lanes(Vec3::from(w)).into();
            assert_eq!(
                unit_or_zero(w).to_array().map(f64::to_bits),
                generic.to_array().map(f64::to_bits),
                "{w:?}"
            );
        }
    }

    /// ω̂ written four records at a time gives each record the bits of the scalar ω/|ω|, for every
    /// length of the run (whole quads, a remainder, both), with zero, tiny, huge and mixed-sign ω in
    /// one quad, and leaves the ω rows alone.
    #[test]
    fn omega_units_in_lanes_are_the_scalar_ones() {
        let omegas = [
            DVec3::new(0.3, -7.0, 1e-9),
            DVec3::ZERO,
            DVec3::new(-0.0, 0.0, 5e-310),
            DVec3::new(1e154, -3e153, 2e150),
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(-2.5, 0.0, 4.0),
            DVec3::ZERO,
            DVec3::new(6.0, -1e-3, -8.0),
            DVec3::new(1e-200, 3e-201, -1e-199),
        ];
        for n in 0..=omegas.len() {
            let mut records: Vec<SideRows> = omegas[..n]
                .iter()
                .enumerate()
                .map(|(m, &w)| SideRows {
                    omega_material: Row::new(w, m as f64),
                    omega_unit: Row::new(DVec3::splat(f64::NAN), 9.0),
                    ..Default::default()
                })
                .collect();
            write_omega_units(&mut records);
            for (r, &w) in records.iter().zip(&omegas[..n]) {
                let bits = |v: DVec3| v.to_array().map(f64::to_bits);
                assert_eq!(
                    bits(r.omega_unit.vector()),
                    bits(unit_or_zero(w)),
                    "{n}: {w:?}"
                );
                assert_eq!(bits(r.omega_material.vector()), bits(w));
            }
        }
    }

    /// The pair kernel's copy for the default model is compiled from this constant.
    #[test]
    fn the_edem_constant_is_the_default_model() {
        assert_eq!(ContactModel::EDEM, ContactModel::default());
    }
}
