//! Neighbour search: a hashed cell grid builds Verlet lists with a skin; contact history follows the pairs.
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

/// Cells of the hashed grid: a bucket table with counting-sorted sphere indices.
struct CellGrid {
    inv_cell: f64,
    mask: usize,
    bucket_start: Vec<u32>,
    items: Vec<u32>,
}

#[inline]
fn cell_of(x: DVec3, inv_cell: f64) -> [i64; 3] {
    [
        (x.x * inv_cell).floor() as i64,
        (x.y * inv_cell).floor() as i64,
        (x.z * inv_cell).floor() as i64,
    ]
}

#[inline]
fn bucket(c: [i64; 3], mask: usize) -> usize {
    // Large odd multipliers (Teschner et al. 2003) spread neighbouring cells over the table.
    let h = (c[0].wrapping_mul(73_856_093))
        ^ (c[1].wrapping_mul(19_349_663))
        ^ (c[2].wrapping_mul(83_492_791));
    (h as u64 as usize) & mask
}

impl CellGrid {
    fn build(pos: &[DVec3], include: &[bool], cell_m: f64) -> Self {
        let n = pos.len();
        let table = (2 * n.max(1)).next_power_of_two();
        let mask = table - 1;
        let inv_cell = 1.0 / cell_m;
        let keys: Vec<u32> = pos
            .iter()
            .zip(include)
            .map(|(x, &inc)| {
                if inc {
                    bucket(cell_of(*x, inv_cell), mask) as u32
                } else {
                    u32::MAX
                }
            })
            .collect();
        let mut bucket_start = vec![0u32; table + 1];
        for &k in &keys {
            if k != u32::MAX {
                bucket_start[k as usize + 1] += 1;
            }
        }
        for b in 0..table {
            bucket_start[b + 1] += bucket_start[b];
        }
        let mut fill = bucket_start.clone();
        let mut items = vec![0u32; bucket_start[table] as usize];
        for (s, &k) in keys.iter().enumerate() {
            if k != u32::MAX {
                items[fill[k as usize] as usize] = s as u32;
                fill[k as usize] += 1;
            }
        }
        Self {
            inv_cell,
            mask,
            bucket_start,
            items,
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
        let cell = (2.0 * r_max + skin).max(f64::MIN_POSITIVE);
        let grid = CellGrid::build(&spheres.pos, include, cell);
        let rows: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let mut row = Vec::new();
                if !include[i] {
                    return row;
                }
                let xi = spheres.pos[i];
                let ri = spheres.radius_m[i];
                let bi = spheres.body[i];
                let c = cell_of(xi, grid.inv_cell);
                let mut seen_buckets = [usize::MAX; 27];
                let mut k = 0;
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let b = bucket([c[0] + dx, c[1] + dy, c[2] + dz], grid.mask);
                            // Two neighbour cells may share a bucket: scan each bucket once.
                            let fresh = !seen_buckets[..k].contains(&b);
                            seen_buckets[k] = b;
                            k += 1;
                            if !fresh {
                                continue;
                            }
                            let items = &grid.items
                                [grid.bucket_start[b] as usize..grid.bucket_start[b + 1] as usize];
                            for &j in items {
                                let ju = j as usize;
                                if ju <= i || spheres.body[ju] == bi {
                                    continue;
                                }
                                let reach = ri + spheres.radius_m[ju] + skin;
                                if (spheres.pos[ju] - xi).length_squared() < reach * reach {
                                    row.push(j);
                                }
                            }
                        }
                    }
                }
                row.sort_unstable();
                row
            })
            .collect();

        let total: usize = rows.iter().map(Vec::len).sum();
        let mut pairs = Vec::with_capacity(total);
        let mut row_start = Vec::with_capacity(n + 1);
        row_start.push(0u32);
        for (i, row) in rows.iter().enumerate() {
            pairs.extend(row.iter().map(|&j| [i as u32, j]));
            row_start.push(pairs.len() as u32);
        }
        let history = carry_history(&self.pairs, &self.history, &pairs);

        let mut col_start = vec![0u32; n + 1];
        for p in &pairs {
            col_start[p[1] as usize + 1] += 1;
        }
        for j in 0..n {
            col_start[j + 1] += col_start[j];
        }
        let mut fill = col_start.clone();
        let mut col_pairs = vec![0u32; pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            let j = p[1] as usize;
            col_pairs[fill[j] as usize] = k as u32;
            fill[j] += 1;
        }

        self.pairs = pairs;
        self.history = history;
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
}
