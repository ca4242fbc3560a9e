//! Neighbour search: a cell grid builds Verlet lists (sphere–sphere and sphere–wall) with a skin, in a
//! spatial order, and contact history follows each pair across rebuilds.
//!
//! At every build the included spheres get *slots*: their order along the cell grid, whose slowest axis is
//! the longest side of the packing (a tall column sorts by height, a wide heap sideways). The step works
//! in slot order, so neighbours in space are neighbours in memory. Pairs (a, b) are stored with slot
//! a < b, sorted, and the slots are cut into *blocks* such that every pair starting in block k ends in
//! block k or k + 1. The step then sums pair forces straight into per-slot accumulators, even blocks in
//! parallel, then odd blocks: no two workers ever write the same slot, and the order of every sum is fixed
//! by the geometry alone, not by the number of threads.
//!
//! History is keyed by sphere identity (sphere pair, or sphere and wall), so a merge walk over sorted keys
//! carries it over when the slots change (no hash lookups in the hot loop). A pair's history is seen from
//! the sphere in its lower slot; when a rebuild swaps which sphere that is, the carried history is turned
//! round: both springs change sign (`carry_history`).

use glam::DVec3;
use rayon::prelude::*;

use crate::dem::bodies::Spheres;
use crate::dem::contact::HistoryColumns;
use crate::dem::walls::Wall;

/// Smallest block, in slots (fixed, so the blocks never depend on the thread count).
const MIN_BLOCK_SLOTS: usize = 64;

/// Verlet lists in slot order, with their contact histories.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Sphere index of each slot.
    pub sphere_of_slot: Vec<u32>,
    /// Slot of each sphere (`u32::MAX` for excluded spheres).
    pub slot_of_sphere: Vec<u32>,
    /// Candidate pairs as slots (a, b), a < b, sorted; spheres of one body are never paired.
    pub pairs: Vec<[u32; 2]>,
    /// The same pairs as sphere indices (smaller first).
    pub pair_spheres: Vec<[u32; 2]>,
    /// History of each pair, aligned with `pairs`.
    pub history: HistoryColumns,
    /// `pairs[row_start[a]..row_start[a + 1]]` start at slot a.
    pub row_start: Vec<u32>,
    /// Block boundaries in slot space: block k is `blocks[k]..blocks[k + 1]`.
    pub blocks: Vec<u32>,
    /// Candidate sphere–wall contacts as (slot, wall), sorted.
    pub wall_pairs: Vec<[u32; 2]>,
    /// `wall_pairs[wall_row_start[a]..wall_row_start[a + 1]]` belong to slot a.
    pub wall_row_start: Vec<u32>,
    /// History of each wall candidate, aligned with `wall_pairs`.
    pub wall_history: HistoryColumns,
    /// Sphere centres at the last build, by slot, m.
    pub pos_at_build: Vec<DVec3>,
    /// Wall reference points at the last build, m.
    pub wall_pos_at_build: Vec<DVec3>,
    /// Skin distance added to the contact distance, m.
    pub skin_m: f64,
    /// Number of builds so far.
    pub builds: u64,
    pair_keys: Vec<Key>,
    /// Per pair: its lower slot holds the sphere with the larger id.
    pair_flipped: Vec<bool>,
    wall_keys: Vec<Key>,
}

/// A dense grid over the bounding box of the included spheres, with counting-sorted members.
struct CellGrid {
    /// Cell counts along (fast, middle, slow) axes.
    dims: [i64; 3],
    cell_start: Vec<u32>,
    items: Vec<u32>,
    cell_of_sphere: Vec<u32>,
}

