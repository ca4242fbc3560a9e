//! Work shares that follow each worker's measured speed.
//!
//! The team's shares are fixed within a step, but nothing computed depends on them: a pair block's sums
//! go in block order whichever worker runs it, and a slot's state and wall contacts are its own (the
//! determinism tests run 1, 2 and 3 threads, and shares moved by hand, against each other). So the
//! boundaries between the workers' shares may follow the clock. On the shared VMs Repose runs on, one
//! vCPU is often slower than the other for seconds at a time (its core is busy with another guest), and
//! the fused pass of a bed gives the worker with the floor more wall contacts: with fixed shares the
//! faster worker then idles at the end of every job (a probe on the default bench, two threads, measured
//! the two workers' fused passes at 65 and 52 µs per step, and their pair jobs at 145 and 137).
//!
//! Every [`WINDOW_STEPS`] steps, each boundary between two neighbouring workers moves towards equal busy
//! times: the slot boundary (gather and walls, or the fused pass) by the slots that would even the two
//! workers' times at their measured cost per slot, halved against noise; the pair boundary by one
//! neighbour-list block when that lowers the longer of the two predicted times by more than
//! [`BLOCK_MOVE_GAIN`]. Neither moves while the two times are within [`SLOT_DEAD_BAND`] of each other,
//! so a balanced team keeps its shares and each core its data.

use std::time::Duration;

/// Steps between two looks at the workers' busy times (about 15–30 ms of the bench bed on two threads).
pub(crate) const WINDOW_STEPS: u64 = 128;

/// Relative difference of two neighbours' busy times below which their slot boundary stays.
const SLOT_DEAD_BAND: f64 = 0.03;

/// Weight of a window's measured cost per unit of work in its running average: single windows on a
/// shared host swing by a third (a probe's 128-step windows of one bench run: 43–87 µs for the same
/// share), and the boundaries should follow only what lasts several windows.
const COST_SMOOTHING: f64 = 0.25;

/// Relative gain in the longer of two neighbours' predicted times that a block move must bring.
const BLOCK_MOVE_GAIN: f64 = 0.01;

/// The most a boundary may move, as a fraction of the average share: a guard against a runaway should
/// a worker's busy time ever stop following its work (a wait counted as work once moved every block
/// but one away from a worker).
pub(crate) const MAX_SHIFT_OF_SHARE: f64 = 0.25;

/// Busy time and work done per worker in one kind of job since the last look, and the jobs counted.
#[derive(Clone, Debug, Default)]
pub(crate) struct BusyTally {
    busy_ns: Vec<f64>,
    work: Vec<f64>,
    jobs: Vec<f64>,
}

impl BusyTally {
    /// Adds one job's share: worker `w` was busy `busy` on `work` units (slots, or block weight).
    pub(crate) fn add(&mut self, w: usize, busy: Duration, work: u64) {
        if self.busy_ns.len() <= w {
            self.busy_ns.resize(w + 1, 0.0);
            self.work.resize(w + 1, 0.0);
            self.jobs.resize(w + 1, 0.0);
        }
        self.busy_ns[w] += busy.as_nanos() as f64;
        self.work[w] += work as f64;
        self.jobs[w] += 1.0;
    }

    fn clear(&mut self) {
        self.busy_ns.clear();
        self.work.clear();
        self.jobs.clear();
    }

    /// Worker `w`'s busy time (ns) and work per job, when it did some work.
    fn of(&self, w: usize) -> Option<(f64, f64)> {
        let (t, n, jobs) = (
            *self.busy_ns.get(w)?,
            *self.work.get(w)?,
            *self.jobs.get(w)?,
        );
        (t > 0.0 && n > 0.0).then_some((t / jobs, n / jobs))
    }
}

