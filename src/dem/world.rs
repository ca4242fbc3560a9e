//! The simulated world and its step pipeline.
//!
//! One step (velocity Verlet), in the seven steps ARCHITECTURE.md numbers; the parallel ones run by the
//! world's thread team (see `team.rs`) on shares fixed within the step (between steps the balance moves
//! them towards equal busy times, `balance.rs`):
//! 1. a layout refresh when the lists are stale (the neighbour rebuild when walls were added or moved
//!    more than skin/2, renumbering, the per-slot arrays);
//! 2. the walls' prescribed motion;
//! 3. the body phase, per body: half kick of v and L, drift of x, rotation of q, sphere elements placed;
//! 4. removal below the kill plane;
//! 5. the gather, per slot (spatial order): the sphere states into one compact array and the rebuild
//!    check (a sphere moved more than skin/2); then per share, the sphere–wall contacts of its wall
//!    candidates, four at a time, which start the slots' loads (`wall_stage.rs`);
//! 6. sphere–sphere contacts block by block, even blocks before their odd neighbours (neighbor.rs), in
//!    one team job over fixed block shares, an odd block at a share boundary waiting for its even
//!    neighbour in the other share; each contact added to both slots' loads;
//! 7. per body: loads summed over its spheres in sphere order (rolling torques given as sizes times the
//!    body's ω̂), gravity, the optional rolling limiter, the second half kick.
//!
//! A world of lone spheres kept in slot order runs 3 and 5 as one pass over the slots
//! ([`World::integrate_and_gather`]), and rebuilds after it when the pass found a sphere past the skin.
//! Within [`World::run_steps`] the first pass of a step (3, or 3 and 5) also runs the last step's 7,
//! which then takes no pass of its own (`body_load.rs` holds what the copies of 5 share, so they give
//! the same bits).
//!
//! No two workers write the same element, and every sum runs in an order fixed by the geometry, so the
//! result is bit-identical with any number of threads.
//!
//! This file holds the state and the step's order; each phase lives in a file of its own:
//! `layout.rs` (1 and 4), `shares.rs` (the team's work shares), `body_phase.rs` (3 and 7), `gather.rs`
//! (5), `fused_pass.rs` (3 and 5 for lone spheres), `pairs.rs` (6).

mod body_phase;
mod fused_pass;
mod gather;
mod layout;
mod pairs;
mod shares;

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use self::shares::Shares;
use crate::dem::balance::Balance;
use crate::dem::bodies::{Bodies, BodyId, BodySpec, Spheres, push_body};
use crate::dem::body_load::BodyForcing;
use crate::dem::contact::lanes::Row;
use crate::dem::contact::{
    Coefficients, ContactModel, HistoryColumns, HistoryRows, PairConstants, SideRows,
};
use crate::dem::integrate::RotationScheme;
use crate::dem::mixing::PairTable;
use crate::dem::neighbor::NeighborList;
use crate::dem::team::Team;
use crate::dem::walls::{Wall, WallId};

/// Opt-in limiter against CDT chatter at rest (docs/physics.md §5).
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
    /// Worlds with fewer spheres step on one thread (a thread team costs more than it saves there).
    #[serde(default = "default_large_world_spheres")]
    pub parallel_min_spheres: usize,
    /// Worlds with at least this many spheres re-store their bodies in spatial order at neighbour
    /// rebuilds (`renumber.rs`), so body indices change; ids ([`World::body_index`]) do not.
    #[serde(default = "default_large_world_spheres")]
    pub spatial_order_min_spheres: usize,
    /// Run the body phase inside the gather when the world is lone spheres in slot order
    /// ([`World::integrate_and_gather`]; the same bits either way, `tests/determinism.rs`).
    #[serde(default = "fused_by_default")]
    pub fuse_lone_sphere_phases: bool,
    /// Move the boundaries between the worker threads' shares towards equal busy times every 128 steps
    /// (`balance.rs`); results do not depend on the shares.
    #[serde(default = "balance_by_default")]
    pub balance_shares: bool,
}

