//! Contact history must not care how the neighbour list orders a pair.
//!
//! Two soft spheres collide obliquely while spinning (about 70 steps in contact, the tangential spring
//! loaded throughout). In one world that is all; in the other a third sphere, far away and touching
//! nothing, flies off along −x. It is the packing's smallest x, so the cell grid's origin follows it, the
//! cell boundaries sweep past the colliding pair, rebuilds (which it triggers) order the pair one way and
//! then the other, and the pair's history is carried across each of them. Physics is the same in both
//! worlds, so the collision must end the same. A history carried without turning it round fails this
//! test: velocity off by 9 %, spin by 35 %.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use glam::{DQuat, DVec3};
use repose::dem::{BodySpec, ClumpTemplate, Interaction, Material, PairTable, World, WorldConfig};

const R: f64 = 0.005;

fn world(with_sweeper: bool) -> World {
    // One soft material (no walls here), with friction high enough to keep the contact partly sticking.
    let mut table = PairTable::default();
    let soft = table.add_material(Material {
        poisson: 0.3,
        shear_modulus_pa: 2e7,
        density_kg_m3: 1500.0,
    });
    table.set_interaction(
        soft,
        soft,
        &Interaction {
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: 0.0,
        },
    );
    let mut w = World::new(
        table,
        WorldConfig {
            dt_s: 1e-5,
            skin_m: 2e-4,
            gravity_m_s2: DVec3::ZERO,
            ..Default::default()
        },
    );
    let mp = ClumpTemplate::sphere(R).mass_properties(1).unwrap();
    let sphere = |pos: DVec3, velocity: DVec3, omega: DVec3| BodySpec {
        mass_properties: &mp,
        radii_m: &[R],
        density_kg_m3: 1500.0,
        material: soft,
        position: pos,
        orientation: DQuat::IDENTITY,
        velocity,
        omega,
        tag: 0,
    };
    // B first (lower index); A at lower x and higher y, 45 degrees off: split by a cell boundary along x
    // the pair is ordered (A, B), in one x cell (B, A).
    let gap = 2.0 * R + 1e-4;
    let along = DVec3::new(-1.0, 1.0, 0.0).normalize();
    w.add_body(&sphere(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO));
    w.add_body(&sphere(
        along * gap,
        -along * 0.1 + DVec3::new(0.05, 0.05, 0.02),
        DVec3::new(0.0, 0.0, 20.0),
    ));
    if with_sweeper {
        w.add_body(&sphere(
            DVec3::new(-0.05, 0.0, 0.0),
            DVec3::new(-20.0, 0.0, 0.0),
            DVec3::ZERO,
        ));
    }
    w
}

#[test]
fn a_collision_ends_the_same_however_its_pair_is_ordered() {
    let (mut quiet, mut swept) = (world(false), world(true));
    let mut steps_in_contact = 0;
    for _ in 0..4000 {
        quiet.step();
        swept.step();
        steps_in_contact += quiet.last_pair_contacts;
    }
    assert!(
        steps_in_contact > 50,
        "only {steps_in_contact} steps in contact"
    );
    assert_eq!(quiet.last_pair_contacts, 0, "the collision must be over");
    assert!(
        swept.neighbor_builds() > quiet.neighbor_builds() + 100,
        "builds {} vs {}: the sweeper must force rebuilds",
        swept.neighbor_builds(),
        quiet.neighbor_builds()
    );
    let state = |w: &World| {
        let a = w.body_index(repose::dem::BodyId(1));
        (w.bodies().vel[a], w.bodies().omega[a])
    };
    let ((v_q, w_q), (v_s, w_s)) = (state(&quiet), state(&swept));
    let dv = (v_q - v_s).length() / v_q.length();
    let dw = (w_q - w_s).length() / w_q.length();
    println!(
        "{steps_in_contact} steps in contact; A leaves at {v_q:.6?} m/s, {w_q:.4?} rad/s; relative differences {dv:.2e}, {dw:.2e}"
    );
    assert!(
        dv < 1e-9 && dw < 1e-9,
        "velocity differs by {dv:.2e}, spin by {dw:.2e}"
    );
}