/// The team's balance: how far each boundary between two workers' shares has moved from where the work
/// weights put it, and the busy times since the last look.
#[derive(Clone, Debug, Default)]
pub(crate) struct Balance {
    /// Per boundary (between worker b and b + 1): slots moved from worker b to b + 1 (negative: the
    /// other way), in the gather's shares.
    pub(crate) slot_shift: Vec<isize>,
    /// Per boundary: neighbour-list blocks moved from worker b to b + 1, in the pair job's shares.
    pub(crate) block_shift: Vec<isize>,
    /// The gather's (or fused pass's) busy times.
    pub(crate) slots: BusyTally,
    /// The pair job's busy times.
    pub(crate) pairs: BusyTally,
    /// Per worker, the running average of its gather's cost per slot (ns; 0 before the first window).
    slot_cost: Vec<f64>,
    /// Per worker, the running average of its pair job's cost per unit of block weight (ns).
    pair_cost: Vec<f64>,
    steps: u64,
    /// Team size the shifts are for.
    size: usize,
}

impl Balance {
    /// Starts over for a team of `size` (nothing moved) unless it is for that size already.
    pub(crate) fn keep_size(&mut self, size: usize) {
        if self.size != size {
            let boundaries = size.saturating_sub(1);
            *self = Self {
                slot_shift: vec![0; boundaries],
                block_shift: vec![0; boundaries],
                slot_cost: vec![0.0; size],
                pair_cost: vec![0.0; size],
                size,
                ..Self::default()
            };
        }
    }

    /// Counts a step; at the end of a window moves the boundaries (`block_weights`: the weight of each
    /// block; `pair_blocks`: each worker's block range now). True when a boundary moved.
    pub(crate) fn end_step(
        &mut self,
        block_weights: &[u64],
        pair_blocks: &[(usize, usize)],
    ) -> bool {
        if self.size < 2 {
            return false;
        }
        self.steps += 1;
        if !self.steps.is_multiple_of(WINDOW_STEPS) {
            return false;
        }
        let slots = smooth(&mut self.slot_cost, &self.slots);
        let pairs = smooth(&mut self.pair_cost, &self.pairs);
        let mut moved = false;
        for b in 0..self.size - 1 {
            if let (Some(&Some(lo)), Some(&Some(hi))) = (slots.get(b), slots.get(b + 1))
                && let Some(d) = slot_move(lo, hi)
            {
                self.slot_shift[b] += d;
                moved = true;
            }
            if let (Some(&Some(lo)), Some(&Some(hi)), Some(&(k0, k1)), Some(&(h0, h1))) = (
                pairs.get(b),
                pairs.get(b + 1),
                pair_blocks.get(b),
                pair_blocks.get(b + 1),
            ) {
                let edge = |k: usize| block_weights.get(k).map(|&w| w as f64);
                // The block each side would give up: its last, or the other's first.
                let give_down = (k1 > k0 + 1).then(|| edge(k1 - 1)).flatten();
                let give_up = (h1 > h0 + 1).then(|| edge(h0)).flatten();
                if let Some(d) = block_move(lo, hi, give_down, give_up) {
                    self.block_shift[b] += d;
                    moved = true;
                }
            }
        }
        self.slots.clear();
        self.pairs.clear();
        moved
    }
}

/// Per worker of `tally`, its busy time per job predicted from the running average of its cost per
/// unit of work (updated here with the window's) and its work per job in the window.
fn smooth(cost: &mut [f64], tally: &BusyTally) -> Vec<Option<(f64, f64)>> {
    cost.iter_mut()
        .enumerate()
        .map(|(w, c)| {
            let (t, n) = tally.of(w)?;
            let now = t / n;
            *c = if *c > 0.0 {
                *c + COST_SMOOTHING * (now - *c)
            } else {
                now
            };
            Some((*c * n, n))
        })
        .collect()
}

/// Slots to move from the lower worker to the upper one (negative: the other way) so that their busy
/// times (`(ns, slots)` per job each) would match at their measured costs per slot, halved against noise; none
/// within the dead band.
fn slot_move((t_lo, n_lo): (f64, f64), (t_hi, n_hi): (f64, f64)) -> Option<isize> {
    let gap = t_lo - t_hi;
    if gap.abs() <= SLOT_DEAD_BAND * 0.5 * (t_lo + t_hi) {
        return None;
    }
    // (n_lo − d) c_lo = (n_hi + d) c_hi, with c the cost per slot.
    let d = gap / (t_lo / n_lo + t_hi / n_hi);
    let half = (0.5 * d).round() as isize;
    (half != 0).then_some(half)
}

