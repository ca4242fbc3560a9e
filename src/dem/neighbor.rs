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
//! History follows the spheres (sphere pair, or sphere and wall) when the slots change: each new pair
//! takes its two spheres' slots at the last build (kept up to date when the world renumbers its spheres)
//! and finds its old entry in the row of the lower one, a few entries long (`LastBuild`; no sort, no
//! hash lookups in the hot loop). A pair's history is seen from the sphere in its lower slot; when a
//! rebuild swaps which sphere that is, the carried history is turned round: both springs change sign
//! (`carry_history`).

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

    /// Calls `f` with the slot ranges that can hold a partner of slot `a` in a later slot, in increasing
    /// order. Slots are the grid's members in cell order (cells in raster order, fast axis first), so of
    /// the 27 cells around `a`'s cell the later slots are: the rest of its own cell and the next cell of
    /// its grid row, then the three cells of the next row, then the nine cells of the next layer. Each
    /// row's cells are contiguous, so that is at most five ranges, and the partners come out sorted.
    #[inline]
    fn for_each_later(&self, a: usize, mut f: impl FnMut(std::ops::Range<usize>)) {
        let c = self.cell_of_sphere[self.items[a] as usize] as i64;
        let [nx, ny, nz] = self.dims;
        let (cx, cy, cz) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let (x0, x1) = ((cx - 1).max(0), (cx + 1).min(nx - 1));
        // Slots of cells x0..=x1 of grid row (z, y).
        let row = |z: i64, y: i64| {
            let r = (z * ny + y) * nx;
            self.cell_start[(r + x0) as usize] as usize
                ..self.cell_start[(r + x1) as usize + 1] as usize
        };
        f(a + 1..row(cz, cy).end);
        if cy + 1 < ny {
            f(row(cz, cy + 1));
        }
        if cz + 1 < nz {
            for y in (cy - 1).max(0)..=(cy + 1).min(ny - 1) {
                f(row(cz + 1, y));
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

        // The candidates' centres, radii and bodies by slot, so that the search reads them in order.
        let slot_pos: Vec<DVec3> = sphere_of_slot
            .iter()
            .map(|&s| spheres.pos[s as usize])
            .collect();
        let slot_radius: Vec<f64> = sphere_of_slot
            .iter()
            .map(|&s| spheres.radius_m[s as usize])
            .collect();
        let slot_body: Vec<u32> = sphere_of_slot
            .iter()
            .map(|&s| spheres.body[s as usize])
            .collect();
        // Contiguous runs of rows, each row sorted by partner slot, concatenated in order: deterministic.
        let runs: Vec<Vec<[u32; 2]>> = (0..m)
            .into_par_iter()
            .with_min_len(512)
            .fold(Vec::new, |mut acc, a| {
                let (xi, ri, bi) = (slot_pos[a], slot_radius[a], slot_body[a]);
                grid.for_each_later(a, |later| {
                    for b in later {
                        if slot_body[b] == bi {
                            continue;
                        }
                        let reach = ri + slot_radius[b] + skin;
                        if (slot_pos[b] - xi).length_squared() < reach * reach {
                            acc.push([a as u32, b as u32]);
                        }
                    }
                });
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
        // Each pair's and wall candidate's place in the last build's lists, by its spheres' slots then.
        let last = LastBuild {
            slot_of_sphere: &self.slot_of_sphere,
            pairs: &self.pairs,
            row_start: &self.row_start,
            wall_pairs: &self.wall_pairs,
            wall_row_start: &self.wall_row_start,
        };
        let pair_from = last.pair_places(&pairs, &sphere_of_slot);
        let wall_from = last.wall_places(&wall_pairs, &sphere_of_slot);
        self.history = carry_columns(&self.history, &pair_from);
        self.wall_history = carry_columns(&self.wall_history, &wall_from);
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
    /// they refer to change (so the next build finds each sphere's slot at this one).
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

/// The last build's lists, by the slots of that build: where a contact's history was.
struct LastBuild<'a> {
    /// Each sphere's slot at the last build, by today's sphere index (kept so across renumbering;
    /// `u32::MAX`, or past the end, for a sphere that had none).
    slot_of_sphere: &'a [u32],
    pairs: &'a [[u32; 2]],
    row_start: &'a [u32],
    wall_pairs: &'a [[u32; 2]],
    wall_row_start: &'a [u32],
}

/// Where a contact's history was at the last build: its position in that build's list, and whether it
/// turns round (−h: the pair's lower slot now holds its other sphere; both springs change sign when i and
/// j swap). `None` for a contact that is new.
type Place = Option<(u32, bool)>;

impl LastBuild<'_> {
    fn slot(&self, sphere: u32) -> Option<u32> {
        let slot = self.slot_of_sphere.get(sphere as usize).copied()?;
        (slot != u32::MAX).then_some(slot)
    }

    /// Positions `row_start[a]..row_start[a + 1]` of `list`: the entries starting at slot `a`.
    fn row<'b>(list: &'b [[u32; 2]], row_start: &[u32], a: u32) -> (usize, &'b [[u32; 2]]) {
        let (lo, hi) = (row_start[a as usize], row_start[a as usize + 1]);
        (lo as usize, &list[lo as usize..hi as usize])
    }

    /// The places of new pairs (slots (a, b) of `sphere_of_slot`): the pair of the same two spheres, found
    /// in the row of the lower of their two old slots (rows are a few entries long).
    fn pair_places(&self, pairs: &[[u32; 2]], sphere_of_slot: &[u32]) -> Vec<Place> {
        pairs
            .iter()
            .map(|&[a, b]| {
                let (i, j) = (sphere_of_slot[a as usize], sphere_of_slot[b as usize]);
                let (oa, ob) = (self.slot(i)?, self.slot(j)?);
                let (lo, hi) = (oa.min(ob), oa.max(ob));
                let (start, row) = Self::row(self.pairs, self.row_start, lo);
                let k = row.iter().position(|p| p[1] == hi)?;
                Some(((start + k) as u32, oa > ob))
            })
            .collect()
    }

    /// The places of new wall candidates (slot, wall): the same sphere and wall in the sphere's old row.
    fn wall_places(&self, wall_pairs: &[[u32; 2]], sphere_of_slot: &[u32]) -> Vec<Place> {
        wall_pairs
            .iter()
            .map(|&[a, w]| {
                let oa = self.slot(sphere_of_slot[a as usize])?;
                let (start, row) = Self::row(self.wall_pairs, self.wall_row_start, oa);
                let k = row.iter().position(|p| p[1] == w)?;
                Some(((start + k) as u32, false))
            })
            .collect()
    }
}

/// [`carry_history`] for each column; the rolling spring's only where it has one.
fn carry_columns(old: &HistoryColumns, places: &[Place]) -> HistoryColumns {
    let roll = &old.roll_torque_nm;
    HistoryColumns {
        shear_m: carry_history(&old.shear_m, places),
        roll_torque_nm: if roll.is_empty() {
            Vec::new()
        } else {
            carry_history(roll, places)
        },
    }
}

/// The new list's history: each persisting contact's old history (turned round where its place says so),
/// new ones at zero.
fn carry_history<H: Copy + Default + std::ops::Neg<Output = H>>(
    old_history: &[H],
    places: &[Place],
) -> Vec<H> {
    places
        .iter()
        .map(|place| {
            match place.and_then(|(k, turned)| Some((*old_history.get(k as usize)?, turned))) {
                Some((h, false)) => h,
                Some((h, true)) => -h,
                None => H::default(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pair's spring between spheres of ids p < q, seen from p (antisymmetric: −g seen from q).
    fn spring_of(p: u32, q: u32) -> DVec3 {
        DVec3::new(p as f64, q as f64, 1.0)
    }

    /// The spring each pair and wall candidate of `nl` holds when history follows the spheres: the pair
    /// seen from its lower slot's sphere, by the spheres' ids.
    fn springs_by_identity(nl: &NeighborList, spheres: &Spheres) -> (Vec<DVec3>, Vec<DVec3>) {
        let id = |slot: u32| spheres.id[nl.sphere_of_slot[slot as usize] as usize];
        let pairs = (nl.pairs.iter())
            .map(|&[a, b]| {
                let (p, q) = (id(a), id(b));
                if p < q {
                    spring_of(p, q)
                } else {
                    -spring_of(q, p)
                }
            })
            .collect();
        let walls = (nl.wall_pairs.iter())
            .map(|&[a, w]| DVec3::new(id(a) as f64, w as f64, 2.0))
            .collect();
        (pairs, walls)
    }

    /// Across a rebuild that moves the spheres, after their arrays were renumbered, every pair and wall
    /// candidate that persists keeps its spring, turned round when the other sphere now holds the lower
    /// slot; new ones start at zero.
    #[test]
    fn history_follows_the_spheres_across_renumbering_and_rebuilds() {
        let mut spheres = random_spheres(800, 7);
        let n = spheres.pos.len();
        let include = vec![true; n];
        let floor = Wall::fixed(
            crate::dem::walls::WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            0,
        );
        let walls = [floor];
        let mut nl = NeighborList::new(0.002);
        nl.rebuild(&spheres, &include, &walls);
        let (old_pairs, old_walls) = springs_by_identity(&nl, &spheres);
        nl.history.shear_m = old_pairs.clone();
        nl.wall_history.shear_m = old_walls.clone();
        let old_ids: std::collections::HashSet<[u32; 2]> = (nl.pairs.iter())
            .map(|&[a, b]| {
                let id = |s: u32| spheres.id[nl.sphere_of_slot[s as usize] as usize];
                [id(a).min(id(b)), id(a).max(id(b))]
            })
            .collect();

        // Renumber the spheres (reversed), as a world does after a rebuild, then move them.
        let sphere_order: Vec<u32> = (0..n as u32).rev().collect();
        spheres.pos.reverse();
        spheres.radius_m.reverse();
        spheres.body.reverse();
        spheres.id.reverse();
        nl.renumber_spheres(&sphere_order);
        let mut rng = crate::rng::SeededRng::new(3);
        for x in &mut spheres.pos {
            *x += DVec3::new(rng.range(-0.003, 0.003), rng.range(-0.003, 0.003), 0.0);
        }
        nl.rebuild(&spheres, &include, &walls);

        let (expected_pairs, expected_walls) = springs_by_identity(&nl, &spheres);
        let id = |s: u32| spheres.id[nl.sphere_of_slot[s as usize] as usize];
        let (mut kept, mut turned, mut new) = (0, 0, 0);
        for (k, &[a, b]) in nl.pairs.iter().enumerate() {
            let (p, q) = (id(a), id(b));
            if old_ids.contains(&[p.min(q), p.max(q)]) {
                assert_eq!(nl.history.shear_m[k], expected_pairs[k], "pair {p}-{q}");
                kept += 1;
                turned += (p > q) as usize;
            } else {
                assert_eq!(nl.history.shear_m[k], DVec3::ZERO, "new pair {p}-{q}");
                new += 1;
            }
        }
        // The lower slot changes sphere for some pairs and not others, and some pairs are new.
        assert!(kept > 100 && turned > 10 && kept - turned > 10 && new > 10);
        let old_wall_ids: std::collections::HashSet<u32> =
            old_walls.iter().map(|h| h.x as u32).collect();
        let mut walls_kept = 0;
        for (k, &[a, _]) in nl.wall_pairs.iter().enumerate() {
            let expected = if old_wall_ids.contains(&id(a)) {
                walls_kept += 1;
                expected_walls[k]
            } else {
                DVec3::ZERO
            };
            assert_eq!(nl.wall_history.shear_m[k], expected);
        }
        assert!(walls_kept > 10, "{walls_kept} wall candidates kept");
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