impl CellGrid {
    /// Cells at least `min_cell_m` wide; widened when the box would need more than about 4 cells per sphere
    /// (a sphere flying far away must not blow up memory). The longest side of the box is the slowest axis.
    fn build(pos: &[DVec3], include: &[bool], min_cell_m: f64) -> Self {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut count = 0usize;
        for (x, &inc) in pos.iter().zip(include) {
            if inc {
                lo = lo.min(*x);
                hi = hi.max(*x);
                count += 1;
            }
        }
        if count == 0 {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let extent = (hi - lo).max(DVec3::splat(min_cell_m));
        let mut axes = [0usize, 1, 2];
        // Stable sort: ties keep x before y before z, so the order is a function of the box alone.
        axes.sort_by(|&a, &b| extent[a].total_cmp(&extent[b]));
        let budget = (4 * count).max(64) as f64;
        let mut cell = min_cell_m;
        let cells_for = |c: f64| ((extent / c).floor() + DVec3::ONE).element_product();
        if cells_for(cell) > budget {
            cell *= (cells_for(cell) / budget).cbrt();
            while cells_for(cell) > budget {
                cell *= 1.1;
            }
        }
        let inv_cell = 1.0 / cell;
        let d = (extent * inv_cell).floor() + DVec3::ONE;
        let dims = [d[axes[0]] as i64, d[axes[1]] as i64, d[axes[2]] as i64];
        let n_cells = (dims[0] * dims[1] * dims[2]) as usize;
        let cell_of_sphere: Vec<u32> = pos
            .iter()
            .zip(include)
            .map(|(x, &inc)| {
                if !inc {
                    return u32::MAX;
                }
                let c = ((*x - lo) * inv_cell).floor();
                let k = |g: usize| (c[axes[g]] as i64).clamp(0, dims[g] - 1);
                ((k(2) * dims[1] + k(1)) * dims[0] + k(0)) as u32
            })
            .collect();
        let mut cell_start = vec![0u32; n_cells + 1];
        for &c in &cell_of_sphere {
            if c != u32::MAX {
                cell_start[c as usize + 1] += 1;
            }
        }
        for k in 0..n_cells {
            cell_start[k + 1] += cell_start[k];
        }
        let mut fill = cell_start.clone();
        let mut items = vec![0u32; cell_start[n_cells] as usize];
        for (s, &c) in cell_of_sphere.iter().enumerate() {
            if c != u32::MAX {
                items[fill[c as usize] as usize] = s as u32;
                fill[c as usize] += 1;
            }
        }
        Self {
            dims,
            cell_start,
            items,
            cell_of_sphere,
        }
    }

    /// Calls `f` with every member of the 27 cells around sphere `s`'s cell.
    #[inline]
    fn for_each_near(&self, s: usize, mut f: impl FnMut(u32)) {
        let c = self.cell_of_sphere[s] as i64;
        let (nx, ny) = (self.dims[0], self.dims[1]);
        let (cx, cy, cz) = (c % nx, (c / nx) % ny, c / (nx * ny));
        for z in (cz - 1).max(0)..=(cz + 1).min(self.dims[2] - 1) {
            for y in (cy - 1).max(0)..=(cy + 1).min(ny - 1) {
                let row = (z * ny + y) * nx;
                let x0 = (cx - 1).max(0);
                let x1 = (cx + 1).min(nx - 1);
                // Cells x0..=x1 of one grid row are contiguous in `items`.
                let a = self.cell_start[(row + x0) as usize] as usize;
                let b = self.cell_start[(row + x1) as usize + 1] as usize;
                for &j in &self.items[a..b] {
                    f(j);
                }
            }
        }
    }
}

impl NeighborList {
    /// An empty list with the given skin.
    pub fn new(skin_m: f64) -> Self {
        Self {
            skin_m,
            ..Default::default()
        }
    }

    /// Number of slots (included spheres).
    pub fn slots(&self) -> usize {
        self.sphere_of_slot.len()
    }

    /// Squared displacement beyond which a sphere forces a rebuild: (skin/2)², m².
    pub fn rebuild_limit_sq(&self) -> f64 {
        0.25 * self.skin_m * self.skin_m
    }

