//! The engine benchmark bed, the same as LIGGGHTS runs in `bench/compare-liggghts.sh`: coal spheres (r = 6 mm)
//! poured into a 0.16 x 0.16 m box with five steel walls, settled, then timed (dt = 1e-5 s).

use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use serde::Serialize;

use crate::dem::material::check_range;
use crate::dem::walls::{Wall, WallShape};
use crate::dem::world::{PerPhase, PhaseTimes};
use crate::dem::{
    BodySpec, ClumpTemplate, DemError, Interaction, Material, PairTable, World, WorldConfig,
};
use crate::rng::SeededRng;

/// The paper's coal (Table 1).
pub fn paper_coal() -> Material {
    Material {
        poisson: 0.3,
        shear_modulus_pa: 2e8,
        density_kg_m3: 1500.0,
    }
}

/// The paper's stainless steel as printed (G = 8e8 Pa; real steel is about 100 times stiffer).
pub fn paper_steel() -> Material {
    Material {
        poisson: 0.29,
        shear_modulus_pa: 8e8,
        density_kg_m3: 7800.0,
    }
}

/// Bed parameters.
#[derive(Clone, Debug)]
pub struct BenchSetup {
    /// Number of spheres.
    pub spheres: usize,
    /// Settling steps before timing.
    pub settle_steps: u64,
    /// Timed steps.
    pub steps: u64,
    /// Untimed steps between settling and timing.
    pub warmup_steps: u64,
    /// Verlet skin, m.
    pub skin_m: f64,
    /// Seed of the random insertion.
    pub seed: u64,
    /// Keep the worker threads' shares where the work weights put them
    /// ([`WorldConfig::balance_shares`] off), for comparisons.
    pub fixed_shares: bool,
}

impl Default for BenchSetup {
    fn default() -> Self {
        Self {
            spheres: 3500,
            settle_steps: 70_000,
            steps: 20_000,
            warmup_steps: 200,
            skin_m: 1e-3,
            seed: 1,
            fixed_shares: false,
        }
    }
}

/// Sphere radius of the bed, m.
pub const BED_RADIUS_M: f64 = 0.006;
/// Half side of the box, m.
pub const BOX_HALF_M: f64 = 0.08;
/// Time step, s (0.18 of the Rayleigh step).
pub const BED_DT_S: f64 = 1e-5;

/// What `repose bench` reports.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Wall time per sphere and step, ns.
    pub ns_per_sphere_step: f64,
    /// Sphere-steps per second.
    pub sphere_steps_per_s: f64,
    /// Spheres in the bed.
    pub spheres: usize,
    /// Timed steps.
    pub steps: u64,
    /// Worker threads.
    pub threads: usize,
    /// Contacts per sphere at the end ((2 pair contacts + wall contacts) / spheres).
    pub contacts_per_sphere: f64,
    /// Candidate pairs per sphere in the Verlet list.
    pub neighbor_pairs_per_sphere: f64,
    /// Neighbour-list builds during the timed steps.
    pub neighbor_builds: u64,
    /// Kinetic energy at the end, J.
    pub kinetic_energy_j: f64,
    /// Height of the highest sphere centre, m.
    pub bed_top_m: f64,
    /// Wall time of settling, s.
    pub settle_wall_s: f64,
    /// Wall time of the timed steps, s.
    pub timed_wall_s: f64,
    /// Per-phase cost of the timed steps, ns per sphere-step.
    pub phases_ns_per_sphere_step: PerPhase,
    /// At the end, per boundary between two workers' shares, how far the balance moved it (pair job
    /// blocks, gather slots; `World::share_shifts`).
    pub share_shifts: ShareShifts,
}

/// How far the boundaries between the workers' shares moved ([`World::share_shifts`]).
#[derive(Clone, Debug, Default, Serialize)]
pub struct ShareShifts {
    /// Neighbour-list blocks of the pair job, per boundary, from the lower worker to the upper.
    pub blocks: Vec<isize>,
    /// Slots of the gather (the fused pass), per boundary.
    pub slots: Vec<isize>,
}

