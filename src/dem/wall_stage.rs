//! The sphere–wall contacts of one slot, which start the slot's load: shared by the gather phase and the
//! fused phase of sphere-only worlds (`world.rs`).
//!
//! Histories are read from the last step's list and written to a second one, which the world swaps in
//! once the step's layout is final. Until 2026-12-15 they were updated in place, so a step whose gather
//! found a sphere past the skin and rebuilt the lists evaluated its wall contacts twice: the tangential
//! (and EPSD) springs of those contacts took two increments in one step.

use glam::DVec3;

use crate::dem::contact::lanes::Row;
use crate::dem::contact::{
    Coefficients, ContactHistory, ContactModel, ContactSide, HistoryColumns, HistoryLanes,
    HistoryRows, sphere_wall, sphere_wall_with_normal,
};
use crate::dem::neighbor::NeighborList;
use crate::dem::walls::{Wall, WallTouch};
use crate::dem::world::{SphereLoad, WorldConfig};

/// What the wall contacts of one step read; the same for every slot.
pub(crate) struct WallStage<'a> {
    walls: &'a [Wall],
    /// Candidate (slot, wall) pairs and their CSR row starts by slot (`NeighborList`).
    wall_pairs: &'a [[u32; 2]],
    wall_row_start: &'a [u32],
    /// The candidates' histories after the last step, aligned with `wall_pairs`.
    history: &'a HistoryColumns,
    /// Per material pair (row-major), the contact coefficients.
    dense: &'a [Coefficients],
    n_mat: usize,
    model: ContactModel,
    dt_s: f64,
}

impl<'a> WallStage<'a> {
    /// The stage of this step: `walls`, the candidates and histories of `nl`, the coefficients `dense`
    /// of `n_mat` materials, and the model and time step of `config`.
    pub(crate) fn new(
        walls: &'a [Wall],
        nl: &'a NeighborList,
        dense: &'a [Coefficients],
        n_mat: usize,
        config: &WorldConfig,
    ) -> Self {
        Self {
            walls,
            wall_pairs: &nl.wall_pairs,
            wall_row_start: &nl.wall_row_start,
            history: &nl.wall_history,
            dense,
            n_mat,
            model: config.model,
            dt_s: config.dt_s,
        }
    }

    /// The wall contacts of slot `a` (sphere state `side`, material index `material`): writes the slot's
    /// starting load to `load` and returns the number of walls touched. Candidate c's new history goes to row `c - next.1` of `next.0`.
    #[inline(always)]
    pub(crate) fn slot_load(
        &self,
        a: usize,
        side: &ContactSide,
        material: usize,
        next: (&mut HistoryRows<'_>, usize),
        load: &mut SphereLoad,
    ) -> usize {
        let candidates = self.wall_row_start[a] as usize..self.wall_row_start[a + 1] as usize;
        if candidates.is_empty() {
            *load = SphereLoad::default();
            return 0;
        }
        // A copy for the out-of-line call: with `side` itself passed, the fused pass built every slot's
        // side on the stack, wall candidates or not (13 stores per sphere; 2026-12-15, fifth session).
        let side = *side;
        self.candidates(candidates, &side, material, next, load)
    }

    /// The candidates' contacts, out of line so that the gather and the fused phase share one copy: with
    /// one copy inlined in each, the compiler left the rolling stage's branches out of line (called, not
    /// inlined), and gather and walls took about 8 ns per sphere-step more in the bench. (The branches'
    /// second call, which made that a judgement call, is gone too: `lanes::choose` for scalars.)
    #[inline(never)]
    fn candidates(
        &self,
        candidates: std::ops::Range<usize>,
        side: &ContactSide,
        material: usize,
        (next, next_base): (&mut HistoryRows<'_>, usize),
        load: &mut SphereLoad,
    ) -> usize {
        let (mut force, mut torque, mut roll) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        let mut roll_size = 0.0;
        let mut contacts = 0;
        for c in candidates {
            let wall = &self.walls[self.wall_pairs[c][1] as usize];
            let scratch = match wall.touch(side.pos, side.radius_m) {
                Some(WallTouch::Plane(normal, delta)) => Some(sphere_wall_with_normal(
                    side,
                    normal,
                    delta,
                    wall.velocity_m_s,
                )),
                Some(WallTouch::Point(p)) => sphere_wall(side, p, wall.velocity_m_s),
                None => None,
            };
            let out = c - next_base;
            let Some(mut scratch) = scratch else {
                next.set(out, ContactHistory::default());
                continue;
            };
            let p = &self.dense[material * self.n_mat + wall.material as usize];
            let mut lanes = HistoryLanes::from(self.history.get(c));
            let f = self.model.evaluate(p, &mut scratch, &mut lanes, self.dt_s);
            next.set(out, lanes.into());
            force += DVec3::from(f.force_i);
            torque += DVec3::from(f.torque_i);
            roll += DVec3::from(f.roll_i);
            roll_size += f.roll_size_i;
            contacts += 1;
        }
        *load = SphereLoad {
            force: Row::new(force, 0.0),
            torque: Row::new(torque, roll_size),
            roll: Row::new(roll, 0.0),
        };
        contacts
    }
}
