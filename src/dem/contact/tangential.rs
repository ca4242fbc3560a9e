//! Tangential stage: Mindlin no-slip spring with history, viscous damping, Coulomb cap.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::ContactScratch;
use super::normal::SQRT_FIVE_SIXTHS;
use crate::dem::mixing::PairParams;

/// Which normal force the Coulomb cap μs·F refers to (physics.md §0, §1.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CoulombReference {
    /// μs · F_n,elastic, as the EDEM API samples do (default; reproduces Chung & Ooi test 6).
    #[default]
    ElasticNormalForce,
    /// μs · |F_n,total| including damping, as LIGGGHTS does.
    TotalNormalForce,
}

/// Mindlin tangential spring (EDEM-HM; LIGGGHTS `tangential_model_history.h`):
///
/// - s ← s + v_tr dt, then s ← s − (s·en) en (projection onto the current tangent plane);
/// - S_t = 8 G* √(R* δn) (N/m), F_t,el = −S_t s (N);
/// - γ_t = −2 √(5/6) β √(S_t m*) (kg/s) — with S_t, not S_n as the paper's Eq. 9 prints;
/// - if |F_t,el| > μs F_ref: F_t = μs F_ref F_t,el/|F_t,el| and s = −F_t/S_t (no damping while sliding),
///   else F_t = F_t,el − γ_t v_tr.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MindlinTangential {
    /// Reference normal force of the Coulomb cap.
    #[serde(default)]
    pub coulomb_reference: CoulombReference,
}

impl MindlinTangential {
    /// Updates the spring `shear` and returns the tangential force on i, N.
    #[inline(always)]
    pub fn apply(&self, p: &PairParams, s: &ContactScratch, shear: &mut DVec3, dt_s: f64) -> DVec3 {
        let mut spring = *shear + s.vtr_m_s * dt_s;
        spring -= spring.dot(s.en) * s.en;
        let st = 8.0 * p.g_eff_pa * s.sqrt_r_delta;
        let ft_elastic = -st * spring;
        let reference = match self.coulomb_reference {
            CoulombReference::ElasticNormalForce => s.fn_elastic_n,
            CoulombReference::TotalNormalForce => s.fn_total_n.abs(),
        };
        let cap = p.static_friction * reference;
        let ft_sq = ft_elastic.length_squared();
        if ft_sq > cap * cap {
            let ft = ft_elastic * (cap / ft_sq.sqrt());
            *shear = if st > 0.0 { -ft / st } else { DVec3::ZERO };
            ft
        } else {
            *shear = spring;
            let gamma_t = -2.0 * SQRT_FIVE_SIXTHS * p.beta * (st * s.m_eff_kg).sqrt();
            ft_elastic - gamma_t * s.vtr_m_s
        }
    }
}