/// Builds the bed with spheres at random non-overlapping places (not settled).
pub fn build_bed(setup: &BenchSetup) -> Result<World, DemError> {
    check_range("spheres", setup.spheres as f64, ">= 1", |v| v >= 1.0)?;
    check_range("skin_m", setup.skin_m, "> 0", |v| v > 0.0)?;
    let r = BED_RADIUS_M;
    let mut table = PairTable::default();
    let coal = table.add_material(paper_coal());
    let steel = table.add_material(paper_steel());
    table.set_interaction(
        coal,
        coal,
        &Interaction {
            restitution: 0.64,
            static_friction: 0.53,
            rolling_friction: 0.048,
        },
    );
    table.set_interaction(
        coal,
        steel,
        &Interaction {
            restitution: 0.65,
            static_friction: 0.38,
            rolling_friction: 0.03,
        },
    );
    let config = WorldConfig {
        dt_s: BED_DT_S,
        skin_m: setup.skin_m,
        balance_shares: !setup.fixed_shares,
        ..Default::default()
    };
    let mut world = World::new(table, config);
    for (point, normal) in [
        (DVec3::new(-BOX_HALF_M, 0.0, 0.0), DVec3::X),
        (DVec3::new(BOX_HALF_M, 0.0, 0.0), -DVec3::X),
        (DVec3::new(0.0, -BOX_HALF_M, 0.0), DVec3::Y),
        (DVec3::new(0.0, BOX_HALF_M, 0.0), -DVec3::Y),
        (DVec3::ZERO, DVec3::Z),
    ] {
        world.add_wall(Wall::fixed(WallShape::Plane { point, normal }, steel));
    }
    let mp = ClumpTemplate::sphere(r).mass_properties(1)?;
    // The LIGGGHTS insertion region, made taller for more than 3500 spheres.
    let half = 0.074;
    let z_top = 0.006 + 0.694 * (setup.spheres as f64 / 3500.0).max(1.0);
    let mut rng = SeededRng::new(setup.seed);
    let cell = 2.0 * r;
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<DVec3>> =
        std::collections::HashMap::new();
    let key = |p: DVec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let mut placed = 0;
    let mut attempts = 0usize;
    while placed < setup.spheres {
        attempts += 1;
        if attempts > 1000 * setup.spheres {
            return Err(DemError::OutOfRange {
                field: "spheres".into(),
                value: setup.spheres as f64,
                allowed: format!("a number that fits the insertion region (placed {placed})"),
            });
        }
        let p = DVec3::new(
            rng.range(-half, half),
            rng.range(-half, half),
            rng.range(0.006, z_top),
        );
        let k = key(p);
        let clash = (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                (-1..=1).any(|dz| {
                    grid.get(&(k.0 + dx, k.1 + dy, k.2 + dz))
                        .is_some_and(|v| v.iter().any(|q| (*q - p).length_squared() < 4.0 * r * r))
                })
            })
        });
        if clash {
            continue;
        }
        grid.entry(k).or_default().push(p);
        world.add_body(&BodySpec {
            mass_properties: &mp,
            radii_m: &[r],
            density_kg_m3: paper_coal().density_kg_m3,
            material: coal,
            position: p,
            orientation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            omega: DVec3::ZERO,
            tag: 0,
        });
        placed += 1;
    }
    Ok(world)
}

fn per_sphere_step(d: Duration, sphere_steps: f64) -> f64 {
    d.as_secs_f64() * 1e9 / sphere_steps
}

/// Settles the bed and times `steps` steps on the current rayon pool.
pub fn run_bench(setup: &BenchSetup, threads: usize) -> Result<BenchResult, DemError> {
    let mut world = build_bed(setup)?;
    let t0 = Instant::now();
    world.run_steps(setup.settle_steps + setup.warmup_steps);
    let settle_wall_s = t0.elapsed().as_secs_f64();
    let before: PhaseTimes = world.times;
    let builds_before = world.neighbor_builds();
    let t1 = Instant::now();
    world.run_steps(setup.steps);
    let timed = t1.elapsed();
    let n = world.spheres().pos.len() as f64;
    let sphere_steps = n * setup.steps.max(1) as f64;
    let after = world.times;
    let ns = per_sphere_step(timed, sphere_steps);
    Ok(BenchResult {
        ns_per_sphere_step: ns,
        sphere_steps_per_s: 1e9 / ns,
        spheres: world.spheres().pos.len(),
        steps: setup.steps,
        threads,
        contacts_per_sphere: (2 * world.last_pair_contacts + world.last_wall_contacts) as f64 / n,
        neighbor_pairs_per_sphere: world.neighbor_pairs() as f64 / n,
        neighbor_builds: world.neighbor_builds() - builds_before,
        kinetic_energy_j: world.bodies().kinetic_energy(),
        bed_top_m: world
            .spheres()
            .pos
            .iter()
            .map(|p| p.z)
            .fold(f64::NEG_INFINITY, f64::max),
        settle_wall_s,
        timed_wall_s: timed.as_secs_f64(),
        phases_ns_per_sphere_step: after.since(&before, |d| per_sphere_step(d, sphere_steps)),
        share_shifts: {
            let (blocks, slots) = world.share_shifts();
            ShareShifts { blocks, slots }
        },
    })
}
