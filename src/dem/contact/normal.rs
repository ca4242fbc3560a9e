//! Normal stage: Hertz elastic force with EDEM's viscous damping.

use serde::{Deserialize, Serialize};

use super::ContactScratch;
use crate::dem::mixing::PairParams;

/// √(5/6), the damping prefactor of EDEM's Hertz–Mindlin model.
pub(crate) const SQRT_FIVE_SIXTHS: f64 = 0.912_870_929_175_276_9;

/// Hertz normal force with damping (EDEM "Hertz–Mindlin (no slip)"; LIGGGHTS `normal_model_hertz.h`):
///
/// - S_n = 2 E* √(R* δn) (N/m), k_n = (4/3) E* √(R* δn) (N/m), F_n,el = k_n δn (N);
/// - γ_n = −2 √(5/6) β √(S_n m*) (kg/s), F_n = F_n,el − γ_n v_n (N).
///
/// Attraction at the end of a damped contact is allowed (LIGGGHTS `limitForce off`), which makes the
/// achieved restitution equal the input e exactly (physics.md §1.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HertzNormal;

impl HertzNormal {
    /// Fills `kn_n_m`, `fn_elastic_n`, `fn_total_n` and `sqrt_r_delta` of the scratch.
    #[inline(always)]
    pub fn apply(&self, p: &PairParams, s: &mut ContactScratch) {
        let sqrt_r_delta = (s.r_eff_m * s.delta_n_m).sqrt();
        let sn = 2.0 * p.e_eff_pa * sqrt_r_delta;
        let kn = (4.0 / 3.0) * p.e_eff_pa * sqrt_r_delta;
        let gamma_n = -2.0 * SQRT_FIVE_SIXTHS * p.beta * (sn * s.m_eff_kg).sqrt();
        s.sqrt_r_delta = sqrt_r_delta;
        s.kn_n_m = kn;
        s.fn_elastic_n = kn * s.delta_n_m;
        s.fn_total_n = s.fn_elastic_n - gamma_n * s.vn_m_s;
    }
}
