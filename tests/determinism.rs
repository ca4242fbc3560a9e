//! The same inputs give bit-identical states with 1, 2 and 3 worker threads, and renumbering bodies in
//! space changes nothing but the order of floating-point sums.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use glam::{DQuat, DVec3};
use repose::dem::contact::{CdtOptions, ContactModel, EpsdOptions, LeverArm, RollingModel};
use repose::dem::walls::{Wall, WallShape};
use repose::dem::world::StopWhen;
use repose::dem::{
    BodySpec, ClumpTemplate, Interaction, Material, PairTable, TemplateSphere, World, WorldConfig,
};
use repose::rng::SeededRng;

/// 240 bodies (a third of them three-sphere clumps) thrown into a cylinder on a plate; `renumber` makes
/// the world re-store its bodies in spatial order at rebuilds, as large worlds do.
fn world(renumber: bool) -> World {
    scene(renumber, true, true)
}

/// The scene of [`world`], with or without the clumps (all lone spheres then), and with or without the
/// fused body phase of lone-sphere worlds.
fn scene(renumber: bool, clumps: bool, fused: bool) -> World {
    scene_of(renumber, clumps, fused, false)
}

/// [`scene`]; with `twin_coal`, every other body is of a second material with the same properties as
/// the coal, so that the pair kernel takes its coefficients contact by contact from the materials
/// instead of once for the one material pair.
fn scene_of(renumber: bool, clumps: bool, fused: bool, twin_coal: bool) -> World {
    let mut table = PairTable::default();
    let coal_material = Material {
        poisson: 0.3,
        shear_modulus_pa: 2e7,
        density_kg_m3: 1500.0,
    };
    let coal = table.add_material(coal_material);
    let steel = table.add_material(Material {
        poisson: 0.29,
        shear_modulus_pa: 8e8,
        density_kg_m3: 7800.0,
    });
    let twin = if twin_coal {
        table.add_material(coal_material)
    } else {
        coal
    };
    let coal_coal = Interaction {
        restitution: 0.64,
        static_friction: 0.53,
        rolling_friction: 0.048,
    };
    let coal_steel = Interaction {
        restitution: 0.65,
        static_friction: 0.38,
        rolling_friction: 0.03,
    };
    for (a, b, i) in [
        (coal, coal, &coal_coal),
        (coal, twin, &coal_coal),
        (twin, twin, &coal_coal),
        (coal, steel, &coal_steel),
        (twin, steel, &coal_steel),
    ] {
        table.set_interaction(a, b, i);
    }
    let mut w = World::new(
        table,
        WorldConfig {
            dt_s: 2e-5,
            skin_m: 1e-3,
            // Small as it is, this world must take the multi-threaded path.
            parallel_min_spheres: 0,
            spatial_order_min_spheres: if renumber { 0 } else { usize::MAX },
            fuse_lone_sphere_phases: fused,
            ..Default::default()
        },
    );
    w.add_wall(Wall::fixed(
        WallShape::Plate {
            center: DVec3::ZERO,
            size_m: 0.3,
        },
        steel,
    ));
    w.add_wall(Wall::fixed(
        WallShape::Cylinder {
            base_center: DVec3::ZERO,
            radius_m: 0.05,
            height_m: 0.3,
        },
        steel,
    ));
    let sphere = ClumpTemplate::sphere(0.005).mass_properties(1).unwrap();
    let tri = ClumpTemplate {
        name: "tri".into(),
        spheres: vec![
            TemplateSphere {
                center_m: DVec3::new(0.0, 0.0, 0.0),
                radius_m: 0.005,
            },
            TemplateSphere {
                center_m: DVec3::new(0.006, 0.0, 0.0),
                radius_m: 0.004,
            },
            TemplateSphere {
                center_m: DVec3::new(0.002, 0.005, 0.001),
                radius_m: 0.0035,
            },
        ],
    };
    let tri_mp = tri.mass_properties(60).unwrap();
    let tri_radii: Vec<f64> = tri.spheres.iter().map(|s| s.radius_m).collect();
    let mut rng = SeededRng::new(3);
    for k in 0..240 {
        let pos = DVec3::new(
            -0.035 + 0.0175 * (k % 5) as f64,
            -0.035 + 0.0175 * ((k / 5) % 5) as f64,
            0.01 + 0.015 * (k / 25) as f64,
        );
        let orientation = DQuat::from_euler(
            glam::EulerRot::XYZ,
            rng.range(0.0, 6.3),
            rng.range(0.0, 6.3),
            0.0,
        );
        let velocity = DVec3::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            -rng.range(0.0, 1.0),
        );
        let (mp, radii): (&_, &[f64]) = if clumps && k % 3 == 0 {
            (&tri_mp, &tri_radii)
        } else {
            (&sphere, &[0.005])
        };
        w.add_body(&BodySpec {
            mass_properties: mp,
            radii_m: radii,
            density_kg_m3: 1500.0,
            material: if k % 2 == 1 { twin } else { coal },
            position: pos,
            orientation,
            velocity,
            omega: DVec3::new(rng.range(-5.0, 5.0), 0.0, rng.range(-5.0, 5.0)),
            tag: k,
        });
    }
    w
}

