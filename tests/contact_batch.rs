//! The pair kernel evaluates four contacts at once (`Batch` lanes); walls and the physics checks evaluate
//! one at a time (`f64`). Both run the same stage code, so a contact must come out the same to the bit
//! whichever way it is evaluated and whatever the other lanes hold. This test would fail on a lane
//! operation that rounds differently (a fused multiply-add, a reciprocal estimate, a reordered sum) or on a
//! lane-wise choice that leaks one lane's branch into another.

use glam::DVec3;
use repose::dem::contact::lanes::{Batch, LANES, Vec3, lane};
use repose::dem::contact::{
    CdtOptions, Coefficients, ContactHistory, ContactModel, ContactSide, EpsdOptions, HistoryLanes,
    LeverArm, PairForces, RollingModel, Side, SideRows, sphere_sphere, sphere_wall_with_normal,
};
use repose::dem::{Interaction, Material, PairParams};
use repose::rng::SeededRng;

fn side(rng: &mut SeededRng, pos: DVec3, radius: f64) -> ContactSide {
    let body_mass_kg = rng.range(1e-3, 2e-2);
    let mut v = |s: f64| DVec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s));
    let omega = v(3.0);
    ContactSide {
        pos,
        vel: v(0.2),
        omega,
        omega_unit: omega.normalize_or_zero(),
        radius_m: radius,
        body_mass_kg,
        body_com: pos + v(0.01),
    }
}

/// Four overlapping pairs with unequal radii, masses and spins, and histories large enough that some
/// lanes slide (Coulomb cap) while others stick.
fn contacts(seed: u64) -> Vec<(ContactSide, ContactSide, ContactHistory)> {
    let mut rng = SeededRng::new(seed);
    (0..LANES)
        .map(|l| {
            let (ra, rb) = (rng.range(0.004, 0.008), rng.range(0.004, 0.008));
            let a = DVec3::new(rng.uniform(), rng.uniform(), rng.uniform());
            let dir = DVec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            )
            .normalize();
            let b = a + dir * (ra + rb - rng.range(1e-6, 5e-5));
            let shear = if l % 2 == 0 { 1e-4 } else { 1e-8 };
            let history = ContactHistory {
                shear_m: DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.3) * shear,
                roll_torque_nm: DVec3::new(1.0, -2.0, 0.5) * rng.range(0.0, 1e-4),
            };
            (side(&mut rng, a, ra), side(&mut rng, b, rb), history)
        })
        .collect()
}

fn params() -> Coefficients {
    let coal = Material::from_youngs(4.0e8, 0.3, 1500.0);
    let steel = Material::from_youngs(2.0e9, 0.29, 7800.0);
    Coefficients::from(&PairParams::mix(
        &coal,
        &steel,
        &Interaction {
            restitution: 0.6,
            static_friction: 0.4,
            rolling_friction: 0.05,
        },
    ))
}

fn bits(v: DVec3) -> [u64; 3] {
    v.to_array().map(f64::to_bits)
}

/// The default model, the LIGGGHTS variant, EPSD, and CDT with the lever arm to the body centre (the
/// one that reads the body centre).
fn models() -> [ContactModel; 4] {
    [
        ContactModel::default(),
        ContactModel::liggghts(),
        ContactModel {
            rolling: RollingModel::Epsd(EpsdOptions::default()),
            ..ContactModel::default()
        },
        ContactModel {
            rolling: RollingModel::Cdt(CdtOptions {
                lever_arm: LeverArm::ContactToCom,
                ..CdtOptions::default()
            }),
            ..ContactModel::default()
        },
    ]
}

#[test]
fn batched_contacts_equal_single_contacts_bit_for_bit() {
    let models = models();
    let p = params();
    let mut slid = [0usize; 2];
    for seed in 1..=25 {
        let set = contacts(seed);
        for model in &models {
            let fields = model.side_fields();
            // Through the slot records and transposes the pair kernel uses.
            let rows_a: Vec<SideRows> = set.iter().map(|c| SideRows::new(&c.0, 0)).collect();
            let rows_b: Vec<SideRows> = set.iter().map(|c| SideRows::new(&c.1, 0)).collect();
            let a = Side::from_rows(std::array::from_fn(|l| &rows_a[l]), fields);
            let b = Side::from_rows(std::array::from_fn(|l| &rows_b[l]), fields);
            let mut lanes = HistoryLanes::<Batch>::gather(std::array::from_fn(|l| set[l].2));
            let mut batch = sphere_sphere(&a, &b);
            let forces = model.evaluate(&Coefficients::splat(&p), &mut batch, &mut lanes, 1e-5);
            for (l, (sa, sb, h)) in set.iter().enumerate() {
                let mut one = sphere_sphere(&Side::from(sa), &Side::from(sb));
                let mut history = HistoryLanes::from(*h);
                let f = model.evaluate(&p, &mut one, &mut history, 1e-5);
                let what = format!("seed {seed}, lane {l}, model {model:?}");
                same_as_lane(&forces, &lanes, l, &f, &history, &what);
                // Count the branches taken, so the test is known to cover both: a sliding contact's
                // tangential force sits on the Coulomb cap μs·F_n,el (default reference; the LIGGGHTS
                // variant caps at μs·|F_n|, so this count is conservative for it).
                let en = DVec3::from(one.en);
                let tangential = DVec3::from(f.force_i) - en * one.fn_total_n;
                let cap = 0.4 * one.fn_elastic_n;
                let sliding = tangential.length() >= cap * (1.0 - 1e-9);
                slid[sliding as usize] += 1;
            }
        }
    }
    assert!(slid[0] > 20 && slid[1] > 20, "stick/slip coverage {slid:?}");
}

