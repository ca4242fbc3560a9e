//! The sphere–sphere contacts: one team job over fixed block shares, summed straight into the slot
//! loads in an order fixed by the geometry.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crossbeam_utils::CachePadded;

use super::{World, split_history, split_or_empty, split_ranges};
use crate::dem::contact::{HistoryRows, PairConstants};
use crate::dem::pair_kernel::{BlockLoads, LoadRows, PairBlock, pair_block};
use crate::dem::team::Team;

/// The rows of a block that two workers write (see `World::pair_phases`), and whether the even one of
/// its two writing blocks is done.
struct Boundary<'a> {
    rows: Mutex<LoadRows<'a>>,
    even_done: AtomicBool,
}

impl<'a> Boundary<'a> {
    fn new(rows: LoadRows<'a>) -> Self {
        Self {
            rows: Mutex::new(rows),
            even_done: AtomicBool::new(false),
        }
    }

    /// The rows; the waits of the pair job keep the two writers apart, so the lock is never contended.
    fn lock(&self) -> std::sync::MutexGuard<'_, LoadRows<'a>> {
        self.rows
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn done(&self) -> bool {
        self.even_done.load(Ordering::Acquire)
    }

    fn set_done(&self) {
        self.even_done.store(true, Ordering::Release);
    }
}

/// One worker's part of the pair job: its blocks `k0..k1` in the order it takes them, the rows only
/// its blocks write (those of blocks `k0 + 1..k1`, and of block 0 for the first share), and the shared
/// rows of its first block (`lower`, for every share but the first) and of the block after its last
/// (`upper`, for every share but the last).
struct PairShare<'a, 'b> {
    blocks: (usize, usize),
    tasks: Vec<PairTask<'a>>,
    own_rows: Vec<LoadRows<'a>>,
    lower: Option<&'b Boundary<'a>>,
    upper: Option<&'b Boundary<'a>>,
}

impl PairShare<'_, '_> {
    /// The block whose rows are `own_rows[0]`.
    fn first_own(&self) -> usize {
        let (k0, _) = self.blocks;
        if self.lower.is_some() { k0 + 1 } else { k0 }
    }
}

/// One block of the pair job, before its loads are handed to it.
struct PairTask<'a> {
    block: usize,
    first_pair: usize,
    pairs: &'a [[u32; 2]],
    constants: &'a [PairConstants],
    history: HistoryRows<'a>,
    load_base: usize,
}

impl World {
    /// Gathers (unless `gathered` already holds the wall contact count of a gather on the final layout),
    /// rebuilds and gathers again when a sphere moved past the skin, takes the new wall histories, and
    /// evaluates the sphere–sphere contacts.
    pub(super) fn compute_contacts(&mut self, team: &Team, gathered: Option<usize>) {
        let t0 = Instant::now();
        let mut t1 = t0;
        let wall_contacts = match gathered {
            Some(contacts) => contacts,
            None => {
                let (mut contacts, moved) = self.gather_and_walls(team);
                t1 = Instant::now();
                self.times.walls += t1 - t0;
                if moved {
                    self.refresh_layout();
                    let t = Instant::now();
                    self.times.neighbor += t - t1;
                    contacts = self.gather_and_walls(team).0;
                    t1 = Instant::now();
                    self.times.walls += t1 - t;
                }
                contacts
            }
        };
        std::mem::swap(
            &mut self.neighbors.wall_history,
            &mut self.wall_history_next,
        );
        self.last_wall_contacts = wall_contacts;

        let tally = self.pair_phases(team);
        self.last_pair_contacts = tally.contacts;
        self.worst_pair_overlap = tally.worst;
        self.peak_pair_overlap = self.peak_pair_overlap.max(tally.worst.0);
        self.times.pairs += t1.elapsed();
    }