fn state_hash(w: &World) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for id in w.body_ids() {
        let b = w.body_index(id);
        let bodies = w.bodies();
        for v in [
            bodies.pos[b],
            bodies.vel[b],
            bodies.ang_mom[b],
            bodies.omega[b],
            bodies.force[b],
            bodies.torque[b],
        ] {
            v.to_array().map(f64::to_bits).hash(&mut h);
        }
        w.bodies().quat[b].to_array().map(f64::to_bits).hash(&mut h);
        // The sphere arrays too: the fused pass leaves them to be brought up to the bodies later, and
        // a world must never be seen with them behind.
        let first = bodies.first_sphere[b] as usize;
        for s in first..first + bodies.sphere_count[b] as usize {
            for v in [w.spheres().pos[s], w.spheres().vel[s]] {
                v.to_array().map(f64::to_bits).hash(&mut h);
            }
        }
    }
    h.finish()
}

fn run(threads: usize) -> (u64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = world(true);
        let mut most_contacts = 0;
        for _ in 0..3000 {
            w.step();
            most_contacts = most_contacts.max(w.last_pair_contacts + w.last_wall_contacts);
        }
        (state_hash(&w), most_contacts)
    })
}

#[test]
fn bit_identical_with_any_thread_count() {
    let (one, contacts) = run(1);
    assert!(
        contacts > 50,
        "the scene must have many contacts at some step to test anything (at most {contacts})"
    );
    assert_eq!(one, run(2).0);
    assert_eq!(one, run(3).0);
    assert_eq!(one, run(1).0, "a rerun must agree too");
}

/// Largest distance between the same body's centre in the two worlds, m.
fn largest_offset(a: &World, b: &World) -> f64 {
    a.body_ids()
        .map(|id| (a.bodies().pos[a.body_index(id)] - b.bodies().pos[b.body_index(id)]).length())
        .fold(0.0, f64::max)
}

/// The renumbered world follows the one in creation order: the only difference is the order of sums,
/// which can put round-off into a chaotic flow, so 1e-9 m is allowed over these 400 steps (8 ms); measured:
/// 0 m, the sums here having too few terms for their order to matter. A misplaced contact, force or
/// history is caught at once: with a history carried without its sign turned, the worlds end 3.7 cm apart.
#[test]
fn renumbering_changes_only_the_order_of_sums() {
    let (mut plain, mut spatial) = (world(false), world(true));
    let mut most_contacts = 0;
    for _ in 0..400 {
        plain.step();
        spatial.step();
        most_contacts = most_contacts.max(plain.last_pair_contacts + plain.last_wall_contacts);
    }
    let moved = spatial
        .body_ids()
        .filter(|&id| spatial.body_index(id) != id.creation_index())
        .count();
    assert!(moved > 100, "only {moved} of 240 bodies were renumbered");
    assert!(
        most_contacts > 20,
        "at most {most_contacts} contacts: nothing tested"
    );
    assert_eq!(plain.last_pair_contacts, spatial.last_pair_contacts);
    assert_eq!(plain.last_wall_contacts, spatial.last_wall_contacts);
    let offset = largest_offset(&plain, &spatial);
    println!("largest offset after 400 steps: {offset:.3e} m");
    assert!(offset < 1e-9, "bodies differ by {offset:.3e} m");
    for id in plain.body_ids() {
        let (p, s) = (plain.body_index(id), spatial.body_index(id));
        assert_eq!(plain.bodies().tag[p], spatial.bodies().tag[s]);
        assert_eq!(plain.bodies().mass_kg[p], spatial.bodies().mass_kg[s]);
    }
}