/// One block moved from the lower worker to the upper (+1) or back (−1) when that lowers the longer of
/// their predicted times (`(ns, weight)` per job each, the cost per weight unit as measured) by more than
/// [`BLOCK_MOVE_GAIN`]. `give_down`, `give_up`: the weight of the block the lower worker would give
/// (its last) and of the one the upper would give (its first), if it keeps one.
fn block_move(
    (t_lo, w_lo): (f64, f64),
    (t_hi, w_hi): (f64, f64),
    give_down: Option<f64>,
    give_up: Option<f64>,
) -> Option<isize> {
    let (c_lo, c_hi) = (t_lo / w_lo, t_hi / w_hi);
    let now = t_lo.max(t_hi);
    let better = |t: f64| t < now * (1.0 - BLOCK_MOVE_GAIN);
    if t_lo > t_hi {
        let w = give_down?;
        better((t_lo - w * c_lo).max(t_hi + w * c_hi)).then_some(1)
    } else {
        let w = give_up?;
        better((t_hi - w * c_hi).max(t_lo + w * c_lo)).then_some(-1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slot_boundary_moves_half_way_to_equal_times() {
        // 1000 slots each; the lower worker 30 % slower per slot: equal at d = 0.3/2.3 × 1000 ≈ 130.
        assert_eq!(slot_move((1300.0, 1000.0), (1000.0, 1000.0)), Some(65));
        assert_eq!(slot_move((1000.0, 1000.0), (1300.0, 1000.0)), Some(-65));
        // Within 2 %: stays.
        assert_eq!(slot_move((1010.0, 1000.0), (1000.0, 1000.0)), None);
    }

    #[test]
    fn a_block_moves_only_when_the_longer_time_drops() {
        // Lower worker 145 against 137 (weights 100 each): a block of weight 3 brings 140.65 / 141.11,
        // more than 1 % below 145; one of weight 5 brings 137.75 / 143.85, less.
        assert_eq!(
            block_move((145.0, 100.0), (137.0, 100.0), Some(3.0), Some(3.0)),
            Some(1)
        );
        assert_eq!(
            block_move((145.0, 100.0), (137.0, 100.0), Some(5.0), Some(5.0)),
            None
        );
        // A block of weight 20 would make the upper worker the longer: 116 / 164.4.
        assert_eq!(
            block_move((145.0, 100.0), (137.0, 100.0), Some(20.0), Some(20.0)),
            None
        );
        // The upper one slower: its first block goes down.
        assert_eq!(
            block_move((137.0, 100.0), (145.0, 100.0), Some(3.0), Some(3.0)),
            Some(-1)
        );
        // A worker with one block keeps it.
        assert_eq!(block_move((145.0, 100.0), (137.0, 100.0), None, None), None);
    }

    #[test]
    fn the_boundaries_move_once_a_window() {
        let mut b = Balance::default();
        b.keep_size(2);
        let weights = vec![10u64; 8];
        let blocks = [(0, 4), (4, 8)];
        for step in 1..=WINDOW_STEPS {
            b.slots.add(0, Duration::from_nanos(1300), 1000);
            b.slots.add(1, Duration::from_nanos(1000), 1000);
            b.pairs.add(0, Duration::from_nanos(1450), 40);
            b.pairs.add(1, Duration::from_nanos(1370), 40);
            let moved = b.end_step(&weights, &blocks);
            assert_eq!(moved, step == WINDOW_STEPS);
        }
        assert_eq!(b.slot_shift, vec![65]);
        // 1450 − 10 × 36.25 = 1087.5 against 1370 + 342.5 = 1712.5: worse, no move.
        assert_eq!(b.block_shift, vec![0]);
        b.keep_size(2);
        assert_eq!(b.slot_shift, vec![65], "the same size keeps the shifts");
        b.keep_size(3);
        assert_eq!(b.slot_shift, vec![0, 0]);
    }
}
