//! A sparse Cholesky factorisation `H = L Lᵀ` over 3×3 blocks, one per pose: what the
//! optimiser solves its normal equations with.
//!
//! `nalgebra-sparse`'s scalar Cholesky redid its symbolic analysis at every factorisation
//! and clears a work array as long as the matrix for every column of it, so a graph of 4,800
//! poses spent most of an optimisation in `memset`. Here the structure of `L` is found once
//! per optimisation ([`BlockPattern::new`], from the elimination tree), each factorisation
//! ([`BlockCholesky::factor`], left-looking, as CSparse's) touches only the blocks of `L`, and
//! the blocks are dense 3×3 products. The caller orders the poses (`ordering.rs`).

use nalgebra::{Matrix3, Vector3};

/// The block structure of `L`: for every block column `j`, the block rows `i > j` where
/// `L_ij` is not zero, ascending; and for every block row `i`, the columns `k < i` where
/// `L_ik` is not zero, ascending.
#[derive(Debug, Clone)]
pub struct BlockPattern {
    below: Vec<Vec<usize>>,
    left: Vec<Vec<usize>>,
}

impl BlockPattern {
    /// The structure of `L` for a symmetric matrix whose lower triangle has blocks at
    /// `lower[j]` (rows `i > j` of column `j`, in any order, repeats allowed; others are
    /// ignored) besides the diagonal.
    pub fn new(lower: &[Vec<usize>]) -> Self {
        let n = lower.len();
        let mut below: Vec<Vec<usize>> = Vec::with_capacity(n);
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut mark = vec![usize::MAX; n];
        for j in 0..n {
            // Column j of L: H's own rows and, through the elimination tree, every row of a
            // child's column below j.
            let mut rows: Vec<usize> = Vec::new();
            let mut add = |i: usize, rows: &mut Vec<usize>| {
                if i > j && i < n && mark[i] != j {
                    mark[i] = j;
                    rows.push(i);
                }
            };
            for &i in &lower[j] {
                add(i, &mut rows);
            }
            for &c in &children[j] {
                for &i in &below[c] {
                    add(i, &mut rows);
                }
            }
            rows.sort_unstable();
            if let Some(&parent) = rows.first() {
                children[parent].push(j);
            }
            below.push(rows);
        }
        let mut left: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (k, rows) in below.iter().enumerate() {
            for &i in rows {
                left[i].push(k);
            }
        }
        Self { below, left }
    }

    fn len(&self) -> usize {
        self.below.len()
    }

    /// Blocks of `L` below the diagonal: the factor's size.
    #[cfg(test)]
    fn fill(&self) -> usize {
        self.below.iter().map(Vec::len).sum()
    }
}

/// A symmetric block matrix: its diagonal blocks, and for every column `j` the blocks
/// `(i, H_ij)` of its lower triangle (`i > j`; repeats are summed).
#[derive(Debug, Clone)]
pub struct BlockMatrix {
    pub diagonal: Vec<Matrix3<f64>>,
    pub lower: Vec<Vec<(usize, Matrix3<f64>)>>,
}

/// `L` of `H = L Lᵀ`: its diagonal blocks and the blocks below them, aligned with the
/// pattern's rows.
#[derive(Debug, Clone)]
pub struct BlockCholesky<'p> {
    pattern: &'p BlockPattern,
    diagonal: Vec<Matrix3<f64>>,
    below: Vec<Vec<Matrix3<f64>>>,
}

impl<'p> BlockCholesky<'p> {
    /// Factors `h`, whose structure `pattern` was made from (a block of `h` outside it is a
    /// caller's bug and is left out). `None` when `h` is not positive definite.
    pub fn factor(pattern: &'p BlockPattern, h: &BlockMatrix) -> Option<Self> {
        let n = pattern.len();
        if h.diagonal.len() != n || h.lower.len() != n {
            return None;
        }
        let mut diagonal = Vec::with_capacity(n);
        let mut below: Vec<Vec<Matrix3<f64>>> = Vec::with_capacity(n);
        // Column j's blocks being summed, scattered by row.
        let mut acc = vec![Matrix3::<f64>::zeros(); n];
        // For every finished column k, where in it the next row to be used sits.
        let mut next = vec![0usize; n];
        for j in 0..n {
            for &i in &pattern.below[j] {
                acc[i] = Matrix3::zeros();
            }
            acc[j] = h.diagonal[j];
            for &(i, block) in &h.lower[j] {
                if i > j && i < n {
                    acc[i] += block;
                }
            }
            for &k in &pattern.left[j] {
                let p = next[k];
                next[k] += 1;
                let rows = &pattern.below[k];
                let blocks: &Vec<Matrix3<f64>> = &below[k];
                let l_jk_t = blocks[p].transpose();
                for (q, &i) in rows.iter().enumerate().skip(p) {
                    acc[i] -= blocks[q] * l_jk_t;
                }
            }
            let l_jj = acc[j].cholesky()?.l();
            let inverse_t = l_jj.try_inverse()?.transpose();
            below.push(
                pattern.below[j]
                    .iter()
                    .map(|&i| acc[i] * inverse_t)
                    .collect(),
            );
            diagonal.push(l_jj);
        }
        Some(Self {
            pattern,
            diagonal,
            below,
        })
    }