fn fused_by_default() -> bool {
    true
}

fn balance_by_default() -> bool {
    true
}

/// Where a world counts as large: it steps on the thread team and is kept in spatial order.
fn default_large_world_spheres() -> usize {
    1000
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
            parallel_min_spheres: default_large_world_spheres(),
            spatial_order_min_spheres: default_large_world_spheres(),
            fuse_lone_sphere_phases: fused_by_default(),
            balance_shares: balance_by_default(),
        }
    }
}

/// When [`World::run_steps_until`] stops early: after a step whose contact statistics a caller checks
/// step by step. The default never stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopWhen {
    /// After a step whose worst pair overlap, as a fraction of the smaller radius, is above this.
    pub overlap_fraction_above: f64,
    /// After a step in which the kill plane removed a body.
    pub body_removed: bool,
}

impl Default for StopWhen {
    fn default() -> Self {
        Self {
            overlap_fraction_above: f64::INFINITY,
            body_removed: false,
        }
    }
}

impl StopWhen {
    fn met(&self, world: &World, removed_before: usize) -> bool {
        world.worst_pair_overlap.0 > self.overlap_fraction_above
            || (self.body_removed && world.removed_bodies > removed_before)
    }
}

/// A touching pair's weight in the pair phase's shares, in units of a candidate pair apart. An estimate
/// from timing builds on one thread: the touch test costs about 7 ns per sphere-step over 3.2 candidate
/// pairs, the rest of the phase about 45 over 2 contacts.
const TOUCHING_PAIR_WEIGHT: u64 = 9;

/// Contact loads summed onto one sphere (slot order), in rows so that the pair kernel adds a lane's
/// result with one vector operation per quantity; one cache line per slot. The rolling torque vectors of
/// the models that give them are kept apart (`World::roll_load`): with them in a third row, half the
/// slots' loads spanned two lines, and leaving them out is 2–3 ns per sphere-step faster
/// (bench, one thread).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(crate) struct SphereLoad {
    /// Force, N (fourth value zero).
    pub(crate) force: Row,
    /// Tangential torque about the sphere centre (N·m), and in the fourth value the summed rolling
    /// torque sizes of a model whose rolling torques lie along the body's ω̂ (N·m, `RollingTorques`):
    /// the body's rolling torque then has that size times its ω̂.
    pub(crate) torque: Row,
}

/// Wall-clock time spent in each phase since the world was made.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PhaseTimes {
    /// Kick, drift, rotation and sphere placement (within `World::run_steps`, with the last step's
    /// summation and second kick).
    pub integrate: Duration,
    /// Rebuild checks and rebuilds.
    pub neighbor: Duration,
    /// Sphere–sphere contacts.
    pub pairs: Duration,
    /// Gathering sphere states in slot order and sphere–wall contacts (for lone spheres in slot order,
    /// with the body phase, and within `World::run_steps` the last step's summation too).
    pub walls: Duration,
    /// Summation onto bodies and the second kick, where a step runs them in a phase of their own.
    pub accumulate: Duration,
}

/// One number per step phase (seconds, or ns per sphere-step), as the CLI's JSON reports them.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PerPhase {
    /// Kick, drift, rotation and sphere placement (as [`PhaseTimes`] counts them).
    pub integrate: f64,
    /// Rebuild checks and rebuilds.
    pub neighbor: f64,
    /// Sphere–sphere contacts.
    pub pairs: f64,
    /// Gathering sphere states and sphere–wall contacts.
    pub walls: f64,
    /// Summation onto bodies and the second kick.
    pub accumulate: f64,
}

impl PhaseTimes {
    /// Each phase's time since `earlier` (for example `PhaseTimes::default()`), converted by `f`.
    pub fn since(&self, earlier: &PhaseTimes, f: impl Fn(Duration) -> f64) -> PerPhase {
        PerPhase {
            integrate: f(self.integrate - earlier.integrate),
            neighbor: f(self.neighbor - earlier.neighbor),
            pairs: f(self.pairs - earlier.pairs),
            walls: f(self.walls - earlier.walls),
            accumulate: f(self.accumulate - earlier.accumulate),
        }
    }
}

