//! A dense, row-major square matrix: the storage of the implicit method's
//! Jacobian and LU factors.

use std::ops::{Index, IndexMut};

/// A dense `n x n` matrix of `f64`, row-major, indexed by `(row, column)`.
///
/// ```
/// use bondsim_ode::Matrix;
/// let mut m = Matrix::zeros(2);
/// m[(0, 1)] = 3.0;
/// m.swap_rows(0, 1);
/// assert_eq!(m[(1, 1)], 3.0);
/// assert_eq!(m.dim(), 2);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    n: usize,
    a: Vec<f64>,
}

impl Matrix {
    /// The `n x n` zero matrix.
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            a: vec![0.0; n * n],
        }
    }

    /// The matrix with rows `rows` (each of length `rows.len()`), or `None`
    /// when it is not square.
    pub fn from_rows(rows: &[&[f64]]) -> Option<Self> {
        let n = rows.len();
        if rows.iter().any(|r| r.len() != n) {
            return None;
        }
        Some(Self {
            n,
            a: rows.iter().flat_map(|r| r.iter().copied()).collect(),
        })
    }

    /// Number of rows (= columns).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Swaps rows `i` and `j`.
    pub fn swap_rows(&mut self, i: usize, j: usize) {
        if i == j {
            return;
        }
        let n = self.n;
        for c in 0..n {
            self.a.swap(i * n + c, j * n + c);
        }
    }

    /// Sets every entry to `value`.
    pub fn fill(&mut self, value: f64) {
        self.a.fill(value);
    }

    /// Copies `other` into `self` (same size).
    ///
    /// # Panics
    /// When the sizes differ.
    pub fn copy_from(&mut self, other: &Matrix) {
        assert_eq!(self.n, other.n, "Matrix::copy_from: sizes differ");
        self.a.copy_from_slice(&other.a);
    }
}

impl Index<(usize, usize)> for Matrix {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.a[i * self.n + j]
    }
}

impl IndexMut<(usize, usize)> for Matrix {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.a[i * self.n + j]
    }
}
