//! Clump mass properties and free rigid-body rotation (docs/physics.md §4).

use glam::{DQuat, DVec3};

use super::Check;
use crate::dem::integrate::RotationScheme;
use crate::dem::{
    BodySpec, ClumpTemplate, MassProperties, PairTable, TemplateSphere, World, WorldConfig,
};

fn pair(d: f64) -> ClumpTemplate {
    ClumpTemplate {
        name: format!("pair d = {d}"),
        spheres: vec![
            TemplateSphere {
                center_m: DVec3::new(-0.5 * d, 0.0, 0.0),
                radius_m: 1.0,
            },
            TemplateSphere {
                center_m: DVec3::new(0.5 * d, 0.0, 0.0),
                radius_m: 1.0,
            },
        ],
    }
}

/// Two unit spheres, closed form of docs/physics.md §4.1: overlapping (d = 1, n = 200 grid, ±1e-4 relative)
/// and touching (d = 2, exact path, ±1e-6).
pub fn two_sphere_mass_properties() -> Vec<Check> {
    let mut checks = Vec::new();
    for (d, v, ixx, iyy, tol) in [
        (1.0, 7.068583, 3.004148, 5.213080, 1e-4),
        (2.0, 8.377580, 3.351032, 11.728613, 1e-6),
    ] {
        let label = format!("two-sphere clump r = 1, d = {d}");
        match pair(d).mass_properties(200) {
            Ok(mp) => {
                checks.push(Check::relative(
                    format!("{label}: volume"),
                    "m^3",
                    v,
                    mp.volume_m3,
                    tol,
                ));
                checks.push(Check::relative(
                    format!("{label}: I_xx"),
                    "m^5",
                    ixx,
                    mp.principal_inertia_m5.x,
                    tol,
                ));
                checks.push(Check::relative(
                    format!("{label}: I_yy"),
                    "m^5",
                    iyy,
                    mp.principal_inertia_m5.y,
                    tol,
                ));
                checks.push(Check::relative(
                    format!("{label}: I_zz"),
                    "m^5",
                    iyy,
                    mp.principal_inertia_m5.z,
                    tol,
                ));
            }
            Err(_) => checks.push(Check::absolute(
                format!("{label}: mass properties computed"),
                "-",
                1.0,
                0.0,
                0.0,
            )),
        }
    }
    checks
}

/// A body with principal moments (1, 2, 3) kg·m² spinning near its intermediate axis (the Dzhanibekov
/// flip), no contacts: over 1e5 steps |L| is held to 1e-12 and the kinetic energy to 1e-6 relative.
pub fn free_asymmetric_top() -> Vec<Check> {
    let mut checks = Vec::new();
    for scheme in [RotationScheme::Richardson, RotationScheme::NoSquish] {
        let mp = MassProperties {
            volume_m3: 1.0,
            center_of_mass_m: DVec3::ZERO,
            principal_inertia_m5: DVec3::new(1.0, 2.0, 3.0),
            template_from_principal: DQuat::IDENTITY,
            inertia_tensor_m5: glam::DMat3::from_diagonal(DVec3::new(1.0, 2.0, 3.0)),
            principal_offsets_m: vec![DVec3::ZERO],
        };
        let config = WorldConfig {
            dt_s: 1e-3,
            gravity_m_s2: DVec3::ZERO,
            rotation: scheme,
            ..Default::default()
        };
        let mut table = PairTable::default();
        let mat = table.add_material(crate::dem::Material {
            poisson: 0.3,
            shear_modulus_pa: 1e9,
            density_kg_m3: 1.0,
        });
        let mut world = World::new(table, config);
        world.add_body(&BodySpec {
            mass_properties: &mp,
            radii_m: &[0.01],
            density_kg_m3: 1.0,
            material: mat,
            position: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            omega: DVec3::new(0.01, 2.0, 0.01),
            tag: 0,
        });
        let l0 = world.bodies().ang_mom[0].length();
        let e0 = world.bodies().rotational_energy(0);
        let mut flips = 0;
        let mut sign = (world.bodies().quat[0] * DVec3::Y)
            .dot(world.bodies().ang_mom[0])
            .signum();
        for _ in 0..100_000 {
            world.step();
            let s = (world.bodies().quat[0] * DVec3::Y)
                .dot(world.bodies().ang_mom[0])
                .signum();
            if s != sign {
                flips += 1;
                sign = s;
            }
        }
        let label = format!("free asymmetric top ({scheme:?}, dt = 1 ms, 1e5 steps)");
        checks.push(Check::relative(
            format!("{label}: |L|"),
            "kg m^2/s",
            l0,
            world.bodies().ang_mom[0].length(),
            1e-12,
        ));
        checks.push(Check::relative(
            format!("{label}: kinetic energy"),
            "J",
            e0,
            world.bodies().rotational_energy(0),
            1e-6,
        ));
        // The intermediate axis is unstable: the body must flip, several times over 100 s.
        checks.push(Check::absolute(
            format!("{label}: intermediate-axis flips > 2"),
            "-",
            1.0,
            f64::from(u8::from(flips > 2)),
            0.0,
        ));
    }
    checks
}