/// Bodies, walls, materials and the pipeline state.
#[derive(Clone, Debug)]
///
/// The state is private: what the step caches from it (the dense pair table from `table`, the skin in
/// the neighbour list, the pair constants from radii and masses, the slot records from the bodies)
/// stays true because every change goes through a method that knows what it invalidates.
pub struct World {
    bodies: Bodies,
    spheres: Spheres,
    walls: Vec<Wall>,
    table: PairTable,
    config: WorldConfig,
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
    /// The largest of those overlaps over every evaluation since the world was made (what a time-step
    /// study compares: the health monitor sees only the ones above its limit).
    peak_pair_overlap: f64,
    /// Phase timings.
    pub times: PhaseTimes,
    neighbors: NeighborList,
    /// What the contact kernels need of each sphere, gathered once per step in slot order: one record
    /// per slot instead of nine scattered arrays read for every contact side.
    kin: Vec<SideRows>,
    /// Centre and radius per slot (x, y, z, R), a copy of `kin` that the touch test of the pair
    /// kernel reads: two slots per cache line instead of a line per slot (measured: the touch test
    /// reading the records instead is 4 ns per sphere-step slower).
    balls: Vec<[f64; 4]>,
    load: Vec<SphereLoad>,
    /// Per slot, the rolling torque on the sphere's body of a model that gives vectors
    /// (`ContactModel::rolling_vectors`), N·m (fourth value zero); empty for the other models.
    roll_load: Vec<Row>,
    /// The wall candidates' histories written by this step's gather, aligned with
    /// `neighbors.wall_history` (which holds the last step's) and swapped with it once the layout is
    /// final (`wall_stage.rs`).
    wall_history_next: HistoryColumns,
    /// Every body a lone isotropic sphere, and slot a = sphere a = body a for every active body (what
    /// renumbering makes of a world of spheres): the step then runs the body phase inside the gather
    /// ([`World::integrate_and_gather`]).
    lone_spheres_in_slot_order: bool,
    /// For the first this many bodies (lone spheres in slot order), the fused pass has left their
    /// centres, velocities, ω and ω̂ in the slot records only: the body arrays' and the sphere arrays'
    /// copies wait for [`World::sync_lone_spheres`] (0: all in step).
    lone_behind: usize,
    /// Steps whose summation and second half kick ran inside the next step's first pass.
    kicks_folded: u64,
    /// ω/|ω| per body, set with ω in the first phase.
    omega_unit: Vec<DVec3>,
    /// World-frame inverse inertia tensor per body, set with the orientation in the first phase.
    inv_inertia_world: Vec<DMat3>,
    include: Vec<bool>,
    /// Current storage index of each body id, by creation index.
    index_of_id: Vec<u32>,
    /// Per material pair (row-major), the coefficients the contact stages read.
    dense: Vec<Coefficients>,
    /// The index in `dense` of the material pair of every sphere pair when all spheres in the layout
    /// share one material (set at each layout refresh; a sphere's material is fixed at its creation).
    one_pair_kind: Option<usize>,
    /// R* and √m* of each candidate pair, aligned with the neighbour list's pairs (set at each layout
    /// refresh: radii and body masses are fixed at creation).
    pair_constants: Vec<PairConstants>,
    shares: Shares,
    /// Where the shares' boundaries have moved to follow the workers' busy times (`balance.rs`).
    balance: Balance,
    team: Option<Arc<Team>>,
    dirty: bool,
}

/// The material every included sphere has, if they share one.
fn one_material<M: Copy + PartialEq>(material: &[M], include: &[bool]) -> Option<M> {
    let mut included = material.iter().zip(include).filter(|(_, inc)| **inc);
    let (&first, _) = included.next()?;
    included.all(|(&m, _)| m == first).then_some(first)
}

