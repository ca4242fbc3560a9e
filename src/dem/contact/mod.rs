//! Contact models built from stages, LIGGGHTS style: normal → tangential → rolling.
//!
//! Each stage reads and writes one shared [`ContactScratch`] (geometry and the normal force computed
//! once per contact) and its slice of the per-contact [`ContactHistory`]. Sign conventions are those of
//! physics.md §1.1: `en` points from body j to body i, forces are those acting on i.

mod normal;
mod rolling;
mod tangential;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use normal::HertzNormal;
pub use rolling::{CdtOptions, EpsdOptions, LeverArm, RollingForce, RollingModel, RollingOmega};
pub use tangential::{CoulombReference, MindlinTangential};

use crate::dem::mixing::PairParams;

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
    /// Mass of the whole owning body (clump), kg: m* uses parent masses (physics.md §1.2).
    pub body_mass_kg: f64,
    /// Centre of mass of the owning body, m.
    pub body_com: DVec3,
}

impl ContactSide {
    /// A placeholder side: at the origin, at rest, zero size.
    pub fn at_rest() -> Self {
        Self {
            pos: DVec3::ZERO,
            vel: DVec3::ZERO,
            omega: DVec3::ZERO,
            omega_unit: DVec3::ZERO,
            radius_m: 0.0,
            body_mass_kg: 0.0,
            body_com: DVec3::ZERO,
        }
    }
}

/// Everything the stages share about one active contact.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactScratch {
    /// Unit normal from j to i.
    pub en: DVec3,
    /// Normal overlap δn, m (> 0).
    pub delta_n_m: f64,
    /// Effective radius R*, m (wall: the sphere radius).
    pub r_eff_m: f64,
    /// Effective mass m*, kg (wall: the body mass).
    pub m_eff_kg: f64,
    /// Normal relative velocity vn = (v_i − v_j)·en, m/s (< 0 approaching).
    pub vn_m_s: f64,
    /// Tangential relative velocity of the contact points, m/s.
    pub vtr_m_s: DVec3,
    /// Lever arms c = R − δn/2 from each centre to the contact point, m (c_j = 0 for a wall).
    pub lever_i_m: f64,
    /// See `lever_i_m`.
    pub lever_j_m: f64,
    /// Sphere radii, m (radius_j = 0 for a wall).
    pub radius_i_m: f64,
    /// See `radius_i_m`.
    pub radius_j_m: f64,
    /// Body masses, kg (`f64::INFINITY` for a wall).
    pub mass_i_kg: f64,
    /// See `mass_i_kg`.
    pub mass_j_kg: f64,
    /// Angular velocities of the two bodies, rad/s (zero for a wall).
    pub omega_i: DVec3,
    /// See `omega_i`.
    pub omega_j: DVec3,
    /// Unit angular velocities ω/|ω| of the two bodies (zero for ω = 0 or a wall).
    pub omega_unit_i: DVec3,
    /// See `omega_unit_i`.
    pub omega_unit_j: DVec3,
    /// Contact point minus each body's centre of mass, m.
    pub com_to_contact_i: DVec3,
    /// See `com_to_contact_i`.
    pub com_to_contact_j: DVec3,
    /// True when j is a wall.
    pub is_wall: bool,
    /// √(R* δn), m, shared by the stiffnesses.
    pub sqrt_r_delta: f64,
    /// Elastic normal stiffness kn = (4/3) E* √(R* δn), N/m.
    pub kn_n_m: f64,
    /// Elastic Hertz force kn δn, N.
    pub fn_elastic_n: f64,
    /// Total normal force including damping, N (may be < 0 at the end of a damped contact).
    pub fn_total_n: f64,
}

/// Per-contact memory carried between steps.
///
/// One struct for all model combinations so that the rolling model can be switched at run time without
/// changing the storage; the unused part stays zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Mindlin tangential spring displacement s, m.
    pub shear_m: DVec3,
    /// EPSD rolling spring torque, N·m.
    pub roll_torque_nm: DVec3,
}

impl ContactHistory {
    /// The same history seen from the other sphere of the pair: the spring displacement of i relative to
    /// j and the rolling spring torque on i both change sign when i and j swap.
    pub fn seen_from_other_side(&self) -> Self {
        Self {
            shear_m: -self.shear_m,
            roll_torque_nm: -self.roll_torque_nm,
        }
    }
}

/// ω/|ω|, zero for ω = 0 (the CDT torque direction of the EDEM variant).
#[inline]
pub fn unit_or_zero(omega: DVec3) -> DVec3 {
    let norm_sq = omega.length_squared();
    if norm_sq == 0.0 {
        DVec3::ZERO
    } else {
        omega / norm_sq.sqrt()
    }
}

