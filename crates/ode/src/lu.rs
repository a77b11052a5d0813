//! Dense LU factorisation with partial pivoting, in place and
//! allocation-free after construction.

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::Matrix;

/// An LU factorisation `P A = L U` stored in a reusable [`Matrix`].
///
/// The implicit integrator refactorises on every step, so this type keeps
/// the storage and the pivots between factorisations (row pivoting on the
/// largest magnitude, as `nalgebra::LU`; a test checks it against that).
///
/// ```
/// use bondsim_ode::{DenseLu, Matrix};
/// let mut lu = DenseLu::new(2);
/// lu.matrix_mut()
///     .copy_from(&Matrix::from_rows(&[&[0.0, 2.0], &[1.0, 1.0]]).unwrap());
/// assert!(lu.factorize());
/// let mut b = [4.0, 3.0];
/// lu.solve_in_place(&mut b);
/// assert!((b[0] - 1.0).abs() < 1e-15 && (b[1] - 2.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct DenseLu {
    a: Matrix,
    piv: Vec<usize>,
    ok: bool,
}

impl DenseLu {
    /// Storage for an `n x n` system.
    pub fn new(n: usize) -> Self {
        Self {
            a: Matrix::zeros(n),
            piv: vec![0; n],
            ok: false,
        }
    }

    /// The matrix to fill before [`DenseLu::factorize`]; overwritten by the
    /// factors.
    pub fn matrix_mut(&mut self) -> &mut Matrix {
        self.ok = false;
        &mut self.a
    }

    /// Factorises the matrix in place. Returns `false` when it is singular
    /// (a zero or non-finite pivot); then [`DenseLu::solve_in_place`] does
    /// nothing.
    pub fn factorize(&mut self) -> bool {
        let n = self.a.dim();
        let a = &mut self.a;
        for k in 0..n {
            let mut p = k;
            let mut best = a[(k, k)].abs();
            for i in (k + 1)..n {
                let v = a[(i, k)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.piv[k] = p;
            if !(best > 0.0 && best.is_finite()) {
                self.ok = false;
                return false;
            }
            if p != k {
                a.swap_rows(p, k);
            }
            let d = a[(k, k)];
            for i in (k + 1)..n {
                let l = a[(i, k)] / d;
                a[(i, k)] = l;
                if l != 0.0 {
                    for j in (k + 1)..n {
                        let u = a[(k, j)];
                        a[(i, j)] -= l * u;
                    }
                }
            }
        }
        self.ok = true;
        true
    }

    /// Overwrites `b` with the solution of `A x = b`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.a.dim();
        if !self.ok || b.len() != n {
            return;
        }
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        for i in 0..n {
            let mut s = b[i];
            for j in 0..i {
                s -= self.a[(i, j)] * b[j];
            }
            b[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for j in (i + 1)..n {
                s -= self.a[(i, j)] * b[j];
            }
            b[i] = s / self.a[(i, i)];
        }
    }
}
