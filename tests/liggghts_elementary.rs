//! Elementary parity with LIGGGHTS-PUBLIC 3.8: two-body trajectories from the reference code, stored by
//! `bench/liggghts-parity/elementary.py` in `tests/data/liggghts-elementary/`, replayed with Repose's
//! LIGGGHTS variant (`ContactModel::liggghts()`) from the same initial state and compared sample by sample.
//!
//! Each case runs at the paper's coal (G = 2e8 Pa) and at the demo preset's soft coal (G = 2e6 Pa), with
//! LIGGGHTS' own time step (20 % of the Rayleigh step of the smallest sphere). What is compared, at every
//! stored sample (about 200 a case, every few steps): the velocity of the mean of each body's sphere centres,
//! the body's angular velocity, and the contact force on each body as the impulse per sample interval
//! (m Δv/Δt from the two codes' own velocities, so both sides are the same quantity). Errors are relative
//! to the largest value of the compared quantity over the case; the tolerances are stated per case in
//! the tests below and say why they are what they are.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use repose::dem::contact::ContactModel;
use repose::dem::walls::{Wall, WallShape};
use repose::dem::{BodySpec, ClumpTemplate, Interaction, Material, PairTable, World, WorldConfig};
use repose::experiment::preset::TemplateFile;
use serde::Deserialize;

#[derive(Deserialize)]
struct Body {
    kind: String,
    #[serde(default)]
    radius: f64,
    /// The orientation (w, x, y, z) of the template frame that the reference's atoms show at the first
    /// sample.
    #[serde(default)]
    q_start: Vec<f64>,
}

#[derive(Deserialize)]
struct Meta {
    what: String,
    shear_modulus_coal_pa: f64,
    dt_s: f64,
    every: u64,
    gravity: bool,
    walls: Vec<String>,
    cylinder_speed_m_s: f64,
    cylinder_radius_m: f64,
    bodies: Vec<Body>,
    coal_coal: Interaction,
    coal_steel: Interaction,
}

/// One stored sample of one body.
#[derive(Clone, Copy)]
struct Sample {
    body: usize,
    x: DVec3,
    v: DVec3,
    w: DVec3,
}

fn data_dir() -> PathBuf {
    repo().join("tests/data/liggghts-elementary")
}

fn load(case: &str) -> (Meta, Vec<Vec<Sample>>) {
    let dir = data_dir();
    let meta: Meta =
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{case}.json"))).unwrap())
            .unwrap();
    let text = std::fs::read_to_string(dir.join(format!("{case}.csv"))).unwrap();
    let n = meta.bodies.len();
    let mut frames: Vec<Vec<Sample>> = Vec::new();
    for line in text.lines().skip(1) {
        let c: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let v3 = |k: usize| DVec3::new(c[k], c[k + 1], c[k + 2]);
        let s = Sample {
            body: c[1] as usize,
            x: v3(2),
            v: v3(5),
            w: v3(8),
        };
        if s.body == 0 {
            frames.push(Vec::with_capacity(n));
        }
        frames.last_mut().unwrap().push(s);
    }
    (meta, frames)
}

fn coal(g: f64) -> Material {
    Material {
        poisson: 0.3,
        shear_modulus_pa: g,
        density_kg_m3: 1500.0,
    }
}

/// Both codes' histories of one case, sample by sample: (reference, Repose) per body.
struct Replay {
    meta: Meta,
    times: Vec<f64>,
    /// [sample][body] = (reference, Repose).
    samples: Vec<Vec<(Sample, Sample)>>,
    masses: Vec<f64>,
}