/// Runs the renumbered `scene(true, clumps, fused)` for `total` steps on `threads` threads, `chunk`
/// steps per call: 1 calls `step`, more call `run_steps` (the last call shorter when `chunk` does not
/// divide `total`). Returns the world and, per call, the wall and pair contacts of its last step.
fn run_scene(
    threads: usize,
    clumps: bool,
    fused: bool,
    chunk: u64,
    total: u64,
) -> (World, Vec<(usize, usize)>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = scene(true, clumps, fused);
        let mut contacts = Vec::new();
        while w.steps < total {
            if chunk == 1 {
                w.step();
            } else {
                w.run_steps(chunk.min(total - w.steps));
            }
            contacts.push((w.last_wall_contacts, w.last_pair_contacts));
        }
        (w, contacts)
    })
}

/// A renumbered world of lone spheres runs its body phase inside the gather, and with `run_steps` the
/// last step's summation and second half kick too; that must give the bits of the separate phases, with
/// one thread and with two, through rebuilds and wall contacts.
#[test]
fn fused_body_phase_gives_the_same_bits() {
    const STEPS: u64 = 1500;
    let (separate, contacts) = run_scene(1, false, false, 1, STEPS);
    let walls = contacts.iter().map(|c| c.0).max().unwrap_or(0);
    let pairs = contacts.iter().map(|c| c.1).max().unwrap_or(0);
    assert!(
        walls > 20 && pairs > 20,
        "at most {walls} wall and {pairs} pair contacts: nothing tested"
    );
    assert!(separate.neighbor_builds() > 5, "too few rebuilds");
    assert!(separate.times.integrate > std::time::Duration::ZERO);
    assert_eq!(separate.kicks_folded(), 0);
    // 7 steps per call does not divide 1500, so the last call is shorter.
    for (threads, chunk) in [(1, 1), (2, 1), (1, 7), (2, 7)] {
        let (fused, _) = run_scene(threads, false, true, chunk, STEPS);
        assert_eq!(
            fused.times.integrate,
            std::time::Duration::ZERO,
            "the fused world ran the separate body phase"
        );
        // Every step of a run_steps call but its last leaves its kick to the next (a rebuild in a
        // step comes before its pairs, so the layout at its end stands for the next step).
        let calls = STEPS.div_ceil(chunk);
        assert_eq!(
            fused.kicks_folded(),
            STEPS - calls,
            "{calls} calls of {chunk} steps"
        );
        assert_eq!(fused.neighbor_builds(), separate.neighbor_builds());
        assert_eq!(
            state_hash(&fused),
            state_hash(&separate),
            "{threads} threads, {chunk} steps per call"
        );
    }
}

/// A world of clumps folds the summation and second half kick of one step into the next step's body
/// phase within `run_steps`; that must give the bits of `step`, with one thread and with two.
#[test]
fn run_steps_gives_the_bits_of_step_for_clumps() {
    const STEPS: u64 = 1200;
    let (stepped, per_step) = run_scene(1, true, true, 1, STEPS);
    let contacts = per_step.iter().map(|&(w, p)| w.min(p)).max().unwrap_or(0);
    assert!(contacts > 10, "at most {contacts} contacts: nothing tested");
    assert!(stepped.neighbor_builds() > 5, "too few rebuilds");
    assert_eq!(stepped.kicks_folded(), 0);
    for threads in [1, 2] {
        let (run, _) = run_scene(threads, true, true, 7, STEPS);
        assert!(
            run.times.integrate > std::time::Duration::ZERO,
            "the clumps took the fused pass"
        );
        assert_eq!(run.kicks_folded(), STEPS - STEPS.div_ceil(7));
        assert_eq!(run.neighbor_builds(), stepped.neighbor_builds());
        assert_eq!(state_hash(&run), state_hash(&stepped), "{threads} threads");
    }
}

/// `run_steps_until` stops after the first step that meets its condition, in the state stepping one
/// at a time reaches at that step.
#[test]
fn run_steps_until_stops_where_stepping_would() {
    // The worst overlap of each of the first 800 steps; stop above 99.9 % of the largest, which some
    // step of the falling and landing bodies reaches first.
    let mut probe = scene(true, true, true);
    let worst: Vec<f64> = (0..800)
        .map(|_| {
            probe.step();
            probe.worst_pair_overlap.0
        })
        .collect();
    let threshold = 0.999 * worst.iter().copied().fold(0.0, f64::max);
    let expected = 1 + worst.iter().position(|&o| o > threshold).unwrap() as u64;
    assert!(expected > 10, "stops at step {expected}: nothing tested");
    let mut stepped = scene(true, true, true);
    for _ in 0..expected {
        stepped.step();
    }
    let mut run = scene(true, true, true);
    let stop = StopWhen {
        overlap_fraction_above: threshold,
        body_removed: false,
    };
    assert_eq!(run.run_steps_until(5000, &stop), expected);
    assert!(run.kicks_folded() > 0);
    assert_eq!(state_hash(&run), state_hash(&stepped));
}

