//! CDT rolling friction against analytic decelerations (docs/physics.md §1.5; LIGGGHTS feature probes F5, F6).

use glam::{DQuat, DVec3};

use super::Check;
use crate::dem::contact::{CdtOptions, ContactModel, LeverArm, RollingModel};
use crate::dem::walls::{Wall, WallShape};
use crate::dem::{BodySpec, ClumpTemplate, Interaction, Material, PairTable, World, WorldConfig};

fn coal() -> Material {
    Material {
        poisson: 0.3,
        shear_modulus_pa: 2e8,
        density_kg_m3: 1500.0,
    }
}

fn steel() -> Material {
    Material {
        poisson: 0.29,
        shear_modulus_pa: 8e8,
        density_kg_m3: 7800.0,
    }
}

/// Equilibrium Hertz overlap under a normal load F: δ = (F / ((4/3) E* √R*))^(2/3), m.
fn hertz_overlap(force_n: f64, e_eff: f64, r_eff: f64) -> f64 {
    (force_n / (4.0 / 3.0 * e_eff * r_eff.sqrt())).powf(2.0 / 3.0)
}

/// A 25 mm coal sphere rolling without slip at 0.5 m/s on a steel plane, μr = 0.03, μs = 0.5:
/// v̇ = −(5/7) μr g R_arm / R (sphere, I = 0.4 m R²), ±1 %.
fn rolling_sphere(label: &str, model: ContactModel, arm_of: fn(f64, f64) -> f64) -> Check {
    let r = 0.0125;
    let (mu_r, g, v0) = (0.03, 9.81, 0.5);
    let mut table = PairTable::default();
    let c = table.add_material(coal());
    let s = table.add_material(steel());
    table.set_interaction(
        c,
        s,
        &Interaction {
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: mu_r,
        },
    );
    let e_eff = table.get(c, s).map(|p| p.e_eff_pa).unwrap_or(0.0);
    let mp = match ClumpTemplate::sphere(r).mass_properties(1) {
        Ok(mp) => mp,
        Err(_) => return Check::absolute(format!("{label}: set-up"), "-", 1.0, 0.0, 0.0),
    };
    let mass = mp.volume_m3 * coal().density_kg_m3;
    let delta = hertz_overlap(mass * g, e_eff, r);
    let config = WorldConfig {
        dt_s: 1e-5,
        model,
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
    world.add_body(&BodySpec {
        mass_properties: &mp,
        radii_m: &[r],
        density_kg_m3: coal().density_kg_m3,
        material: c,
        position: DVec3::new(0.0, 0.0, r - delta),
        orientation: DQuat::IDENTITY,
        velocity: DVec3::new(v0, 0.0, 0.0),
        omega: DVec3::new(0.0, v0 / (r - delta), 0.0),
        tag: 0,
    });
    // Measure between 0.1 s and 0.5 s, well before the stop (about 2.4 s).
    let (t1, t2) = (0.1, 0.5);
    let mut v1 = f64::NAN;
    while world.time_s < t2 {
        world.step();
        if v1.is_nan() && world.time_s >= t1 {
            v1 = world.bodies().vel[0].x;
        }
    }
    let decel = (v1 - world.bodies().vel[0].x) / (world.time_s - t1);
    let expected = 5.0 / 7.0 * mu_r * g * arm_of(r, delta) / r;
    Check::relative(
        format!("{label}: deceleration"),
        "m/s^2",
        expected,
        decel,
        1e-2,
    )
}

/// Two 25 mm coal spheres pressed together with 1 N, counter-spinning at 20 rad/s about an axis normal to
/// the line of centres (no tangential slip): ω̇ = μr F R_arm / (0.4 m R²), ±1 %.
fn counter_rotating(label: &str, model: ContactModel, arm_of: fn(f64) -> f64) -> Check {
    let r = 0.0125;
    let (mu_r, force, w0) = (0.03, 1.0, 20.0);
    let mut table = PairTable::default();
    let c = table.add_material(coal());
    table.set_interaction(
        c,
        c,
        &Interaction {
            restitution: 0.3,
            static_friction: 0.5,
            rolling_friction: mu_r,
        },
    );
    let e_eff = table.get(c, c).map(|p| p.e_eff_pa).unwrap_or(0.0);
    let mp = match ClumpTemplate::sphere(r).mass_properties(1) {
        Ok(mp) => mp,
        Err(_) => return Check::absolute(format!("{label}: set-up"), "-", 1.0, 0.0, 0.0),
    };
    let mass = mp.volume_m3 * coal().density_kg_m3;
    let delta = hertz_overlap(force, e_eff, 0.5 * r);
    let config = WorldConfig {
        dt_s: 1e-5,
        gravity_m_s2: DVec3::ZERO,
        model,
        skin_m: 1e-3,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    for sign in [1.0, -1.0] {
        let ball = world.add_body(&BodySpec {
            mass_properties: &mp,
            radii_m: &[r],
            density_kg_m3: coal().density_kg_m3,
            material: c,
            position: DVec3::new(0.0, 0.0, sign * (r - 0.5 * delta)),
            orientation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            omega: DVec3::new(sign * w0, 0.0, 0.0),
            tag: 0,
        });
        world.set_applied_force(ball, DVec3::new(0.0, 0.0, -sign * force));
    }
    let (t1, t2) = (0.005, 0.02);
    let mut w1 = f64::NAN;
    while world.time_s < t2 {
        world.step();
        if w1.is_nan() && world.time_s >= t1 {
            w1 = world.bodies().omega[0].x;
        }
    }
    let decel = (w1 - world.bodies().omega[0].x) / (world.time_s - t1);
    let expected = mu_r * force * arm_of(r) / (0.4 * mass * r * r);
    Check::relative(
        format!("{label}: angular deceleration"),
        "rad/s^2",
        expected,
        decel,
        1e-2,
    )
}

/// All CDT checks: EDEM default lever arms and the LIGGGHTS variant.
pub fn checks() -> Vec<Check> {
    let edem = ContactModel::default();
    let to_com = ContactModel {
        rolling: RollingModel::Cdt(CdtOptions {
            lever_arm: LeverArm::ContactToCom,
            ..CdtOptions::default()
        }),
        ..ContactModel::default()
    };
    let liggghts = ContactModel::liggghts();
    vec![
        rolling_sphere(
            "CDT sphere rolling on a plane, EDEM (element radius)",
            edem,
            |r, _| r,
        ),
        rolling_sphere(
            "CDT sphere rolling on a plane, contact-to-COM lever",
            to_com,
            |r, d| r - 0.5 * d,
        ),
        rolling_sphere(
            "CDT sphere rolling on a plane, LIGGGHTS (wall R* = R)",
            liggghts,
            |r, _| r,
        ),
        counter_rotating(
            "CDT counter-rotating pair, EDEM (own omega, element radius)",
            edem,
            |r| r,
        ),
        counter_rotating(
            "CDT counter-rotating pair, LIGGGHTS (relative omega, R* = R/2)",
            liggghts,
            |r| 0.5 * r,
        ),
    ]
}
