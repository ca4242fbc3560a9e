//! The EPSD rolling spring must live from step to step, for sphere pairs and for walls.
//!
//! Its history has a column of its own, kept only for models with the spring (`HistoryColumns`), so the
//! default model does not stream it. These tests catch a world that loses it: a slow spin held back by
//! an elastic rolling spring swings back (the spin reverses), while without the spring's memory only
//! the viscous part acts and the spin decays without ever changing sign.
//!
//! The numbers, for 25 mm coal spheres, μr = 0.03, damping ratio 0.3 (docs/physics.md §1.5): pressed together
//! with 1 N, k_r = 2.25 k_n μr² R*² ≈ 7.6e-3 N·m/rad, so the pair's relative spin swings with
//! Ω = √(2 k_r / I) ≈ 140 rad/s (a quarter period about 11 ms), and its largest spring torque at
//! ω0 = 0.5 rad/s, k_r · 2ω0/Ω ≈ 5e-5 N·m, stays below the plastic limit μr R* F ≈ 1.9e-4 N·m. A sphere
//! on a plane under its weight swings in the same way. Both runs last 40 ms.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use glam::{DQuat, DVec3};
use repose::dem::contact::{ContactModel, EpsdOptions, RollingModel};
use repose::dem::walls::{Wall, WallShape};
use repose::dem::{BodySpec, ClumpTemplate, Interaction, Material, PairTable, World, WorldConfig};

const R: f64 = 0.0125;
const OMEGA0: f64 = 0.5;

fn coal() -> Material {
    Material {
        poisson: 0.3,
        shear_modulus_pa: 2e8,
        density_kg_m3: 1500.0,
    }
}

fn epsd() -> ContactModel {
    ContactModel {
        rolling: RollingModel::Epsd(EpsdOptions::default()),
        ..ContactModel::default()
    }
}

fn table() -> (PairTable, repose::dem::MaterialId) {
    let mut table = PairTable::default();
    let c = table.add_material(coal());
    table.set_interaction(
        c,
        c,
        &Interaction {
            restitution: 0.3,
            static_friction: 0.5,
            rolling_friction: 0.03,
        },
    );
    (table, c)
}

fn spec<'a>(
    mp: &'a repose::dem::MassProperties,
    material: repose::dem::MaterialId,
    position: DVec3,
    velocity: DVec3,
    omega: DVec3,
) -> BodySpec<'a> {
    BodySpec {
        mass_properties: mp,
        radii_m: &[R],
        density_kg_m3: coal().density_kg_m3,
        material,
        position,
        orientation: DQuat::IDENTITY,
        velocity,
        omega,
        tag: 0,
    }
}

/// Steps `world` for 40 ms and returns the smallest and the last value of `probe`.
fn run(world: &mut World, probe: impl Fn(&World) -> f64) -> (f64, f64) {
    let mut lowest = probe(world);
    while world.time_s < 0.04 {
        world.step();
        lowest = lowest.min(probe(world));
    }
    (lowest, probe(world))
}

/// Two spheres pressed together with 1 N, counter-spinning slowly about an axis normal to the line of
/// centres.
fn spinning_pair() -> (f64, f64) {
    let (table, c) = table();
    let mp = ClumpTemplate::sphere(R).mass_properties(1).unwrap();
    let config = WorldConfig {
        dt_s: 1e-5,
        gravity_m_s2: DVec3::ZERO,
        model: epsd(),
        skin_m: 1e-3,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    // About the equilibrium overlap under 1 N (1e-5 m), so the contact settles at once.
    let delta = 1e-5;
    for sign in [1.0, -1.0] {
        let at = DVec3::new(0.0, 0.0, sign * (R - 0.5 * delta));
        let ball = world.add_body(&spec(&mp, c, at, DVec3::ZERO, DVec3::X * sign * OMEGA0));
        world.set_applied_force(ball, DVec3::new(0.0, 0.0, -sign * 1.0));
    }
    run(&mut world, |w| w.bodies().omega[0].x)
}

#[test]
fn a_pair_contact_keeps_its_rolling_spring() {
    let (lowest, _) = spinning_pair();
    // Reversed by at least a tenth of the start; losing the spring leaves the spin positive throughout.
    assert!(
        lowest < -0.1 * OMEGA0,
        "the spin never swung back: lowest ω_x = {lowest} rad/s"
    );
}

#[test]
fn a_wall_contact_keeps_its_rolling_spring() {
    let (table, c) = table();
    let mp = ClumpTemplate::sphere(R).mass_properties(1).unwrap();
    let config = WorldConfig {
        dt_s: 1e-5,
        model: epsd(),
        skin_m: 1e-3,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    world.add_wall(Wall::fixed(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        c,
    ));
    // Resting on the plane near its equilibrium overlap, rolling slowly along +x without slip.
    let delta = 2e-6;
    let at = DVec3::new(0.0, 0.0, R - delta);
    let v0 = OMEGA0 * (R - delta);
    world.add_body(&spec(&mp, c, at, DVec3::X * v0, DVec3::Y * OMEGA0));
    let (lowest, _) = run(&mut world, |w| w.bodies().omega[0].y);
    assert!(
        lowest < -0.1 * OMEGA0,
        "the roll never swung back: lowest ω_y = {lowest} rad/s"
    );
}