    /// The sphere–sphere contacts of every block in one team job, summed straight into the slot loads.
    /// Worker w takes the blocks of its share (`Shares::pair_blocks`): its even blocks upwards, then its
    /// odd ones downwards. An odd block waits until its two even neighbours are done, so each slot's load
    /// takes its sums in the same order whoever runs which block (even blocks' first), the same bits, with
    /// no barrier between the even and the odd blocks. A block writes its own slots' loads and the next
    /// block's. Those of a share's own blocks are its part's, taken without locks; only the loads of
    /// each later share's first block, which the share before writes too, sit behind a lock, on one padded
    /// line per boundary with the flag its even writer sets (with the waits, the lock is never contended).
    /// An odd block so waits only at a boundary: its neighbours within its share are even blocks, which
    /// ran before it, and a team of one takes no lock and no wait.
    ///
    /// Why fixed shares and that order: on a VM whose two vCPUs sit in different core complexes, a cache
    /// line passed between them costs about 230 ns (a ping-pong test measured 400–510 ns per round trip
    /// there, 78–115 ns when they share one). Blocks claimed from both ends as they come met at a different
    /// slot in each wave and each step, and neither meeting point matched the gather's share, so about
    /// three layers of spheres changed cores every step. With one fixed boundary between two neighbouring
    /// workers, for the pairs and the gather, one layer does. Within a share, the even blocks upwards end next to the
    /// upper boundary and the odd ones downwards start there: the block an odd block at a boundary waits
    /// for is its neighbour's first even block, or the last one of a worker that has by then finished its
    /// even blocks.
    fn pair_phases(&mut self, team: &Team) -> PairTally {
        let timed = self.timed(team);
        let dt = self.config.dt_s;
        let model = self.config.model;
        let n_mat = self.table.len();
        let dense = &self.dense;
        let (kin, balls, one_kind) = (&self.kin, &self.balls, self.one_pair_kind);
        let nl = &mut self.neighbors;
        let sh = &self.shares;
        let mut rows: Vec<Option<LoadRows<'_>>> = split_ranges(&mut self.load, &sh.block_slots)
            .into_iter()
            .zip(split_or_empty(&mut self.roll_load, &sh.block_slots))
            .map(|(sums, roll)| Some(LoadRows { sums, roll }))
            .collect();
        // The rows of the first block of every share but the first are written by two workers (the share
        // before writes them from its last block): those, and the flag the even one of the two blocks
        // sets when it is done, sit on one padded cache line per boundary. Every other block's rows
        // belong to one worker's part, taken without a lock.
        let mut boundaries: Vec<(usize, CachePadded<Boundary<'_>>)> = Vec::new();
        for &(k0, k1) in &sh.pair_blocks {
            if k0 > 0
                && k0 < k1
                && let Some(r) = rows.get_mut(k0).and_then(Option::take)
            {
                boundaries.push((k0, CachePadded::new(Boundary::new(r))));
            }
        }
        let boundary = |k: usize| boundaries.iter().find(|b| b.0 == k).map(|b| &*b.1);
        let pairs = &nl.pairs;
        let constants = &self.pair_constants;
        let mut tasks: Vec<Option<PairTask<'_>>> = split_history(&mut nl.history, &sh.block_pairs)
            .into_iter()
            .zip(&sh.block_pairs)
            .zip(&sh.block_slots)
            .enumerate()
            .map(|(k, ((history, &(p0, p1)), &(l0, _)))| {
                Some(PairTask {
                    block: k,
                    first_pair: p0,
                    pairs: &pairs[p0..p1],
                    constants: &constants[p0..p1],
                    history,
                    load_base: l0,
                })
            })
            .collect();
        let parts: Vec<PairShare<'_, '_>> = sh
            .pair_blocks
            .iter()
            .map(|&(k0, k1)| {
                let evens = (k0..k1).filter(|k| k % 2 == 0);
                let odds = (k0..k1).rev().filter(|k| k % 2 == 1);
                let mut share = PairShare {
                    blocks: (k0, k1),
                    tasks: evens
                        .chain(odds)
                        .filter_map(|k| tasks.get_mut(k).and_then(Option::take))
                        .collect(),
                    own_rows: Vec::new(),
                    lower: (k0 < k1).then(|| boundary(k0)).flatten(),
                    upper: (k0 < k1).then(|| boundary(k1)).flatten(),
                };
                share.own_rows = (share.first_own()..k1)
                    .filter_map(|k| rows.get_mut(k).and_then(Option::take))
                    .collect();
                share
            })
            .collect();
        let tallies = team.map_parts(parts, |mut share| {
            let start = timed.then(Instant::now);
            let mut waited = Duration::ZERO;
            let mut tally = PairTally::default();
            let (k0, k1) = share.blocks;
            let first_own = share.first_own();
            for task in share.tasks {
                let k = task.block;
                // The shared rows this block writes: its own (first block of a later share) and the next
                // block's (last block of a share followed by another).
                let lower = share.lower.filter(|_| k == k0);
                let upper = share.upper.filter(|_| k + 1 == k1);
                let even = k % 2 == 0;
                // An odd block waits for its even neighbours; those of its own share ran before it.
                // Only at a share boundary, and the balance counts the wait as idle, not busy.
                if !even && (lower.is_some() || upper.is_some()) {
                    let t = timed.then(Instant::now);
                    let ready = team.wait_for(|| [lower, upper].iter().flatten().all(|b| b.done()));
                    waited += t.map_or(Duration::ZERO, |t| t.elapsed());
                    if !ready {
                        break;
                    }
                }
                let mut lower_rows = lower.map(Boundary::lock);
                let mut upper_rows = upper.map(Boundary::lock);
                let split = (k + 1).saturating_sub(first_own).min(share.own_rows.len());
                let (before, after) = share.own_rows.split_at_mut(split);
                let own = match lower_rows.as_deref_mut() {
                    Some(r) => Some(r),
                    None if k >= first_own => before.last_mut(),
                    None => None,
                };
                let next = upper_rows.as_deref_mut().or(after.first_mut());
                let Some(own) = own else {
                    break;
                };
                let block = PairBlock {
                    first_pair: task.first_pair,
                    pairs: task.pairs,
                    constants: task.constants,
                    history: task.history,
                    load_base: task.load_base,
                    load: BlockLoads {
                        own: own.reborrow(),
                        next: next.map_or_else(LoadRows::default, LoadRows::reborrow),
                    },
                };
                tally.add(pair_block(block, kin, balls, dense, n_mat, one_kind, &model, dt).into());
                drop((lower_rows, upper_rows));
                if even {
                    for b in [lower, upper].into_iter().flatten() {
                        b.set_done();
                    }
                }
            }
            (tally, start.map(|t| t.elapsed().saturating_sub(waited)))
        });
        for (w, (&(_, busy), &weight)) in tallies
            .iter()
            .zip(&self.shares.pair_share_weights)
            .enumerate()
        {
            if let Some(busy) = busy {
                self.balance.pairs.add(w, busy, weight);
            }
        }
        PairTally::total(tallies.into_iter().map(|(t, _)| t))
    }
}

/// Pair-phase results (of a block, a worker, a phase or a step): contacts, and the worst overlap
/// fraction with its pair (`usize::MAX` when no pair touches). Both combine in any order to the same
/// result, which lets the workers of a pair phase take blocks as they come.
#[derive(Clone, Copy, Debug)]
struct PairTally {
    contacts: usize,
    worst: (f64, usize),
}

impl Default for PairTally {
    fn default() -> Self {
        Self {
            contacts: 0,
            worst: (0.0, usize::MAX),
        }
    }
}

impl PairTally {
    /// Adds another tally.
    fn add(&mut self, other: PairTally) {
        self.contacts += other.contacts;
        self.worst = worse(self.worst, other.worst);
    }

    /// The workers' tallies combined (in any order: the same result).
    fn total(tallies: impl IntoIterator<Item = PairTally>) -> PairTally {
        tallies
            .into_iter()
            .fold(PairTally::default(), |mut sum, t| {
                sum.add(t);
                sum
            })
    }
}

/// A block's result as `pair_block` returns it: (contacts, worst overlap).
impl From<(usize, (f64, usize))> for PairTally {
    fn from((contacts, worst): (usize, (f64, usize))) -> Self {
        Self { contacts, worst }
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