/// Two materials with the same properties give the bits of one: the pair kernel's copy that packs the
/// coefficients once for a world of one material pair, and its copy that looks them up by each contact's
/// materials, read the same numbers (this fails if either takes another material pair's coefficients).
#[test]
fn one_material_pair_and_twin_materials_give_the_same_bits() {
    let run = |twin: bool| {
        let mut w = scene_of(true, true, true, twin);
        let mut pair_contacts = 0;
        for _ in 0..3000 {
            w.step();
            pair_contacts = pair_contacts.max(w.last_pair_contacts);
        }
        (state_hash(&w), pair_contacts)
    };
    let (one, contacts) = run(false);
    let (twins, _) = run(true);
    assert!(
        contacts > 20,
        "the scene must press bodies together: {contacts} pair contacts"
    );
    assert_eq!(one, twins);
}

/// The fused pass leaves the body arrays' copies of x and v in the slot records until something reads
/// them; the kill plane reads a lone sphere's height in the middle of a step. With a plane that removes
/// the spheres settling at the bottom, the fused world must remove the same ones at the same steps and
/// end with the bits of the separate phases.
#[test]
fn kill_plane_in_the_fused_pass_gives_the_same_bits() {
    const STEPS: u64 = 1500;
    let run = |fused: bool| {
        let mut w = scene(true, false, fused);
        w.set_kill_below(Some(0.012));
        let mut removed = Vec::new();
        while w.steps < STEPS {
            w.run_steps(7.min(STEPS - w.steps));
            removed.push(w.removed_bodies);
        }
        (w, removed)
    };
    let (separate, removed_separate) = run(false);
    let (fused, removed_fused) = run(true);
    assert_eq!(fused.times.integrate, std::time::Duration::ZERO);
    let removed = removed_separate.last().copied().unwrap_or(0);
    assert!(
        removed > 3,
        "the plane removed {removed} bodies: nothing tested"
    );
    assert_eq!(removed_fused, removed_separate);
    assert_eq!(state_hash(&fused), state_hash(&separate));
}

/// The boundaries between the workers' shares move with the workers' busy times (`balance.rs`); nothing
/// computed may depend on where they are. Shares moved by hand, before the first step and again twice
/// while running (each time the next layout's shares), for clumps and for the fused lone spheres, on
/// two and three threads, give the bits of one thread. A pair job whose block boundary moved without
/// its waits (a block summed before its even neighbour) or a gather cut that left a slot to no worker
/// or to two fails it.
#[test]
fn shares_moved_by_hand_give_the_same_bits() {
    const STEPS: u64 = 1200;
    for clumps in [true, false] {
        let reference = run_scene(1, clumps, true, 7, STEPS).0;
        for (threads, blocks, slots) in [(2, 1, 40), (2, -1, -75), (3, 1, -30)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let moved = pool.install(|| {
                let mut w = scene(true, clumps, true);
                w.shift_shares(blocks, slots);
                let mut shifts = Vec::new();
                while w.steps < STEPS {
                    if w.steps == 400 || w.steps == 800 {
                        w.shift_shares(-2 * blocks, -2 * slots);
                    }
                    w.run_steps(7.min(STEPS - w.steps));
                    shifts.push(w.share_shifts());
                }
                assert!(
                    shifts
                        .iter()
                        .any(|(b, s)| b.iter().chain(s).any(|&x| x != 0)),
                    "no share ever moved: nothing tested"
                );
                w
            });
            assert_eq!(
                state_hash(&moved),
                state_hash(&reference),
                "clumps {clumps}, {threads} threads, shares moved by {blocks} blocks, {slots} slots"
            );
        }
    }
}

