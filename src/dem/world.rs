//! The simulated world and its step pipeline.
//!
//! One step (velocity Verlet):
//! 1. half kick of v and L, drift of x, rotation of q (per body);
//! 2. sphere elements placed from their bodies;
//! 3. removal below the kill plane, neighbour-list rebuild when a sphere moved more than skin/2;
//! 4. sphere–sphere contacts, one independent result per pair;
//! 5. sphere–wall contacts, one result per sphere;
//! 6. per body: forces and torques summed in a fixed order, gravity, the optional rolling limiter,
//!    the second half kick.
//!
//! Every parallel phase writes only its own slots and every sum runs in a fixed order, so the result
//! is bit-identical with any number of threads.

use std::time::{Duration, Instant};

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dem::bodies::{Bodies, BodySpec, Spheres, push_body};
use crate::dem::contact::{
    ContactHistory, ContactModel, ContactSide, PairForces, sphere_sphere, sphere_wall,
    sphere_wall_with_normal,
};
use crate::dem::integrate::{RotationScheme, rotate_body};
use crate::dem::mixing::{PairParams, PairTable};
use crate::dem::neighbor::NeighborList;
use crate::dem::walls::{Wall, WallTouch};

/// Opt-in limiter against CDT chatter at rest (physics.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RollingLimiter {
    /// Below this |ω| (rad/s) a body gets no rolling torque at all.
    pub omega_dead_band_rad_s: f64,
}

/// Settings of a world that stay fixed during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Time step, s.
    pub dt_s: f64,
    /// Gravitational acceleration, m/s².
    pub gravity_m_s2: DVec3,
    /// Contact model.
    pub model: ContactModel,
    /// Rotation integrator for non-spherical bodies.
    pub rotation: RotationScheme,
    /// Verlet skin, m.
    pub skin_m: f64,
    /// Optional no-overshoot limiter for the rolling torque.
    pub rolling_limiter: Option<RollingLimiter>,
    /// Bodies whose centre of mass falls below this height are removed, m.
    pub kill_below_z_m: Option<f64>,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            dt_s: 1e-5,
            gravity_m_s2: DVec3::new(0.0, 0.0, -9.81),
            model: ContactModel::default(),
            rotation: RotationScheme::default(),
            skin_m: 1e-3,
            rolling_limiter: None,
            kill_below_z_m: None,
        }
    }
}

/// Loads on one sphere from walls.
#[derive(Clone, Copy, Debug, Default)]
struct SphereLoad {
    force: DVec3,
    torque: DVec3,
    roll: DVec3,
}

/// Wall-clock time spent in each phase since the world was made.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PhaseTimes {
    /// Kick, drift, rotation and sphere placement.
    pub integrate: Duration,
    /// Rebuild checks and rebuilds.
    pub neighbor: Duration,
    /// Sphere–sphere contacts.
    pub pairs: Duration,
    /// Sphere–wall contacts.
    pub walls: Duration,
    /// Summation onto bodies and the second kick.
    pub accumulate: Duration,
}

/// Bodies, walls, materials and the pipeline state.
#[derive(Clone, Debug)]
pub struct World {
    /// Rigid bodies.
    pub bodies: Bodies,
    /// Their sphere elements.
    pub spheres: Spheres,
    /// Walls.
    pub walls: Vec<Wall>,
    /// Materials and their pair parameters.
    pub table: PairTable,
    /// Fixed settings.
    pub config: WorldConfig,
    /// Simulated time, s.
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Number of bodies removed by the kill plane.
    pub removed_bodies: usize,
    /// Sphere–sphere contacts in the last force evaluation.
    pub last_pair_contacts: usize,
    /// Sphere–wall contacts in the last force evaluation.
    pub last_wall_contacts: usize,
    /// Largest sphere–sphere overlap of the last evaluation as a fraction of the smaller radius, and the
    /// index of its pair in [`World::neighbor_pair_list`] (`usize::MAX` when no pair touches).
    pub worst_pair_overlap: (f64, usize),
    /// Phase timings.
    pub times: PhaseTimes,
    neighbors: NeighborList,
    wall_history: Vec<ContactHistory>,
    /// Per sphere, which wall history slots may be non-zero (bit w for wall w).
    wall_mask: Vec<u64>,
    wall_slots: usize,
    pair_out: Vec<PairForces>,
    sphere_load: Vec<SphereLoad>,
    include: Vec<bool>,
    dense: Vec<PairParams>,
    dirty: bool,
}

