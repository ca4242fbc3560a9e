//! Cost of the contact model alone: the geometry stage and the three force stages of sphere–sphere
//! contacts, without neighbour search, gathering or summation (`cargo bench --bench contact_model`), one
//! contact at a time (`f64`, as the wall contacts run) and four at a time from packed lanes (`Batch`, the
//! arithmetic of the pair kernel without its gathering).
//!
//! Why it exists: on the LIGGGHTS bed a sphere has about two contacts, so these figures times two bound
//! what the pair phase of `repose bench` can cost; the rest of that phase is reading and writing. Synthetic
//! contacts: pairs of 6 mm paper-coal spheres overlapping by up to 10 µm, with
//! random relative velocities (up to 5 mm/s) and spins (up to 0.5 rad/s), each keeping its tangential
//! history from one repetition to the next like a lasting contact.

use std::hint::black_box;
use std::time::Instant;

use glam::DVec3;
use repose::dem::contact::lanes::{Batch, LANES, Vec3};
use repose::dem::contact::{
    Coefficients, ContactHistory, ContactModel, ContactSide, HistoryLanes, Side, SideRows,
    sphere_sphere,
};
use repose::dem::{Interaction, PairParams};
use repose::experiment::bench::paper_coal;
use repose::rng::SeededRng;

/// A multiple of `LANES`.
const CONTACTS: usize = 8192;
const REPETITIONS: usize = 300;

fn main() {
    let coal = paper_coal();
    let params = PairParams::mix(
        &coal,
        &coal,
        &Interaction {
            restitution: 0.64,
            static_friction: 0.53,
            rolling_friction: 0.048,
        },
    );
    let r = 0.006;
    let mass = coal.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let mut rng = SeededRng::new(1);
    let mut random_vec = |scale: f64| {
        DVec3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
        ) * scale
    };
    let pairs: Vec<(ContactSide, ContactSide)> = (0..CONTACTS)
        .map(|_| {
            let a = random_vec(1.0);
            let normal = random_vec(1.0).normalize();
            let gap = 2.0 * r - 1e-5 * (random_vec(1.0).x + 0.5);
            let mut side = |pos: DVec3| ContactSide {
                pos,
                vel: random_vec(0.01),
                omega: random_vec(1.0),
                omega_unit: DVec3::X,
                radius_m: r,
                body_mass_kg: mass,
                body_com: pos,
            };
            (side(a), side(a + normal * gap))
        })
        .collect();
    let model = black_box(ContactModel::default());
    let coefficients = Coefficients::from(&params);
    let dt = 1e-5;

    let mut history = vec![HistoryLanes::<f64>::from(ContactHistory::default()); CONTACTS];
    let mut check = DVec3::ZERO;
    let start = Instant::now();
    for _ in 0..REPETITIONS {
        for ((a, b), h) in pairs.iter().zip(history.iter_mut()) {
            let mut scratch = sphere_sphere(&Side::from(a), &Side::from(b));
            let f = model.evaluate(&coefficients, &mut scratch, h, dt);
            check += DVec3::from(f.force_i) + DVec3::from(f.torque_j) + DVec3::splat(f.roll_size_j);
        }
    }
    let one = start.elapsed().as_secs_f64() * 1e9 / (REPETITIONS * CONTACTS) as f64;

    let packed: Vec<(Side<Batch>, Side<Batch>)> = pairs
        .chunks(LANES)
        .map(|c| {
            let side = |pick: fn(&(ContactSide, ContactSide)) -> &ContactSide| {
                let rows: [SideRows; LANES] =
                    std::array::from_fn(|l| SideRows::new(pick(&c[l]), 0));
                Side::from_rows(std::array::from_fn(|l| &rows[l]), model.side_fields())
            };
            (side(|p| &p.0), side(|p| &p.1))
        })
        .collect();
    let lanes = Coefficients::splat(&coefficients);
    let mut history = vec![HistoryLanes::<Batch>::default(); CONTACTS / LANES];
    let mut sum = Vec3::<Batch>::zero();
    let start = Instant::now();
    for _ in 0..REPETITIONS {
        for ((a, b), h) in packed.iter().zip(history.iter_mut()) {
            let mut scratch = sphere_sphere(a, b);
            let f = model.evaluate(&lanes, &mut scratch, h, dt);
            sum = sum
                + f.force_i
                + f.torque_j
                + Vec3 {
                    x: f.roll_size_j,
                    y: f.roll_size_j,
                    z: f.roll_size_j,
                };
        }
    }
    let four = start.elapsed().as_secs_f64() * 1e9 / (REPETITIONS * CONTACTS) as f64;

    println!("contact model (geometry + normal + tangential + rolling), ns per contact:");
    println!("  one at a time {one:.1}, four at a time from packed lanes {four:.1}");
    let batched: f64 = (0..LANES).map(|l| sum.lane(l).x).sum();
    println!(
        "(checksums {:.6e} {:.6e})",
        black_box(check).x,
        black_box(batched)
    );
}
