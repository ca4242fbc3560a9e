//! Orthogonal arrays L4(2^3), L9(3^4), L16(4^5), L27(3^13) and full factorials. Levels are 0-based.

/// Arithmetic in GF(4) = {0, 1, x, x+1} coded 0..3: addition is XOR, multiplication by table.
const GF4_MUL: [[usize; 4]; 4] = [[0, 0, 0, 0], [0, 1, 2, 3], [0, 2, 3, 1], [0, 3, 1, 2]];

/// An orthogonal array by name, as rows of 0-based levels, and its number of levels.
pub fn orthogonal_array(name: &str) -> Option<(Vec<Vec<usize>>, usize)> {
    match name {
        // Linear forms over GF(p) of the row's base digits; the column order is Taguchi's.
        "L4" => Some((rows_gf_prime(2, 2, &[&[1, 0], &[0, 1], &[1, 1]]), 2)),
        "L9" => Some((
            rows_gf_prime(3, 2, &[&[1, 0], &[0, 1], &[1, 1], &[1, 2]]),
            3,
        )),
        "L16" => Some((l16(), 4)),
        "L27" => Some((
            rows_gf_prime(
                3,
                3,
                &[
                    &[1, 0, 0],
                    &[0, 1, 0],
                    &[1, 1, 0],
                    &[2, 1, 0],
                    &[0, 0, 1],
                    &[1, 0, 1],
                    &[2, 0, 1],
                    &[0, 1, 1],
                    &[1, 1, 1],
                    &[2, 1, 1],
                    &[0, 2, 1],
                    &[1, 2, 1],
                    &[2, 2, 1],
                ],
            ),
            3,
        )),
        _ => None,
    }
}

/// Rows for every base vector in GF(p)^k (first digit slowest); column c is Σ coef[c][i]·digit[i] mod p.
fn rows_gf_prime(p: usize, k: usize, columns: &[&[usize]]) -> Vec<Vec<usize>> {
    (0..p.pow(k as u32))
        .map(|r| {
            let digits: Vec<usize> = (0..k)
                .map(|i| (r / p.pow((k - 1 - i) as u32)) % p)
                .collect();
            columns
                .iter()
                .map(|coef| coef.iter().zip(&digits).map(|(c, d)| c * d).sum::<usize>() % p)
                .collect()
        })
        .collect()
}

/// L16(4^5): columns a, b, a+b, a+x·b, a+(x+1)·b over GF(4).
fn l16() -> Vec<Vec<usize>> {
    (0..16)
        .map(|r| {
            let (a, b) = (r / 4, r % 4);
            vec![a, b, a ^ b, a ^ GF4_MUL[2][b], a ^ GF4_MUL[3][b]]
        })
        .collect()
}

/// The full factorial of the given level counts, first factor slowest (the order of the paper's Table 2).
pub fn full_factorial(levels: &[usize]) -> Vec<Vec<usize>> {
    let total: usize = levels.iter().product();
    (0..total)
        .map(|mut r| {
            let mut row = vec![0; levels.len()];
            for (i, n) in levels.iter().enumerate().rev() {
                row[i] = r % n;
                r /= n;
            }
            row
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Strength-2 orthogonality: every pair of columns shows every level pair equally often.
    #[test]
    fn arrays_are_orthogonal() {
        for (name, runs, cols) in [("L4", 4, 3), ("L9", 9, 4), ("L16", 16, 5), ("L27", 27, 13)] {
            let (rows, s) = orthogonal_array(name).unwrap();
            assert_eq!(rows.len(), runs, "{name}");
            assert!(
                rows.iter()
                    .all(|r| r.len() == cols && r.iter().all(|&l| l < s)),
                "{name}"
            );
            for a in 0..cols {
                for b in a + 1..cols {
                    let mut count = vec![0; s * s];
                    for r in &rows {
                        count[r[a] * s + r[b]] += 1;
                    }
                    assert!(
                        count.iter().all(|&c| c == runs / (s * s)),
                        "{name} columns {a},{b}: {count:?}"
                    );
                }
            }
        }
        assert!(orthogonal_array("L5").is_none());
    }

    #[test]
    fn full_factorial_in_table_2_order() {
        let rows = full_factorial(&[3, 3]);
        assert_eq!(rows.len(), 9);
        assert_eq!(rows[0], vec![0, 0]);
        assert_eq!(rows[1], vec![0, 1]);
        assert_eq!(rows[3], vec![1, 0]);
        assert_eq!(rows[8], vec![2, 2]);
    }
}