impl World {
    /// An empty world over the given materials.
    pub fn new(table: PairTable, config: WorldConfig) -> Self {
        let dense = table.dense();
        Self {
            bodies: Bodies::default(),
            spheres: Spheres::default(),
            walls: Vec::new(),
            table,
            neighbors: NeighborList::new(config.skin_m),
            config,
            time_s: 0.0,
            steps: 0,
            removed_bodies: 0,
            last_pair_contacts: 0,
            last_wall_contacts: 0,
            worst_pair_overlap: (0.0, usize::MAX),
            times: PhaseTimes::default(),
            wall_history: Vec::new(),
            wall_mask: Vec::new(),
            wall_slots: 0,
            pair_out: Vec::new(),
            sphere_load: Vec::new(),
            include: Vec::new(),
            dense,
            dirty: true,
        }
    }

    /// Adds a body; returns its index.
    pub fn add_body(&mut self, spec: &BodySpec<'_>) -> usize {
        let b = push_body(&mut self.bodies, &mut self.spheres, spec);
        self.dirty = true;
        b
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> usize {
        self.walls.push(wall);
        self.dirty = true;
        self.walls.len() - 1
    }

    /// Removes a body from the simulation (its slot stays, inactive).
    pub fn deactivate_body(&mut self, b: usize) {
        if self.bodies.active[b] {
            self.bodies.active[b] = false;
            self.bodies.vel[b] = DVec3::ZERO;
            self.bodies.ang_mom[b] = DVec3::ZERO;
            self.bodies.omega[b] = DVec3::ZERO;
            self.dirty = true;
        }
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbors.builds
    }

    /// The candidate pairs of the Verlet list (i < j).
    pub fn neighbor_pair_list(&self) -> &[[u32; 2]] {
        &self.neighbors.pairs
    }

    /// Number of candidate pairs in the Verlet list.
    pub fn neighbor_pairs(&self) -> usize {
        self.neighbors.pairs.len()
    }

    /// Re-lays storage after bodies or walls were added and rebuilds the neighbour list.
    fn refresh_layout(&mut self) {
        let n = self.spheres.pos.len();
        let slots = self.walls.len();
        if slots != self.wall_slots || self.wall_history.len() != n * slots {
            let mut history = vec![ContactHistory::default(); n * slots];
            let old_n = self
                .wall_history
                .len()
                .checked_div(self.wall_slots)
                .unwrap_or(0);
            for s in 0..old_n.min(n) {
                for w in 0..self.wall_slots.min(slots) {
                    history[s * slots + w] = self.wall_history[s * self.wall_slots + w];
                }
            }
            self.wall_history = history;
            self.wall_slots = slots;
        }
        // Wall indices only grow, so the bits of existing spheres stay valid; new spheres start clear.
        self.wall_mask.resize(n, 0);
        self.sphere_load.resize(n, SphereLoad::default());
        self.include = self
            .spheres
            .body
            .iter()
            .map(|&b| self.bodies.active[b as usize])
            .collect();
        self.neighbors.rebuild(&self.spheres, &self.include);
        self.pair_out
            .resize(self.neighbors.pairs.len(), PairForces::default());
        self.dirty = false;
    }

    /// Advances the world by one time step.
    pub fn step(&mut self) {
        if self.dirty {
            self.refresh_layout();
            if self.steps == 0 {
                self.compute_contacts();
                self.accumulate_and_kick(0.0);
            }
        }
        let dt = self.config.dt_s;
        let t0 = Instant::now();
        self.kick_drift(dt);
        for w in &mut self.walls {
            w.advance(dt);
        }
        self.place_spheres();
        let t1 = Instant::now();
        self.apply_kill_plane();
        if self.dirty || self.neighbors.needs_rebuild(&self.spheres, &self.include) {
            self.refresh_layout();
        }
        let t2 = Instant::now();
        self.times.integrate += t1 - t0;
        self.times.neighbor += t2 - t1;
        self.compute_contacts();
        let t3 = Instant::now();
        self.accumulate_and_kick(dt);
        self.times.accumulate += t3.elapsed();
        self.time_s += dt;
        self.steps += 1;
    }

    fn kick_drift(&mut self, dt: f64) {
        let h = 0.5 * dt;
        let scheme = self.config.rotation;
        let Bodies {
            pos,
            quat,
            vel,
            ang_mom,
            omega,
            inv_mass,
            inertia_kg_m2,
            inv_inertia,
            force,
            torque,
            active,
            sphere_count,
            ..
        } = &mut self.bodies;
        (pos, quat, vel, ang_mom, omega)
            .into_par_iter()
            .enumerate()
            .with_min_len(512)
            .for_each(|(b, (x, q, v, l, w))| {
                if !active[b] {
                    return;
                }
                *v += force[b] * (h * inv_mass[b]);
                *l += torque[b] * h;
                *x += *v * dt;
                let inv = inv_inertia[b];
                if inv.x == inv.y && inv.y == inv.z {
                    // Isotropic: ω = L/I needs no orientation, and a lone sphere's orientation is invisible,
                    // so only clumps carry theirs along.
                    *w = *l * inv.x;
                    if sphere_count[b] > 1 {
                        *q = rotate_body(scheme, *q, *l, *w, inertia_kg_m2[b], dt);
                    }
                } else {
                    let w_start = Bodies::omega_from(*q, inv, *l);
                    *q = rotate_body(scheme, *q, *l, w_start, inertia_kg_m2[b], dt);
                    *w = Bodies::omega_from(*q, inv, *l);
                }
            });
    }

    fn place_spheres(&mut self) {
        let bodies = &self.bodies;
        let Spheres {
            body,
            offset,
            pos,
            vel,
            ..
        } = &mut self.spheres;
        (pos, vel)
            .into_par_iter()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(s, (x, v))| {
                let b = body[s] as usize;
                let off = offset[s];
                if off == DVec3::ZERO {
                    *x = bodies.pos[b];
                    *v = bodies.vel[b];
                } else {
                    let arm = bodies.quat[b] * off;
                    *x = bodies.pos[b] + arm;
                    *v = bodies.vel[b] + bodies.omega[b].cross(arm);
                }
            });
    }

