//! Sliding onset of a flat clump on a slowly tilted plane: tan α = μs (the paper's Eq. 1).

use glam::DVec3;

use super::Check;
use crate::dem::{ClumpTemplate, Interaction, Material, TemplateSphere};
use crate::experiment::tilt::{TiltSetup, run_tilt};

/// A 2 x 2 block of touching 12 mm coal spheres on a steel plane tilted at 0.5°/s from 3° below atan(μs).
/// After onset the block accelerates at about g (α − α_c), so it reaches the 1 mm/s onset speed within about
/// 0.15 s, i.e. 0.08° late: tolerance ±0.5°.
fn onset(mu_s: f64) -> Check {
    let coal = Material {
        poisson: 0.3,
        shear_modulus_pa: 2e8,
        density_kg_m3: 1500.0,
    };
    let steel = Material {
        poisson: 0.29,
        shear_modulus_pa: 8e8,
        density_kg_m3: 7800.0,
    };
    let r = 0.006;
    let template = ClumpTemplate {
        name: "block 2x2".into(),
        spheres: [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
            .iter()
            .map(|(x, y)| TemplateSphere {
                center_m: DVec3::new(x * r, y * r, 0.0),
                radius_m: r,
            })
            .collect(),
    };
    let interaction = Interaction {
        restitution: 0.3,
        static_friction: mu_s,
        rolling_friction: 0.0,
    };
    let label = format!("tilt onset, 2x2 block, mu_s = {mu_s}");
    let mut setup = TiltSetup::new(template, coal, steel, interaction);
    setup.dt_fraction = 0.36;
    match run_tilt(&setup) {
        Ok(r) => Check::absolute(
            format!("{label}: slide angle"),
            "deg",
            r.expected_deg,
            r.slide_angle_deg,
            0.5,
        ),
        Err(_) => Check::absolute(format!("{label}: set-up"), "-", 1.0, 0.0, 0.0),
    }
}

/// Onset at the paper's coal–steel and coal–coal static friction.
pub fn checks() -> Vec<Check> {
    vec![onset(0.38), onset(0.53)]
}