/// Cuts `s` into the given sorted, non-overlapping ranges (gaps between them are skipped).
fn split_ranges<'a, T>(mut s: &'a mut [T], ranges: &[(usize, usize)]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(ranges.len());
    let mut offset = 0;
    for &(a, b) in ranges {
        let rest = std::mem::take(&mut s);
        let (_, rest) = rest.split_at_mut(a - offset);
        let (mid, rest) = rest.split_at_mut(b - a);
        out.push(mid);
        s = rest;
        offset = b;
    }
    out
}

/// [`split_ranges`], or empty slices for an empty `v` (a per-slot array the model does not use).
fn split_or_empty<'a, T>(v: &'a mut [T], ranges: &[(usize, usize)]) -> Vec<&'a mut [T]> {
    if v.is_empty() {
        ranges.iter().map(|_| <&mut [T]>::default()).collect()
    } else {
        split_ranges(v, ranges)
    }
}

/// [`split_ranges`] for both columns of a history (the rolling spring's empty ones when it has none).
fn split_history<'a>(h: &'a mut HistoryColumns, ranges: &[(usize, usize)]) -> Vec<HistoryRows<'a>> {
    let shear = split_ranges(&mut h.shear_m, ranges);
    let roll = if h.roll_torque_nm.is_empty() {
        ranges.iter().map(|_| <&mut [DVec3]>::default()).collect()
    } else {
        split_ranges(&mut h.roll_torque_nm, ranges)
    };
    shear
        .into_iter()
        .zip(roll)
        .map(|(shear_m, roll_torque_nm)| HistoryRows {
            shear_m,
            roll_torque_nm,
        })
        .collect()
}