    fn apply_kill_plane(&mut self) {
        let Some(z_kill) = self.config.kill_below_z_m else {
            return;
        };
        for b in 0..self.bodies.len() {
            if self.bodies.active[b] && self.bodies.pos[b].z < z_kill {
                self.deactivate_body(b);
                self.removed_bodies += 1;
            }
        }
    }

    #[inline(always)]
    fn side(bodies: &Bodies, spheres: &Spheres, s: usize) -> ContactSide {
        let b = spheres.body[s] as usize;
        ContactSide {
            pos: spheres.pos[s],
            vel: spheres.vel[s],
            omega: bodies.omega[b],
            radius_m: spheres.radius_m[s],
            body_mass_kg: bodies.mass_kg[b],
            body_com: bodies.pos[b],
        }
    }

    fn compute_contacts(&mut self) {
        let t0 = Instant::now();
        let dt = self.config.dt_s;
        let model = self.config.model;
        let n_mat = self.table.len();
        let dense = &self.dense;
        let bodies = &self.bodies;
        let spheres = &self.spheres;
        // Each pair yields (contacts, worst overlap fraction, pair index); max with an index tie-break is
        // independent of how rayon splits the work.
        let (contacts, worst) = self
            .neighbors
            .pairs
            .par_iter()
            .zip(self.neighbors.history.par_iter_mut())
            .zip(self.pair_out.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .map(|(k, ((pair, history), out))| {
                let (i, j) = (pair[0] as usize, pair[1] as usize);
                let a = Self::side(bodies, spheres, i);
                let b = Self::side(bodies, spheres, j);
                match sphere_sphere(&a, &b) {
                    Some(mut scratch) => {
                        let p = &dense
                            [spheres.material[i] as usize * n_mat + spheres.material[j] as usize];
                        let frac = scratch.delta_n_m / a.radius_m.min(b.radius_m);
                        *out = model.evaluate(p, &mut scratch, history, dt);
                        (1usize, (frac, k))
                    }
                    None => {
                        *history = ContactHistory::default();
                        *out = PairForces::default();
                        (0, (0.0, usize::MAX))
                    }
                }
            })
            .reduce(
                || (0, (0.0, usize::MAX)),
                |a, b| (a.0 + b.0, worse(a.1, b.1)),
            );
        self.last_pair_contacts = contacts;
        self.worst_pair_overlap = worst;
        let t1 = Instant::now();
        self.times.pairs += t1 - t0;

        let walls = &self.walls;
        let slots = self.wall_slots;
        let include = &self.include;
        self.last_wall_contacts = if slots == 0 {
            self.sphere_load
                .iter_mut()
                .for_each(|l| *l = SphereLoad::default());
            0
        } else {
            self.wall_history
                .par_chunks_mut(slots)
                .zip(self.wall_mask.par_iter_mut())
                .zip(self.sphere_load.par_iter_mut())
                .enumerate()
                .with_min_len(512)
                .map(|(s, ((history, mask), load))| {
                    *load = SphereLoad::default();
                    if !include[s] {
                        return 0usize;
                    }
                    let (x, r) = (spheres.pos[s], spheres.radius_m[s]);
                    let mut side = None;
                    let mut count = 0;
                    for (w, wall) in walls.iter().enumerate() {
                        // Bit w of the mask says whether history slot w holds anything; walls past the
                        // 64th are always treated as possibly holding history.
                        let bit = if w < 64 { 1u64 << w } else { 0 };
                        let touch = wall.touch(x, r);
                        let side = match touch {
                            Some(_) => *side.get_or_insert_with(|| Self::side(bodies, spheres, s)),
                            None => {
                                if *mask & bit != 0 || bit == 0 {
                                    history[w] = ContactHistory::default();
                                    *mask &= !bit;
                                }
                                continue;
                            }
                        };
                        let scratch = match touch {
                            Some(WallTouch::Plane(normal, delta)) => Some(sphere_wall_with_normal(
                                &side,
                                normal,
                                delta,
                                wall.velocity_m_s,
                            )),
                            Some(WallTouch::Point(p)) => sphere_wall(&side, p, wall.velocity_m_s),
                            None => None,
                        };
                        let Some(mut scratch) = scratch else {
                            if *mask & bit != 0 || bit == 0 {
                                history[w] = ContactHistory::default();
                                *mask &= !bit;
                            }
                            continue;
                        };
                        let p =
                            &dense[spheres.material[s] as usize * n_mat + wall.material as usize];
                        let f = model.evaluate(p, &mut scratch, &mut history[w], dt);
                        *mask |= bit;
                        load.force += f.force_i;
                        load.torque += f.torque_i;
                        load.roll += f.roll_i;
                        count += 1;
                    }
                    count
                })
                .sum()
        };
        self.times.walls += t1.elapsed();
    }

    /// Sums contact loads onto bodies in a fixed order, adds gravity and applied forces, applies the
    /// rolling limiter, and (for dt > 0) performs the second half kick.
    fn accumulate_and_kick(&mut self, dt: f64) {
        let h = 0.5 * dt;
        let gravity = self.config.gravity_m_s2;
        let limiter = self.config.rolling_limiter;
        let step_dt = self.config.dt_s;
        let spheres = &self.spheres;
        let load = &self.sphere_load;
        let nl = &self.neighbors;
        let out = &self.pair_out;
        let Bodies {
            pos,
            quat,
            vel,
            ang_mom,
            omega,
            mass_kg,
            inv_mass,
            inertia_kg_m2,
            inv_inertia,
            force,
            torque,
            applied_force,
            first_sphere,
            sphere_count,
            active,
            ..
        } = &mut self.bodies;
        (force, torque, vel, ang_mom, omega)
            .into_par_iter()
            .enumerate()
            .with_min_len(512)
            .for_each(|(b, (f_out, t_out, v, l, w))| {
                if !active[b] {
                    *f_out = DVec3::ZERO;
                    *t_out = DVec3::ZERO;
                    return;
                }
                let mut f = DVec3::ZERO;
                let mut t = DVec3::ZERO;
                let mut roll = DVec3::ZERO;
                let first = first_sphere[b] as usize;
                for s in first..first + sphere_count[b] as usize {
                    let mut fs = load[s].force;
                    let mut ts = load[s].torque;
                    roll += load[s].roll;
                    for k in nl.row_start[s] as usize..nl.row_start[s + 1] as usize {
                        let p = &out[k];
                        fs += p.force_i;
                        ts += p.torque_i;
                        roll += p.roll_i;
                    }
                    for &k in &nl.col_pairs[nl.col_start[s] as usize..nl.col_start[s + 1] as usize]
                    {
                        let p = &out[k as usize];
                        fs -= p.force_i;
                        ts += p.torque_j;
                        roll += p.roll_j;
                    }
                    f += fs;
                    t += (spheres.pos[s] - pos[b]).cross(fs) + ts;
                }
                if let Some(lim) = limiter {
                    roll = limit_rolling(roll, *w, quat[b], inertia_kg_m2[b], step_dt, lim);
                }
                f += gravity * mass_kg[b] + applied_force[b];
                t += roll;
                *f_out = f;
                *t_out = t;
                if dt > 0.0 {
                    *v += f * (h * inv_mass[b]);
                    *l += t * h;
                    *w = Bodies::omega_from(quat[b], inv_inertia[b], *l);
                }
            });
    }
}

/// The larger overlap fraction; equal fractions go to the lower pair index (deterministic reductions).
fn worse(a: (f64, usize), b: (f64, usize)) -> (f64, usize) {
    if a.0 > b.0 || (a.0 == b.0 && a.1 <= b.1) {
        a
    } else {
        b
    }
}

/// No-overshoot limiter (physics.md §5, recommendation 1): no rolling torque below the dead band, and the
/// component along ω̂ never larger than I_eff |ω| / dt, so one step cannot reverse the spin.
fn limit_rolling(
    roll: DVec3,
    omega: DVec3,
    quat: glam::DQuat,
    inertia: DVec3,
    dt: f64,
    lim: RollingLimiter,
) -> DVec3 {
    let speed = omega.length();
    if speed < lim.omega_dead_band_rad_s || speed == 0.0 {
        return DVec3::ZERO;
    }
    let unit = omega / speed;
    let along = roll.dot(unit);
    if along >= 0.0 {
        return roll;
    }
    let body_unit = quat.inverse() * unit;
    let i_eff = body_unit.x * body_unit.x * inertia.x
        + body_unit.y * body_unit.y * inertia.y
        + body_unit.z * body_unit.z * inertia.z;
    let max_along = i_eff * speed / dt;
    if -along > max_along {
        roll * (max_along / -along)
    } else {
        roll
    }
}