/// Runs one stored case in Repose from the reference's first sample.
fn replay(case: &str) -> Replay {
    let (meta, frames) = load(case);
    let mut table = PairTable::default();
    let c = table.add_material(coal(meta.shear_modulus_coal_pa));
    let s = table.add_material(Material {
        poisson: 0.29,
        shear_modulus_pa: 8e8,
        density_kg_m3: 7800.0,
    });
    table.set_interaction(c, c, &meta.coal_coal);
    table.set_interaction(c, s, &meta.coal_steel);
    let config = WorldConfig {
        dt_s: meta.dt_s,
        gravity_m_s2: if meta.gravity {
            DVec3::new(0.0, 0.0, -9.81)
        } else {
            DVec3::ZERO
        },
        model: ContactModel::liggghts(),
        skin_m: 0.002,
        ..WorldConfig::default()
    };
    let mut world = World::new(table, config);
    if meta.walls.iter().any(|w| w == "plate") {
        // LIGGGHTS' `zplane` primitive: an infinite plane.
        world.add_wall(Wall::fixed(
            WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            s,
        ));
    }
    if meta.walls.iter().any(|w| w == "cylinder") {
        let k = world.add_wall(Wall::fixed(
            WallShape::Cylinder {
                base_center: DVec3::ZERO,
                radius_m: meta.cylinder_radius_m,
                height_m: 0.39,
            },
            s,
        ));
        world.wall_mut(k).velocity_m_s = DVec3::new(0.0, 0.0, meta.cylinder_speed_m_s);
    }
    let lump = TemplateFile::find("coal-10-ball", Some(&repo().join("presets")))
        .unwrap()
        .clump();
    let mut offsets = Vec::new();
    let mut masses = Vec::new();
    for (k, body) in meta.bodies.iter().enumerate() {
        let start = frames[0][k];
        let (template, orientation) = if body.kind == "clump" {
            let q = &body.q_start;
            (
                lump.clone(),
                DQuat::from_xyzw(q[1], q[2], q[3], q[0]).normalize(),
            )
        } else {
            (ClumpTemplate::sphere(body.radius), DQuat::IDENTITY)
        };
        let mp = template.mass_properties(120).unwrap();
        let radii: Vec<f64> = template.spheres.iter().map(|s| s.radius_m).collect();
        // The mean of the sphere centres relative to the centre of mass, in the template frame: the
        // reference point both codes report.
        let mean = template.spheres.iter().map(|s| s.center_m).sum::<DVec3>()
            / template.spheres.len() as f64
            - mp.center_of_mass_m;
        let arm = orientation * mean;
        world.add_body(&BodySpec {
            mass_properties: &mp,
            radii_m: &radii,
            density_kg_m3: 1500.0,
            material: c,
            position: start.x - arm,
            orientation,
            velocity: start.v - start.w.cross(arm),
            omega: start.w,
            tag: 0,
        });
        // The world keeps orientations of the principal frame: the same offset in that frame.
        offsets.push(mp.template_from_principal.inverse() * mean);
        masses.push(mp.volume_m3 * 1500.0);
    }
    let mut samples = Vec::new();
    let mut times = Vec::new();
    for (n, frame) in frames.iter().enumerate() {
        if n > 0 {
            world.run_steps(meta.every);
        }
        times.push(n as f64 * meta.every as f64 * meta.dt_s);
        samples.push(
            frame
                .iter()
                .map(|reference| {
                    let b = world.bodies();
                    let k = reference.body;
                    let arm = b.quat[k] * offsets[k];
                    let ours = Sample {
                        body: k,
                        x: b.pos[k] + arm,
                        v: b.vel[k] + b.omega[k].cross(arm),
                        w: b.omega[k],
                    };
                    (*reference, ours)
                })
                .collect(),
        );
    }
    Replay {
        meta,
        times,
        samples,
        masses,
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The largest relative errors over samples with time ≤ `until_s`: (velocity, angular velocity, force).
fn errors(r: &Replay, until_s: f64) -> (f64, f64, f64) {
    let upto = r.times.iter().take_while(|t| **t <= until_s).count();
    let mut scale = (1e-12f64, 1e-12f64, 1e-12f64);
    let mut err = (0.0f64, 0.0f64, 0.0f64);
    let force = |a: &Sample, b: &Sample, m: f64, dt: f64| (b.v - a.v) * (m / dt);
    for n in 0..upto {
        for (k, (reference, ours)) in r.samples[n].iter().enumerate() {
            scale.0 = scale.0.max(reference.v.length());
            scale.1 = scale.1.max(reference.w.length());
            err.0 = err.0.max((ours.v - reference.v).length());
            err.1 = err.1.max((ours.w - reference.w).length());
            if n > 0 {
                let dt = r.times[n] - r.times[n - 1];
                let (prev_ref, prev_ours) = r.samples[n - 1][k];
                let f_ref = force(&prev_ref, reference, r.masses[k], dt);
                let f_ours = force(&prev_ours, ours, r.masses[k], dt);
                scale.2 = scale.2.max(f_ref.length());
                err.2 = err.2.max((f_ours - f_ref).length());
            }
        }
    }
    (err.0 / scale.0, err.1 / scale.1, err.2 / scale.2)
}

/// Asserts the errors of `case` up to `until_s` within `tolerance` (velocity, angular velocity, force).
fn agrees(case: &str, until_s: f64, tolerance: (f64, f64, f64)) -> Replay {
    let r = replay(case);
    let (ev, ew, ef) = errors(&r, until_s);
    println!(
        "{case}: velocity {ev:.2e}, angular velocity {ew:.2e}, force {ef:.2e} (of their largest values)"
    );
    assert!(
        ev <= tolerance.0 && ew <= tolerance.1 && ef <= tolerance.2,
        "{case} ({}): Repose differs from LIGGGHTS by {ev:.3e} in velocity, {ew:.3e} in angular velocity, \
         {ef:.3e} in force, of their largest values (tolerances {:e}, {:e}, {:e})",
        r.meta.what,
        tolerance.0,
        tolerance.1,
        tolerance.2
    );
    r
}

const COALS: [&str; 2] = ["stiff", "soft"];

/// Two spheres, head-on and oblique with spin: the contact law alone (Hertz with damping, the history
/// spring and its Coulomb cap on |F_n|, CDT with relative ω, R*, elastic force and torsion removed). Both
/// codes compute the same formulas in double precision; 1e-4 leaves room for their different operation
/// order, nothing for a different law (a missing torsion removal or lever arm moves the spins by 1e-2).
#[test]
fn sphere_pairs_agree_with_liggghts() {
    for coal in COALS {
        for case in ["pair_headon", "pair_oblique_spin"] {
            agrees(&format!("{case}-{coal}"), f64::INFINITY, (1e-4, 1e-4, 1e-4));
        }
    }
}

/// A sphere sliding, then rolling on the plate until rolling friction stops it (0.5 s): the wall contact,
/// the lever arm R − δ/2 of the tangential force, and wall CDT with ω_i and R_i.
#[test]
fn a_sphere_rolling_on_the_plate_agrees_with_liggghts() {
    for coal in COALS {
        agrees(
            &format!("sphere_plate_roll-{coal}"),
            f64::INFINITY,
            (1e-5, 1e-5, 1e-4),
        );
    }
}

/// A spinning sphere thrown at the rising cylinder, at a facet centre of the deck's 72-facet mesh: the
/// moving wall's velocity in the contact's slip. Repose's exact cylinder has the facet plane's distance
/// from the axis; what is left is the facet being flat where the cylinder is curved, 1e-3 of the overlap
/// over the contact's width, hence 2e-3. (At a facet's edge LIGGGHTS counts the contact once per facet:
/// `results/liggghts-parity/mesh-edges.txt`.)
#[test]
fn a_sphere_against_the_rising_cylinder_agrees_with_liggghts() {
    for coal in COALS {
        agrees(
            &format!("sphere_cylinder_moving-{coal}"),
            f64::INFINITY,
            (2e-3, 2e-3, 2e-3),
        );
    }
}

/// Two lumps colliding obliquely with spin: clump loads (Σ f, Σ (x − x_cm) × f + τ), same-body exclusion,
/// body masses in m*, the rotation update. LIGGGHTS finds a clump's centre and inertia by Monte Carlo
/// (10⁶ draws: 6e-4 in mass, about 1e-3 in the moments and 1.6° in the principal axes against Repose's
/// grid), so the two bodies differ by that much: 1e-2 for velocities and spins, 3e-2 for the forces.
#[test]
fn clump_pairs_agree_with_liggghts() {
    for coal in COALS {
        agrees(
            &format!("clump_pair_oblique-{coal}"),
            f64::INFINITY,
            (1e-2, 1e-2, 3e-2),
        );
    }
}

/// A lump dropped tilted and spinning onto the plate: its first impact is compared sample by sample (the
/// clumps' 1e-3 differences above grow to about 1 % in one impact; the bounces after it multiply them, as
/// any rattling body does), and then where it comes to rest, within 2 mm (a tenth of its size).
#[test]
fn a_clump_tipping_on_the_plate_agrees_with_liggghts() {
    for coal in COALS {
        let case = format!("clump_plate_tip-{coal}");
        let r = agrees(&case, 0.04, (3e-2, 3e-2, 5e-2));
        let (reference, ours) = r.samples.last().unwrap()[0];
        let apart = (ours.x - reference.x).length();
        println!("{case}: at rest {apart:.2e} m from LIGGGHTS' lump");
        assert!(
            apart < 2e-3,
            "{case}: the lump comes to rest {apart:.2e} m from LIGGGHTS' (tolerance 2e-3 m)"
        );
        assert!(
            reference.v.length() < 1e-3,
            "{case}: LIGGGHTS' lump is still moving"
        );
    }
}

/// A lump dropped spinning onto another lying on the plate: the two roll on each other, so the clump–clump
/// CDT (relative ω of the bodies) acts through a sustained contact, not only in a collision. Compared
/// sample by sample for 30 ms, through the impact and the first rolling: from about 35 ms the upper lump
/// chatters on the lower and the codes' 1e-3 differences in the lumps take different turns (with the
/// paper's coal the upper lump then rolls off in one code and stays in the other), so where they come to
/// rest is not compared.
#[test]
fn a_clump_rolling_on_a_clump_agrees_with_liggghts() {
    for coal in COALS {
        agrees(&format!("clump_on_clump-{coal}"), 0.03, (3e-2, 3e-2, 5e-2));
    }
}