impl World {
    /// An empty world over the given materials.
    pub fn new(table: PairTable, config: WorldConfig) -> Self {
        let dense = table.dense().iter().map(Coefficients::from).collect();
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
            peak_pair_overlap: 0.0,
            times: PhaseTimes::default(),
            kin: Vec::new(),
            balls: Vec::new(),
            load: Vec::new(),
            roll_load: Vec::new(),
            wall_history_next: HistoryColumns::default(),
            lone_spheres_in_slot_order: false,
            lone_behind: 0,
            kicks_folded: 0,
            omega_unit: Vec::new(),
            inv_inertia_world: Vec::new(),
            include: Vec::new(),
            index_of_id: Vec::new(),
            dense,
            one_pair_kind: None,
            pair_constants: Vec::new(),
            shares: Shares::default(),
            balance: Balance::default(),
            team: None,
            dirty: true,
        }
    }

    /// Adds a body; returns its id, which is also its index until the world renumbers its bodies (worlds
    /// of at least [`WorldConfig::spatial_order_min_spheres`] spheres, at neighbour rebuilds).
    pub fn add_body(&mut self, spec: &BodySpec<'_>) -> BodyId {
        let b = push_body(&mut self.bodies, &mut self.spheres, spec);
        self.index_of_id.push(b as u32);
        self.dirty = true;
        BodyId::of_creation(b)
    }

    /// Every body's id, in creation order (inactive bodies too).
    pub fn body_ids(&self) -> impl Iterator<Item = BodyId> + use<> {
        (0..self.index_of_id.len()).map(BodyId::of_creation)
    }

    /// Current storage index of the body with stable id `id`.
    pub fn body_index(&self, id: BodyId) -> usize {
        self.index_of_id[id.creation_index()] as usize
    }

    /// Adds a wall; returns its id.
    pub fn add_wall(&mut self, wall: Wall) -> WallId {
        self.walls.push(wall);
        self.dirty = true;
        WallId(self.walls.len() as u32 - 1)
    }

    /// The rigid bodies, by storage index ([`World::body_index`] finds a body's).
    pub fn bodies(&self) -> &Bodies {
        &self.bodies
    }

    /// Their sphere elements, by storage index.
    pub fn spheres(&self) -> &Spheres {
        &self.spheres
    }

    /// The walls, in the order they were added (a wall's [`WallId`] is its place here).
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The wall with id `id`.
    pub fn wall(&self, id: WallId) -> &Wall {
        &self.walls[id.0 as usize]
    }

    /// The wall with id `id`, to change its velocity or take it out (`active`); a wall that moves
    /// more than half the skin triggers a neighbour rebuild by itself.
    pub fn wall_mut(&mut self, id: WallId) -> &mut Wall {
        &mut self.walls[id.0 as usize]
    }

    /// The materials and their pair parameters (fixed when the world is made).
    pub fn table(&self) -> &PairTable {
        &self.table
    }

    /// The settings.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Gravity from the next step on, m/s² (the tilt test turns it).
    pub fn set_gravity(&mut self, gravity_m_s2: DVec3) {
        self.config.gravity_m_s2 = gravity_m_s2;
    }

    /// The contact model from the next step on (a model that gains or loses the rolling spring or
    /// rolling vectors gets its per-contact columns at that step).
    pub fn set_model(&mut self, model: ContactModel) {
        self.config.model = model;
    }

    /// The kill plane from the next step on, m.
    pub fn set_kill_below(&mut self, z_m: Option<f64>) {
        self.config.kill_below_z_m = z_m;
    }

    /// An external force on the body with id `id` from the next step on, N (verification cases load
    /// a body through it).
    pub fn set_applied_force(&mut self, id: BodyId, force_n: DVec3) {
        let b = self.body_index(id);
        self.bodies.applied_force[b] = force_n;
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

    /// The largest sphere–sphere overlap of any evaluation so far, as a fraction of the smaller radius.
    pub fn peak_pair_overlap(&self) -> f64 {
        self.peak_pair_overlap
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbors.builds
    }

    /// Steps so far whose summation and second half kick ran inside the next step's first pass
    /// ([`World::run_steps`]).
    pub fn kicks_folded(&self) -> u64 {
        self.kicks_folded
    }

    /// The candidate pairs of the Verlet list as sphere indices (smaller first).
    pub fn neighbor_pair_list(&self) -> &[[u32; 2]] {
        &self.neighbors.pair_spheres
    }

    /// Number of candidate pairs in the Verlet list.
    pub fn neighbor_pairs(&self) -> usize {
        self.neighbors.pairs.len()
    }

    /// Threads the step uses: the current rayon pool's size, or 1 for worlds below
    /// [`WorldConfig::parallel_min_spheres`].
    fn wanted_team_size(&self) -> usize {
        if self.spheres.pos.len() < self.config.parallel_min_spheres {
            1
        } else {
            rayon::current_num_threads().max(1)
        }
    }

    fn team(&mut self) -> Arc<Team> {
        let n = self.wanted_team_size();
        if let Some(t) = &self.team
            && t.size() == n
        {
            return Arc::clone(t);
        }
        let t = Arc::new(Team::new(n).unwrap_or_else(|_| Team::single()));
        self.team = Some(Arc::clone(&t));
        t
    }

    /// Advances the world by one time step.
    pub fn step(&mut self) {
        self.advance(false, false, |_| false);
    }

    /// `n` steps, leaving the world bit for bit as `n` calls of [`World::step`] would. Between two of
    /// them, the summation and second half kick of one step run inside the first pass of the next (the
    /// body phase, or the fused pass of lone spheres): one pass over the bodies and one team phase less
    /// per step. The state in between is never visible, since the call returns only after a step that
    /// finished its own.
    pub fn run_steps(&mut self, n: u64) {
        self.run_steps_until(n, &StopWhen::default());
    }

    /// [`World::run_steps`], stopping early after the first step that meets `stop`; returns the steps
    /// taken. What a caller would check after every step of its own loop.
    pub fn run_steps_until(&mut self, n: u64, stop: &StopWhen) -> u64 {
        let mut pending = false;
        for i in 0..n {
            let removed_before = self.removed_bodies;
            let (deferred, stopped) =
                self.advance(pending, i + 1 < n, |w| stop.met(w, removed_before));
            if stopped {
                return i + 1;
            }
            pending = deferred;
        }
        n
    }

    /// One step. `pending`: the last step left its summation and second half kick to this one. `defer`:
    /// this step may leave its own to the next, which it does unless `stop` (asked once this step's
    /// contacts are known) says the caller wants the finished state now. Returns (left to the next,
    /// stopped).
    fn advance(
        &mut self,
        pending: bool,
        defer: bool,
        stop: impl Fn(&World) -> bool,
    ) -> (bool, bool) {
        let team = self.team();
        // A model changed between steps may have gained or lost the rolling spring or vectors.
        self.keep_springs();
        self.keep_roll_load();
        // A pending kick reads the loads by the last step's slots, so the layout must still stand: a
        // step ends on its final layout, and run_steps lets nothing change it between two steps.
        debug_assert!(
            !(pending && self.dirty),
            "a pending kick across a layout change"
        );
        if self.dirty {
            let t = Instant::now();
            self.refresh_layout();
            self.times.neighbor += t.elapsed();
            if self.steps == 0 {
                self.compute_contacts(&team, None);
                self.accumulate_and_kick(&team, 0.0);
            }
        }
        let dt = self.config.dt_s;
        let t0 = Instant::now();
        // Walls first: their prescribed motion does not depend on the bodies, and the fused phase below
        // evaluates the wall contacts.
        for w in &mut self.walls {
            w.advance(dt);
        }
        let (mut gathered, mut moved) = (None, false);
        if self.lone_spheres_in_slot_order {
            let (contacts, m) = self.integrate_and_gather(&team, dt, pending);
            self.kicks_folded += pending as u64;
            self.times.walls += t0.elapsed();
            (gathered, moved) = (Some(contacts), m);
        } else {
            self.kick_drift_place(&team, dt, pending);
            self.kicks_folded += pending as u64;
            self.times.integrate += t0.elapsed();
        }
        self.apply_kill_plane();
        if self.dirty || moved || self.neighbors.walls_moved(&self.walls) {
            let t = Instant::now();
            self.refresh_layout();
            self.times.neighbor += t.elapsed();
            // The fused phase gathered on the old layout; compute_contacts gathers on the new one.
            gathered = None;
        }
        self.compute_contacts(&team, gathered);
        // compute_contacts ends on the final layout (it rebuilds when the gather asks), which is
        // what lets the next step take this one's kick.
        debug_assert!(!self.dirty);
        if self.timed(&team)
            && self
                .balance
                .end_step(&self.shares.block_weights, &self.shares.pair_blocks)
        {
            self.cut_shares();
        }
        let stopped = defer && stop(self);
        let deferred = defer && !stopped;
        if !deferred {
            let t3 = Instant::now();
            self.accumulate_and_kick(&team, dt);
            self.times.accumulate += t3.elapsed();
        }
        self.time_s += dt;
        self.steps += 1;
        (deferred, stopped)
    }

    /// What turns contact sums into body forces this step.
    fn forcing(&self) -> BodyForcing {
        BodyForcing {
            gravity_m_s2: self.config.gravity_m_s2,
            limiter: self.config.rolling_limiter,
            dt_s: self.config.dt_s,
        }
    }

    /// Whether this step's jobs time their shares for the balance (`balance.rs`).
    fn timed(&self, team: &Team) -> bool {
        team.size() > 1 && self.config.balance_shares
    }

    /// Overwrites the slot-record rows that no contact of the current model reads (ω̂ and the body
    /// centre, see [`SideRows::write`]) with NaN. For tests: between two calls of the stepping methods
    /// nothing reads them before the next gather stores what is needed (the fused pass reads ω̂ only
    /// within a call, after storing it), so a world must step to the same bits after this, whatever
    /// model it switches to next.
    #[doc(hidden)]
    pub fn poison_unwritten_slot_rows(&mut self) {
        let fields = self.config.model.side_fields();
        let nan = Row([f64::NAN; 4]);
        for rows in &mut self.kin {
            if !fields.omega_unit {
                rows.omega_unit = nan;
            }
            if !fields.body_centre {
                rows.body_com = nan;
            }
        }
    }
}