/// Forces and torques of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForces {
    /// Force on i (on j: the opposite), N.
    pub force_i: DVec3,
    /// Torque of the tangential force about i's sphere centre, N·m.
    pub torque_i: DVec3,
    /// Torque of the tangential force about j's sphere centre, N·m.
    pub torque_j: DVec3,
    /// Rolling-resistance torque on body i, N·m.
    pub roll_i: DVec3,
    /// Rolling-resistance torque on body j, N·m.
    pub roll_j: DVec3,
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
    /// The LIGGGHTS `hertz tangential history rolling_friction cdt` variant (physics.md §0 switches).
    pub fn liggghts() -> Self {
        Self {
            normal: HertzNormal,
            tangential: MindlinTangential {
                coulomb_reference: CoulombReference::TotalNormalForce,
            },
            rolling: RollingModel::Cdt(CdtOptions::liggghts()),
        }
    }

    /// Runs the stages in order on one contact and returns its forces.
    #[inline(always)]
    pub fn evaluate(
        &self,
        params: &PairParams,
        scratch: &mut ContactScratch,
        history: &mut ContactHistory,
        dt_s: f64,
    ) -> PairForces {
        self.normal.apply(params, scratch);
        let ft = self
            .tangential
            .apply(params, scratch, &mut history.shear_m, dt_s);
        let (roll_i, roll_j) =
            self.rolling
                .apply(params, scratch, &mut history.roll_torque_nm, dt_s);
        let en_x_ft = scratch.en.cross(ft);
        PairForces {
            force_i: scratch.en * scratch.fn_total_n + ft,
            torque_i: -scratch.lever_i_m * en_x_ft,
            torque_j: -scratch.lever_j_m * en_x_ft,
            roll_i,
            roll_j,
        }
    }
}

/// Geometry stage for two spheres: `None` when they do not overlap.
///
/// d = x_i − x_j, δn = R_i + R_j − |d|, en = d/|d|, c = R − δn/2,
/// v_tr = v_t − (c_i ω_i + c_j ω_j) × en (physics.md §1.1).
#[inline(always)]
pub fn sphere_sphere(i: &ContactSide, j: &ContactSide) -> Option<ContactScratch> {
    let d = i.pos - j.pos;
    let sum_r = i.radius_m + j.radius_m;
    let dist_sq = d.length_squared();
    if dist_sq >= sum_r * sum_r || dist_sq == 0.0 {
        return None;
    }
    let dist = dist_sq.sqrt();
    let en = d / dist;
    let delta_n = sum_r - dist;
    let lever_i = i.radius_m - 0.5 * delta_n;
    let lever_j = j.radius_m - 0.5 * delta_n;
    let v_rel = i.vel - j.vel;
    let vn = v_rel.dot(en);
    let vt = v_rel - vn * en;
    let vtr = vt - (lever_i * i.omega + lever_j * j.omega).cross(en);
    let contact = i.pos - lever_i * en;
    Some(ContactScratch {
        en,
        delta_n_m: delta_n,
        r_eff_m: i.radius_m * j.radius_m / sum_r,
        m_eff_kg: i.body_mass_kg * j.body_mass_kg / (i.body_mass_kg + j.body_mass_kg),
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
        ..Default::default()
    })
}

/// Geometry stage for a sphere against a wall surface point `closest` moving at `wall_vel`:
/// R* = R_i, m* = m_i, en from the wall point to the centre (physics.md §1.1).
#[inline]
pub fn sphere_wall(i: &ContactSide, closest: DVec3, wall_vel: DVec3) -> Option<ContactScratch> {
    let d = i.pos - closest;
    let dist_sq = d.length_squared();
    if dist_sq >= i.radius_m * i.radius_m || dist_sq == 0.0 {
        return None;
    }
    let dist = dist_sq.sqrt();
    let en = d / dist;
    Some(sphere_wall_with_normal(i, en, i.radius_m - dist, wall_vel))
}

/// Wall contact with a known normal and overlap (one-sided planes).
#[inline]
pub fn sphere_wall_with_normal(
    i: &ContactSide,
    en: DVec3,
    delta_n: f64,
    wall_vel: DVec3,
) -> ContactScratch {
    let lever_i = i.radius_m - 0.5 * delta_n;
    let v_rel = i.vel - wall_vel;
    let vn = v_rel.dot(en);
    let vt = v_rel - vn * en;
    let vtr = vt - (lever_i * i.omega).cross(en);
    ContactScratch {
        en,
        delta_n_m: delta_n,
        r_eff_m: i.radius_m,
        m_eff_kg: i.body_mass_kg,
        vn_m_s: vn,
        vtr_m_s: vtr,
        lever_i_m: lever_i,
        lever_j_m: 0.0,
        radius_i_m: i.radius_m,
        radius_j_m: 0.0,
        mass_i_kg: i.body_mass_kg,
        mass_j_kg: f64::INFINITY,
        omega_i: i.omega,
        omega_j: DVec3::ZERO,
        omega_unit_i: i.omega_unit,
        omega_unit_j: DVec3::ZERO,
        com_to_contact_i: i.pos - lever_i * en - i.body_com,
        com_to_contact_j: DVec3::ZERO,
        is_wall: true,
        ..Default::default()
    }
}