/// Models that give rolling torque vectors keep them in rows apart from the slot loads, which the pair
/// phases (in one job with two threads or more), the wall stage and both body paths write and read:
/// the same bits with 1, 2 and 3 threads, fused or separate, for lone spheres and for clumps.
#[test]
fn rolling_vector_models_give_the_same_bits() {
    const STEPS: u64 = 1200;
    let models = [
        ContactModel::liggghts(),
        ContactModel {
            rolling: RollingModel::Epsd(EpsdOptions::default()),
            ..ContactModel::default()
        },
    ];
    let run = |threads: usize, clumps: bool, fused: bool, model: ContactModel| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = scene(true, clumps, fused);
            w.set_model(model);
            let mut contacts = 0;
            while w.steps < STEPS {
                w.run_steps(7.min(STEPS - w.steps));
                contacts = contacts.max(w.last_pair_contacts + w.last_wall_contacts);
            }
            (state_hash(&w), contacts)
        })
    };
    for model in models {
        assert!(model.rolling_vectors(), "{model:?}");
        for clumps in [false, true] {
            let (reference, contacts) = run(1, clumps, false, model);
            assert!(contacts > 50, "at most {contacts} contacts: nothing tested");
            for (threads, fused) in [(1, true), (2, true), (3, true), (2, false), (3, false)] {
                assert_eq!(
                    run(threads, clumps, fused, model).0,
                    reference,
                    "{model:?}, clumps {clumps}, {threads} threads, fused {fused}"
                );
            }
        }
    }
}

/// The gather stores only the slot-record rows that are read before its next store (`SideRows::write`):
/// ω̂ and the body centre only for a model whose contacts read them, ω̂ always in a world with the fused
/// pass, which takes the last step's ω̂ from the records. Rows left unwritten are poisoned with NaN here:
/// the default model must step to the same bits, and a model switched to mid-run that reads both must
/// find them fresh, for lone spheres and clumps, fused or separate.
#[test]
fn slot_rows_left_unwritten_are_never_read() {
    let reads_both = ContactModel {
        rolling: RollingModel::Cdt(CdtOptions {
            lever_arm: LeverArm::ContactToCom,
            remove_torsion: true,
            ..CdtOptions::default()
        }),
        ..ContactModel::default()
    };
    let fields = reads_both.side_fields();
    assert!(fields.body_centre && fields.omega_unit, "{fields:?}");
    for clumps in [false, true] {
        for fused in [false, true] {
            let mut clean = scene(true, clumps, fused);
            clean.run_steps(150);
            let mut poisoned = clean.clone();
            poisoned.poison_unwritten_slot_rows();
            clean.run_steps(150);
            poisoned.run_steps(150);
            let case = format!("clumps {clumps}, fused {fused}");
            assert_eq!(
                state_hash(&poisoned),
                state_hash(&clean),
                "default model, {case}"
            );
            poisoned.poison_unwritten_slot_rows();
            clean.set_model(reads_both);
            poisoned.set_model(reads_both);
            let mut contacts = 0;
            for _ in 0..150 {
                clean.run_steps(7);
                poisoned.run_steps(7);
                contacts += clean.last_pair_contacts + clean.last_wall_contacts;
            }
            // Lone spheres touch rarely in this scene (10-20 contacts at a time).
            assert!(
                contacts > 500,
                "{contacts} sampled contacts: nothing tested, {case}"
            );
            assert_eq!(
                state_hash(&poisoned),
                state_hash(&clean),
                "switched model, {case}"
            );
        }
    }
}

/// The worst overlap the pair kernel reports is, bit for bit, the largest δn/min(R_i, R_j) over all
/// sphere pairs of different bodies, worked out pair by pair from the spheres' centres, step after step
/// (the kernel skips the division for batches that cannot beat the worst so far).
#[test]
fn worst_pair_overlap_is_the_largest_over_all_sphere_pairs() {
    for clumps in [true, false] {
        let mut w = scene(true, clumps, false);
        let mut rises = 0;
        let mut last = 0.0;
        for step in 0..400 {
            w.step();
            let s = w.spheres();
            let mut largest = 0.0f64;
            for i in 0..s.pos.len() {
                for j in i + 1..s.pos.len() {
                    if s.body[i] == s.body[j] {
                        continue;
                    }
                    let sum_r = s.radius_m[i] + s.radius_m[j];
                    let dist = (s.pos[i] - s.pos[j]).length_squared().sqrt();
                    if dist < sum_r {
                        largest = largest.max((sum_r - dist) / s.radius_m[i].min(s.radius_m[j]));
                    }
                }
            }
            let reported = w.worst_pair_overlap.0;
            assert_eq!(
                reported.to_bits(),
                largest.to_bits(),
                "step {step}, clumps {clumps}"
            );
            rises += usize::from(reported > last);
            last = reported;
        }
        assert!(
            rises > 20,
            "the worst overlap rose in only {rises} steps: nothing tested"
        );
    }
}