    /// Solves `H x = b` in place.
    pub fn solve(&self, b: &mut [Vector3<f64>]) {
        let n = self.diagonal.len();
        if b.len() != n {
            return;
        }
        // L y = b, column by column.
        for j in 0..n {
            let Some(y) = self.diagonal[j].solve_lower_triangular(&b[j]) else {
                return;
            };
            b[j] = y;
            for (q, &i) in self.pattern.below[j].iter().enumerate() {
                b[i] -= self.below[j][q] * y;
            }
        }
        // Lᵀ x = y, from the last column back.
        for j in (0..n).rev() {
            let mut v = b[j];
            for (q, &i) in self.pattern.below[j].iter().enumerate() {
                v -= self.below[j][q].transpose() * b[i];
            }
            let Some(x) = self.diagonal[j].tr_solve_lower_triangular(&v) else {
                return;
            };
            b[j] = x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A symmetric positive definite block matrix on `n` blocks with off-diagonal blocks at
    /// `pairs`, made from a deterministic sequence, and its dense form.
    fn matrix(n: usize, pairs: &[(usize, usize)]) -> (BlockMatrix, DMatrix<f64>) {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / f64::from(u32::MAX)) - 0.5
        };
        let mut h = BlockMatrix {
            diagonal: vec![Matrix3::identity() * 20.0; n],
            lower: vec![Vec::new(); n],
        };
        let mut dense = DMatrix::<f64>::identity(3 * n, 3 * n) * 20.0;
        for &(a, b) in pairs {
            let (i, j) = (a.max(b), a.min(b));
            let block = Matrix3::from_fn(|_, _| next());
            h.lower[j].push((i, block));
            for r in 0..3 {
                for c in 0..3 {
                    dense[(3 * i + r, 3 * j + c)] += block[(r, c)];
                    dense[(3 * j + c, 3 * i + r)] += block[(r, c)];
                }
            }
        }
        (h, dense)
    }

    fn pattern_of(h: &BlockMatrix) -> BlockPattern {
        let lower: Vec<Vec<usize>> = h
            .lower
            .iter()
            .map(|col| col.iter().map(|&(i, _)| i).collect())
            .collect();
        BlockPattern::new(&lower)
    }

    #[test]
    fn a_loop_with_a_chord_solves_as_the_dense_system_does() {
        // A ring of 12 poses, a chord, and a repeated pair (two edges between 3 and 4).
        let mut pairs: Vec<(usize, usize)> = (0..12).map(|i| (i, (i + 1) % 12)).collect();
        pairs.extend([(2, 9), (3, 4)]);
        let (h, dense) = matrix(12, &pairs);
        let pattern = pattern_of(&h);
        let l = BlockCholesky::factor(&pattern, &h).unwrap();
        let b: Vec<Vector3<f64>> = (0..12)
            .map(|i| Vector3::new(i as f64, 1.0 - i as f64, 0.5))
            .collect();
        let mut x = b.clone();
        l.solve(&mut x);
        let flat = nalgebra::DVector::from_iterator(36, b.iter().flat_map(|v| v.iter().copied()));
        let expected = dense.lu().solve(&flat).unwrap();
        for i in 0..12 {
            for c in 0..3 {
                assert!(
                    (x[i][c] - expected[3 * i + c]).abs() < 1e-10,
                    "x[{i}][{c}] = {} against {}",
                    x[i][c],
                    expected[3 * i + c]
                );
            }
        }
    }

    #[test]
    fn the_ring_fills_in_only_along_its_last_column_chain() {
        // Eliminated in order, a ring of n fills column j with rows j + 1 and n - 1: 2n - 3.
        let pairs: Vec<(usize, usize)> = (0..10).map(|i| (i, (i + 1) % 10)).collect();
        let (h, _) = matrix(10, &pairs);
        assert_eq!(pattern_of(&h).fill(), 17);
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_refused() {
        let (mut h, _) = matrix(3, &[(0, 1), (1, 2)]);
        h.diagonal[1] = -Matrix3::identity();
        let pattern = pattern_of(&h);
        assert!(BlockCholesky::factor(&pattern, &h).is_none());
    }
}
