//! Sliding onset of a flat clump on a slowly tilted plane: tan α = μs (the paper's Eq. 1).

use glam::{DQuat, DVec3};

use super::Check;
use crate::dem::walls::{Wall, WallShape};
use crate::dem::{
    BodySpec, ClumpTemplate, Interaction, Material, PairTable, TemplateSphere, World, WorldConfig,
};

/// Tilt rate of the plane, rad/s (0.5°/s: the lag after onset is under 0.1°, see below).
const TILT_RATE_RAD_S: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Down-slope speed that marks the onset of sliding, m/s.
const ONSET_SPEED_M_S: f64 = 1e-3;

/// A 2 x 2 block of touching 12 mm coal spheres on a steel plane; gravity is turned about the y axis at
/// 0.5°/s starting 3° below atan(μs). After onset the block accelerates at about g (α − α_c), so it reaches
/// 1 mm/s within about 0.15 s, i.e. 0.08° late: tolerance ±0.5°.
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
    let mut table = PairTable::default();
    let c = table.add_material(coal);
    let s = table.add_material(steel);
    table.set_interaction(
        c,
        s,
        &Interaction {
            restitution: 0.3,
            static_friction: mu_s,
            rolling_friction: 0.0,
        },
    );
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
    let label = format!("tilt onset, 2x2 block, mu_s = {mu_s}");
    let Ok(mp) = template.mass_properties(100) else {
        return Check::absolute(format!("{label}: set-up"), "-", 1.0, 0.0, 0.0);
    };
    let alpha_c = mu_s.atan();
    let gravity_at = |alpha: f64| 9.81 * DVec3::new(alpha.sin(), 0.0, -alpha.cos());
    let mut alpha = alpha_c - 3f64.to_radians();
    let dt = 2e-5;
    let config = WorldConfig {
        dt_s: dt,
        gravity_m_s2: gravity_at(alpha),
        skin_m: 1e-3,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    world.add_wall(Wall::fixed(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        s,
    ));
    // The template's principal frame may be turned; orient the body so its spheres lie in the plane again.
    world.add_body(&BodySpec {
        mass_properties: &mp,
        radii_m: &[r; 4],
        density_kg_m3: coal.density_kg_m3,
        material: c,
        position: DVec3::new(0.0, 0.0, r * 0.999),
        orientation: DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        omega: DVec3::ZERO,
        tag: 0,
    });
    // Let it settle under the initial tilt.
    for _ in 0..(0.1 / dt) as usize {
        world.step();
    }
    let limit = alpha_c + 5f64.to_radians();
    while alpha < limit && world.bodies.vel[0].x < ONSET_SPEED_M_S {
        alpha += TILT_RATE_RAD_S * dt;
        world.config.gravity_m_s2 = gravity_at(alpha);
        world.step();
    }
    Check::absolute(
        format!("{label}: slide angle"),
        "deg",
        alpha_c.to_degrees(),
        alpha.to_degrees(),
        0.5,
    )
}

/// Onset at the paper's coal–steel and coal–coal static friction.
pub fn checks() -> Vec<Check> {
    vec![onset(0.38), onset(0.53)]
}
