//! The headline result pinned: a small lift of the demo preset (110 clumps, seed 7) must end in exactly
//! this state and this angle. Any change to the physics, the factory, the integrator or the imaging moves
//! them; when that is meant, update the pins in the same commit and say why in its message. The other
//! lift tests only bound the angle, so without this one a deterministic change would pass unnoticed.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;

use repose::experiment::heap::{HeapImaging, frame_spheres, measure_heap};
use repose::experiment::lift::{LiftOptions, run_lift};
use repose::experiment::preset::Preset;

/// FNV-1a over the bits of every body's position, orientation, velocity and angular velocity, in body id
/// order (independent of the storage order the engine chose).
fn state_hash(world: &repose::dem::World) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for byte in x.to_bits().to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    let b = world.bodies();
    for id in world.body_ids() {
        let k = world.body_index(id);
        let q = b.quat[k];
        for x in [
            b.pos[k].to_array(),
            b.vel[k].to_array(),
            b.omega[k].to_array(),
        ]
        .concat()
        .into_iter()
        .chain([q.x, q.y, q.z, q.w])
        {
            eat(x);
        }
        eat(f64::from(u8::from(b.active[k])));
    }
    h
}

fn pinned_lift(threads: usize) -> (u64, f64, u64) {
    let preset_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/demo-fast.toml");
    let sets: Vec<String> = [
        "particles.count=110",
        "cylinder.height_m=0.2",
        "numerics.seed=7",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let preset = Preset::load(&preset_path, &sets).unwrap();
    let options = LiftOptions {
        recording: None,
        cancel: None,
        frames: None,
        ..Default::default()
    };
    // The world's thread team is as large as the rayon pool it runs in; 1100 spheres are enough for the
    // parallel step and the spatial renumbering (both from 1000).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let outcome = pool
        .install(|| run_lift(&preset, options, &mut |_| {}))
        .unwrap();
    let spheres = frame_spheres(&outcome.final_frame(), &outcome.header);
    let heap = measure_heap(&spheres, &HeapImaging::of_recording(&outcome.header)).unwrap();
    (
        state_hash(&outcome.world),
        heap.angles().angle_deg,
        outcome.world.steps,
    )
}

#[test]
fn the_pinned_lift_ends_where_it_always_has() {
    let (hash, angle_deg, steps) = pinned_lift(1);
    println!("state hash {hash:#018x}, angle {angle_deg:?} deg, {steps} steps");
    assert_eq!(
        (hash, angle_deg.to_bits(), steps),
        (PINNED_HASH, PINNED_ANGLE_DEG.to_bits(), PINNED_STEPS),
        "the pinned lift changed: state hash {hash:#018x}, angle {angle_deg:?} deg, {steps} steps \
         (pinned {PINNED_HASH:#018x}, {PINNED_ANGLE_DEG:?} deg, {PINNED_STEPS} steps)"
    );
    // The pins hold for any thread count: two threads end in the same bits.
    assert_eq!(pinned_lift(2), (hash, angle_deg, steps));
}

const PINNED_HASH: u64 = 0xa89c_2ad9_c044_8a04;
const PINNED_ANGLE_DEG: f64 = 28.005065950427625;
const PINNED_STEPS: u64 = 39700;