    /// True when a wall moved more than half the skin since the last build.
    pub fn walls_moved(&self, walls: &[Wall]) -> bool {
        walls.len() != self.wall_pos_at_build.len()
            || walls
                .iter()
                .zip(&self.wall_pos_at_build)
                .any(|(w, p)| (w.reference_point() - *p).length_squared() > self.rebuild_limit_sq())
    }

    /// Rebuilds the lists for the spheres with `include[s]`, carrying the history of contacts that persist.
    pub fn rebuild(&mut self, spheres: &Spheres, include: &[bool], walls: &[Wall]) {
        let n = spheres.pos.len();
        let r_max = spheres
            .radius_m
            .iter()
            .zip(include)
            .filter(|(_, inc)| **inc)
            .map(|(r, _)| *r)
            .fold(0.0, f64::max);
        let skin = self.skin_m;
        let grid = CellGrid::build(&spheres.pos, include, (2.0 * r_max + skin).max(1e-12));
        let sphere_of_slot = grid.items.clone();
        let mut slot_of_sphere = vec![u32::MAX; n];
        for (a, &s) in sphere_of_slot.iter().enumerate() {
            slot_of_sphere[s as usize] = a as u32;
        }
        let m = sphere_of_slot.len();

        // Contiguous runs of rows, each row sorted by partner slot, concatenated in order: deterministic.
        let runs: Vec<Vec<[u32; 2]>> = (0..m)
            .into_par_iter()
            .with_min_len(512)
            .fold(Vec::new, |mut acc, a| {
                let start = acc.len();
                let i = sphere_of_slot[a] as usize;
                let xi = spheres.pos[i];
                let ri = spheres.radius_m[i];
                let bi = spheres.body[i];
                grid.for_each_near(i, |j| {
                    let ju = j as usize;
                    let b = slot_of_sphere[ju];
                    if (b as usize) <= a || spheres.body[ju] == bi {
                        return;
                    }
                    let reach = ri + spheres.radius_m[ju] + skin;
                    if (spheres.pos[ju] - xi).length_squared() < reach * reach {
                        acc.push([a as u32, b]);
                    }
                });
                acc[start..].sort_unstable();
                acc
            })
            .collect();
        let mut pairs = Vec::with_capacity(runs.iter().map(Vec::len).sum());
        for r in runs {
            pairs.extend_from_slice(&r);
        }
        let row_start = row_starts(&pairs, m);
        let blocks = cut_blocks(&pairs, &row_start, m);

        let mut wall_pairs = Vec::new();
        for (a, &s) in sphere_of_slot.iter().enumerate() {
            let (x, r) = (spheres.pos[s as usize], spheres.radius_m[s as usize]);
            for (w, wall) in walls.iter().enumerate() {
                if wall.within_reach(x, r + skin) {
                    wall_pairs.push([a as u32, w as u32]);
                }
            }
        }
        let wall_row_start = row_starts(&wall_pairs, m);

        let pair_spheres: Vec<[u32; 2]> = pairs
            .iter()
            .map(|p| {
                let (i, j) = (sphere_of_slot[p[0] as usize], sphere_of_slot[p[1] as usize]);
                [i.min(j), i.max(j)]
            })
            .collect();
        // Keys by stable sphere id: indices change when the world renumbers its bodies.
        let id = |s: u32| spheres.id[s as usize];
        let pair_keys = sorted_keys(pair_spheres.iter().map(|&[i, j]| {
            let (a, b) = (id(i), id(j));
            [a.min(b), a.max(b)]
        }));
        let pair_flipped: Vec<bool> = pairs
            .iter()
            .map(|p| id(sphere_of_slot[p[0] as usize]) > id(sphere_of_slot[p[1] as usize]))
            .collect();
        let wall_keys = sorted_keys(
            wall_pairs
                .iter()
                .map(|p| [id(sphere_of_slot[p[0] as usize]), p[1]]),
        );
        self.history = carry_columns(
            (&self.pair_keys, &self.pair_flipped, &self.history),
            (&pair_keys, &pair_flipped),
        );
        self.wall_history = carry_columns(
            (&self.wall_keys, &[], &self.wall_history),
            (&wall_keys, &[]),
        );
        self.pair_keys = pair_keys;
        self.pair_flipped = pair_flipped;
        self.wall_keys = wall_keys;
        self.pos_at_build = sphere_of_slot
            .iter()
            .map(|&s| spheres.pos[s as usize])
            .collect();
        self.wall_pos_at_build = walls.iter().map(Wall::reference_point).collect();
        self.sphere_of_slot = sphere_of_slot;
        self.slot_of_sphere = slot_of_sphere;
        self.pairs = pairs;
        self.pair_spheres = pair_spheres;
        self.row_start = row_start;
        self.blocks = blocks;
        self.wall_pairs = wall_pairs;
        self.wall_row_start = wall_row_start;
        self.builds += 1;
    }