/// Lane `l` of a batch's forces and kept history are the single contact's, bit for bit.
fn same_as_lane(
    forces: &PairForces<Batch>,
    lanes: &HistoryLanes<Batch>,
    l: usize,
    f: &PairForces,
    history: &HistoryLanes,
    what: &str,
) {
    assert_eq!(
        bits(forces.force_i.lane(l)),
        bits(f.force_i.into()),
        "force, {what}"
    );
    assert_eq!(
        bits(forces.torque_i.lane(l)),
        bits(f.torque_i.into()),
        "{what}"
    );
    assert_eq!(
        bits(forces.torque_j.lane(l)),
        bits(f.torque_j.into()),
        "{what}"
    );
    assert_eq!(bits(forces.roll_i.lane(l)), bits(f.roll_i.into()), "{what}");
    assert_eq!(bits(forces.roll_j.lane(l)), bits(f.roll_j.into()), "{what}");
    assert_eq!(
        lane(forces.roll_size_i, l).to_bits(),
        f.roll_size_i.to_bits(),
        "{what}"
    );
    assert_eq!(
        lane(forces.roll_size_j, l).to_bits(),
        f.roll_size_j.to_bits(),
        "{what}"
    );
    let (kept, single) = (lanes.lane(l), ContactHistory::from(*history));
    assert_eq!(bits(kept.shear_m), bits(single.shear_m), "history, {what}");
    assert_eq!(
        bits(kept.roll_torque_nm),
        bits(single.roll_torque_nm),
        "{what}"
    );
}

/// Four wall contacts (planes at random tilts, a moving wall, unequal spheres and histories), lane by
/// lane as the wall stage batches them and one at a time.
fn wall_contacts(seed: u64) -> Vec<(ContactSide, DVec3, f64, DVec3, ContactHistory)> {
    let mut rng = SeededRng::new(seed);
    contacts(seed)
        .into_iter()
        .enumerate()
        .map(|(l, (sphere, _, history))| {
            let normal = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), 1.0).normalize();
            let delta = rng.range(1e-7, 5e-5);
            let wall_vel = if l % 2 == 0 {
                DVec3::new(0.0, 0.0, 0.01)
            } else {
                DVec3::ZERO
            };
            (sphere, normal, delta, wall_vel, history)
        })
        .collect()
}

#[test]
fn batched_wall_contacts_equal_single_wall_contacts_bit_for_bit() {
    let p = params();
    let mut slid = [0usize; 2];
    for seed in 1..=25 {
        let set = wall_contacts(seed);
        for model in &models() {
            let rows: Vec<SideRows> = set.iter().map(|c| SideRows::new(&c.0, 0)).collect();
            let side = Side::from_rows(std::array::from_fn(|l| &rows[l]), model.side_fields());
            let en = Vec3::gather(std::array::from_fn(|l| set[l].1));
            let delta = Batch::new(std::array::from_fn(|l| set[l].2));
            let wall_vel = Vec3::gather(std::array::from_fn(|l| set[l].3));
            let mut lanes = HistoryLanes::<Batch>::gather(std::array::from_fn(|l| set[l].4));
            let mut batch = sphere_wall_with_normal(&side, en, delta, wall_vel);
            let forces = model.evaluate(&Coefficients::splat(&p), &mut batch, &mut lanes, 1e-5);
            for (l, (sphere, en, delta, wall_vel, h)) in set.iter().enumerate() {
                let mut one = sphere_wall_with_normal(
                    &Side::from(sphere),
                    (*en).into(),
                    *delta,
                    (*wall_vel).into(),
                );
                let mut history = HistoryLanes::from(*h);
                let f = model.evaluate(&p, &mut one, &mut history, 1e-5);
                let what = format!("wall, seed {seed}, lane {l}, model {model:?}");
                same_as_lane(&forces, &lanes, l, &f, &history, &what);
                let tangential = DVec3::from(f.force_i) - *en * one.fn_total_n;
                let sliding = tangential.length() >= 0.4 * one.fn_elastic_n * (1.0 - 1e-9);
                slid[sliding as usize] += 1;
            }
        }
    }
    assert!(slid[0] > 20 && slid[1] > 20, "stick/slip coverage {slid:?}");
}
