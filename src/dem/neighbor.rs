//! Neighbour search: a cell grid builds Verlet lists with a skin; contact history follows the pairs.
//!
//! Pairs are stored sorted by (i, j) with i < j, so rows are contiguous, a rebuild can carry every
//! history over with one merge walk (no hash lookups in the hot loop), and the transposed index lets
//! each sphere sum its contributions in a fixed order (determinism with any thread count).

use glam::DVec3;
use rayon::prelude::*;

use crate::dem::bodies::Spheres;
use crate::dem::contact::ContactHistory;

/// Verlet list of candidate sphere pairs and their contact histories.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Candidate pairs (i, j), i < j, sorted; spheres of one body are never paired.
    pub pairs: Vec<[u32; 2]>,
    /// History of each pair, aligned with `pairs`.
    pub history: Vec<ContactHistory>,
    /// `pairs[row_start[i]..row_start[i + 1]]` are the pairs whose first sphere is i.
    pub row_start: Vec<u32>,
    /// `col_pairs[col_start[j]..col_start[j + 1]]` are the indices of the pairs whose second sphere is j, ascending.
    pub col_start: Vec<u32>,
    /// See `col_start`.
    pub col_pairs: Vec<u32>,
    /// Sphere centres at the last build, m.
    pub pos_at_build: Vec<DVec3>,
    /// Skin distance added to the contact distance, m.
    pub skin_m: f64,
    /// Number of builds so far.
    pub builds: u64,
}

/// A dense grid over the bounding box of the included spheres, with counting-sorted members.
struct CellGrid {
    dims: [i64; 3],
    cell_start: Vec<u32>,
    items: Vec<u32>,
    cell_of_sphere: Vec<u32>,
}

impl CellGrid {
    /// Cells at least `min_cell_m` wide; widened when the box would need more than about 4 cells per sphere
    /// (a sphere flying far away must not blow up memory).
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
        let dims = [d.x as i64, d.y as i64, d.z as i64];
        let n_cells = (dims[0] * dims[1] * dims[2]) as usize;
        let cell_of_sphere: Vec<u32> = pos
            .iter()
            .zip(include)
            .map(|(x, &inc)| {
                if !inc {
                    return u32::MAX;
                }
                let c = ((*x - lo) * inv_cell).floor();
                let cx = (c.x as i64).clamp(0, dims[0] - 1);
                let cy = (c.y as i64).clamp(0, dims[1] - 1);
                let cz = (c.z as i64).clamp(0, dims[2] - 1);
                ((cz * dims[1] + cy) * dims[0] + cx) as u32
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

    /// True when some included sphere moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, spheres: &Spheres, include: &[bool]) -> bool {
        if self.pos_at_build.len() != spheres.pos.len() {
            return true;
        }
        let limit_sq = 0.25 * self.skin_m * self.skin_m;
        spheres
            .pos
            .par_iter()
            .zip(&self.pos_at_build)
            .zip(include)
            .with_min_len(1024)
            .any(|((x, x0), &inc)| inc && (*x - *x0).length_squared() > limit_sq)
    }

    /// Rebuilds the list for the spheres with `include[s]`, carrying the history of pairs that persist.
    pub fn rebuild(&mut self, spheres: &Spheres, include: &[bool]) {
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
        // Contiguous blocks of rows, each sorted by j, concatenated in block order: deterministic.
        let blocks: Vec<Vec<[u32; 2]>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .fold(Vec::new, |mut acc, i| {
                if !include[i] {
                    return acc;
                }
                let start = acc.len();
                let xi = spheres.pos[i];
                let ri = spheres.radius_m[i];
                let bi = spheres.body[i];
                grid.for_each_near(i, |j| {
                    let ju = j as usize;
                    if ju <= i || spheres.body[ju] == bi {
                        return;
                    }
                    let reach = ri + spheres.radius_m[ju] + skin;
                    if (spheres.pos[ju] - xi).length_squared() < reach * reach {
                        acc.push([i as u32, j]);
                    }
                });
                acc[start..].sort_unstable();
                acc
            })
            .collect();
        let total: usize = blocks.iter().map(Vec::len).sum();
        let mut pairs = Vec::with_capacity(total);
        for b in blocks {
            pairs.extend_from_slice(&b);
        }

        let mut row_start = vec![0u32; n + 1];
        let mut col_start = vec![0u32; n + 1];
        for p in &pairs {
            row_start[p[0] as usize + 1] += 1;
            col_start[p[1] as usize + 1] += 1;
        }
        for k in 0..n {
            row_start[k + 1] += row_start[k];
            col_start[k + 1] += col_start[k];
        }
        let mut fill = col_start.clone();
        let mut col_pairs = vec![0u32; pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            let j = p[1] as usize;
            col_pairs[fill[j] as usize] = k as u32;
            fill[j] += 1;
        }
        self.history = carry_history(&self.pairs, &self.history, &pairs);
        self.pairs = pairs;
        self.row_start = row_start;
        self.col_start = col_start;
        self.col_pairs = col_pairs;
        self.pos_at_build.clone_from(&spheres.pos);
        self.builds += 1;
    }
}

/// Merge walk over two sorted pair lists: persisting pairs keep their history, new pairs start at zero.
fn carry_history(
    old_pairs: &[[u32; 2]],
    old_history: &[ContactHistory],
    new_pairs: &[[u32; 2]],
) -> Vec<ContactHistory> {
    let mut out = Vec::with_capacity(new_pairs.len());
    let mut k = 0;
    for p in new_pairs {
        while k < old_pairs.len() && old_pairs[k] < *p {
            k += 1;
        }
        if k < old_pairs.len() && old_pairs[k] == *p {
            out.push(old_history[k]);
        } else {
            out.push(ContactHistory::default());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_survives_a_rebuild_by_pair_identity() {
        let h = |x: f64| ContactHistory {
            shear_m: DVec3::splat(x),
            ..Default::default()
        };
        let old = [[0, 1], [0, 3], [2, 5]];
        let carried = carry_history(
            &old,
            &[h(1.0), h(2.0), h(3.0)],
            &[[0, 2], [0, 3], [1, 4], [2, 5]],
        );
        assert_eq!(
            carried,
            vec![
                ContactHistory::default(),
                h(2.0),
                ContactHistory::default(),
                h(3.0)
            ]
        );
    }

    /// The grid finds exactly the pairs a brute-force search finds, including far-flung spheres.
    #[test]
    fn grid_matches_brute_force() {
        let mut rng = crate::rng::SeededRng::new(7);
        let mut spheres = Spheres::default();
        for k in 0..400u32 {
            let far = if k % 97 == 0 { 50.0 } else { 0.0 };
            spheres.pos.push(DVec3::new(
                rng.range(0.0, 0.2) + far,
                rng.range(0.0, 0.2),
                rng.range(0.0, 0.2),
            ));
            spheres.radius_m.push(rng.range(0.004, 0.01));
            spheres.body.push(k / 2);
        }
        let include = vec![true; 400];
        let mut nl = NeighborList::new(0.002);
        nl.rebuild(&spheres, &include);
        let mut brute = Vec::new();
        for i in 0..400 {
            for j in i + 1..400 {
                let reach = spheres.radius_m[i] + spheres.radius_m[j] + 0.002;
                if spheres.body[i] != spheres.body[j]
                    && (spheres.pos[i] - spheres.pos[j]).length_squared() < reach * reach
                {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(nl.pairs, brute);
    }
}