    /// Follows a renumbering of the spheres (`sphere_order`: old index per new position, as
    /// `renumber::apply` returns it): the slots, pairs and histories stay, only the sphere indices
    /// they refer to change (keys are by sphere id and need nothing).
    pub fn renumber_spheres(&mut self, sphere_order: &[u32]) {
        let mut new_of_old = vec![u32::MAX; sphere_order.len()];
        for (new, &old) in sphere_order.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        for s in &mut self.sphere_of_slot {
            *s = new_of_old[*s as usize];
        }
        self.slot_of_sphere = sphere_order
            .iter()
            .map(|&old| self.slot_of_sphere[old as usize])
            .collect();
        for p in &mut self.pair_spheres {
            let (i, j) = (new_of_old[p[0] as usize], new_of_old[p[1] as usize]);
            *p = [i.min(j), i.max(j)];
        }
    }
}

/// CSR row starts of pairs sorted by their first entry, over `m` rows.
fn row_starts(pairs: &[[u32; 2]], m: usize) -> Vec<u32> {
    let mut start = vec![0u32; m + 1];
    for p in pairs {
        start[p[0] as usize + 1] += 1;
    }
    for k in 0..m {
        start[k + 1] += start[k];
    }
    start
}

/// Greedy blocks: each at least [`MIN_BLOCK_SLOTS`] long, and block k + 1 reaching past every partner of
/// the pairs that start in block k.
fn cut_blocks(pairs: &[[u32; 2]], row_start: &[u32], m: usize) -> Vec<u32> {
    let mut bounds = vec![0u32];
    if m == 0 {
        return bounds;
    }
    let reach_of = |lo: usize, hi: usize| -> usize {
        let (a, b) = (row_start[lo] as usize, row_start[hi] as usize);
        pairs[a..b]
            .iter()
            .map(|p| p[1] as usize + 1)
            .max()
            .unwrap_or(0)
    };
    let mut end = MIN_BLOCK_SLOTS.min(m);
    bounds.push(end as u32);
    let mut start = 0;
    while end < m {
        let need = reach_of(start, end);
        let next = (end + MIN_BLOCK_SLOTS).max(need).min(m);
        bounds.push(next as u32);
        start = end;
        end = next;
    }
    bounds
}

/// A history key (sphere ids, or sphere id and wall) with its position in the list.
type Key = ([u32; 2], u32);

/// Keys with their positions, sorted by key.
fn sorted_keys(keys: impl Iterator<Item = [u32; 2]>) -> Vec<Key> {
    let mut v: Vec<Key> = keys.enumerate().map(|(k, key)| (key, k as u32)).collect();
    v.sort_unstable();
    v
}

/// [`carry_history`] for each column; the rolling spring's only where it has one.
fn carry_columns(
    (old_keys, old_flipped, old): (&[Key], &[bool], &HistoryColumns),
    new: (&[Key], &[bool]),
) -> HistoryColumns {
    let roll = &old.roll_torque_nm;
    HistoryColumns {
        shear_m: carry_history((old_keys, old_flipped, &old.shear_m), new),
        roll_torque_nm: if roll.is_empty() {
            Vec::new()
        } else {
            carry_history((old_keys, old_flipped, roll), new)
        },
    }
}

/// Merge walk over two sorted key lists: persisting keys keep their history (turned round, −h, when the
/// orientation flag differs: both springs change sign when i and j swap; an empty flag list means never
/// flipped), new ones start at zero. Returns the history aligned with the new list's positions.
fn carry_history<H: Copy + Default + std::ops::Neg<Output = H>>(
    (old_keys, old_flipped, old_history): (&[Key], &[bool], &[H]),
    (new_keys, new_flipped): (&[Key], &[bool]),
) -> Vec<H> {
    let flipped = |flags: &[bool], pos: u32| flags.get(pos as usize).copied().unwrap_or(false);
    let mut out = vec![H::default(); new_keys.len()];
    let mut k = 0;
    for &(key, pos) in new_keys {
        while k < old_keys.len() && old_keys[k].0 < key {
            k += 1;
        }
        if k < old_keys.len()
            && old_keys[k].0 == key
            && let Some(h) = old_history.get(old_keys[k].1 as usize)
        {
            out[pos as usize] = if flipped(old_flipped, old_keys[k].1) == flipped(new_flipped, pos)
            {
                *h
            } else {
                -*h
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_survives_a_rebuild_by_pair_identity() {
        let h = DVec3::splat;
        let old = sorted_keys([[0, 3], [0, 1], [2, 5]].into_iter());
        let new = sorted_keys([[2, 5], [0, 2], [1, 4], [0, 3]].into_iter());
        let carried = carry_history((&old, &[], &[h(2.0), h(1.0), h(3.0)]), (&new, &[]));
        assert_eq!(carried, vec![h(3.0), DVec3::ZERO, DVec3::ZERO, h(2.0)]);
        // Pair [2, 5] had sphere 5 in its lower slot and now has sphere 2 there: its spring turns round.
        let turned = carry_history(
            (&old, &[false, false, true], &[h(2.0), h(1.0), h(3.0)]),
            (&new, &[false, false, false, false]),
        );
        assert_eq!(turned[0], h(-3.0));
        assert_eq!(turned[3], h(2.0));
    }

    fn random_spheres(n: u32, seed: u64) -> Spheres {
        let mut rng = crate::rng::SeededRng::new(seed);
        let mut spheres = Spheres::default();
        for k in 0..n {
            let far = if k % 97 == 0 { 50.0 } else { 0.0 };
            spheres.pos.push(DVec3::new(
                rng.range(0.0, 0.2) + far,
                rng.range(0.0, 0.2),
                rng.range(0.0, 0.4),
            ));
            spheres.radius_m.push(rng.range(0.004, 0.01));
            spheres.body.push(k / 2);
            spheres.id.push(k);
        }
        spheres
    }

    /// The grid finds exactly the pairs a brute-force search finds, including far-flung spheres, and every
    /// pair respects the block rule.
    #[test]
    fn grid_matches_brute_force_and_blocks_hold() {
        let spheres = random_spheres(800, 7);
        let n = spheres.pos.len();
        let include = vec![true; n];
        let mut nl = NeighborList::new(0.002);
        nl.rebuild(&spheres, &include, &[]);
        let mut brute = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let reach = spheres.radius_m[i] + spheres.radius_m[j] + 0.002;
                if spheres.body[i] != spheres.body[j]
                    && (spheres.pos[i] - spheres.pos[j]).length_squared() < reach * reach
                {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert!(!brute.is_empty());
        let mut found = nl.pair_spheres.clone();
        found.sort_unstable();
        assert_eq!(found, brute);
        assert!(nl.blocks.len() > 3, "blocks {:?}", nl.blocks);
        let block_of = |a: u32| nl.blocks.partition_point(|&b| b <= a) - 1;
        for p in &nl.pairs {
            assert!(p[0] < p[1]);
            let (ka, kb) = (block_of(p[0]), block_of(p[1]));
            assert!(
                kb == ka || kb == ka + 1,
                "pair {p:?} spans blocks {ka}..{kb}"
            );
        }
    }
}
