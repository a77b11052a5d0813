//! The linearisation of a compiled model about an operating point, its
//! eigenvalues and modes, and its frequency responses.
//!
//! About an operating point (t0, x0, u0) the model
//! x' = f(t, x, u), y = g(t, x, u) is approximated by
//!
//! ```text
//! dx' = A dx + B du,   dy = C dx + D du,
//! A = df/dx, B = df/du, C = dg/dx, D = dg/du  (all at (t0, x0, u0)),
//! ```
//!
//! with dx = x - x0, du = u - u0, dy = y - y0. The operating point need not
//! be an equilibrium: f(t0, x0, u0) is kept ([`LinearModel::dx0`]) so the
//! caller can see how far from one it is (a car coasting straight has a
//! small deceleration, an integrator of position a non-zero rate).
//!
//! The Jacobians come from the compiled tapes by forward-mode
//! differentiation (see the module `jacobian`): exact for linear operations,
//! numerical (Richardson-extrapolated central differences) only inside
//! nonlinear law objects, which the engine cannot see into.
//!
//! Modes: the eigenvalues of A (real Schur form, nalgebra), and for each a
//! right eigenvector v and a left eigenvector w (w^T A = lambda w^T), both by
//! inverse iteration on A - sigma I in complex arithmetic with sigma a hair
//! away from lambda (nalgebra computes no eigenvectors of non-symmetric
//! matrices). The states that dominate a mode are ranked by their
//! participation factors |w_k v_k| / sum_j |w_j v_j| (Perez-Arriaga, Verghese
//! and Schweppe 1982), which, unlike eigenvector entries, do not depend on
//! the units of the states.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

use crate::jacobian;
use crate::model::{Model, SignalInfo};

/// Why a linearisation or a frequency response could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LinearizeError {
    /// A vector of the operating point has the wrong length.
    #[error("the operating point's {what} vector has {found} entries; the model has {expected}")]
    WrongLength {
        /// "state" or "input".
        what: &'static str,
        /// The model's count.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A value of the operating point is NaN or infinite.
    #[error("the operating point's {what} `{name}` is {value}; expected a finite number")]
    NonFinite {
        /// "state", "input" or "time".
        what: &'static str,
        /// Its name.
        name: String,
        /// The value.
        value: f64,
    },
    /// The model is not differentiable there: an entry of the Jacobian is
    /// NaN or infinite.
    #[error(
        "the Jacobian entry d {row} / d {column} is {value} at this operating point (a law is not differentiable there, or divides by zero)"
    )]
    NonFiniteJacobian {
        /// The derivative or output.
        row: String,
        /// The state or input.
        column: String,
        /// The value.
        value: f64,
    },
    /// An input or output index is out of range.
    #[error("no {what} number {index}: the model has {count}")]
    NoSuchSignal {
        /// "input" or "output".
        what: &'static str,
        /// The index asked for.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// A frequency is not finite and positive.
    #[error("frequency {0} Hz: expected a finite frequency >= 0")]
    BadFrequency(f64),
    /// j omega I - A is singular: the frequency sits on an undamped pole.
    #[error(
        "the response is unbounded at {0} Hz: a pole of the linear model lies on the imaginary axis there"
    )]
    OnPole(f64),
}

/// A model linearised about an operating point: dx' = A dx + B du,
/// dy = C dx + D du. Rows and columns are named by [`states`](Self::states),
/// [`inputs`](Self::inputs) and [`outputs`](Self::outputs), in the model's
/// vector order.
#[derive(Clone, Debug)]
pub struct LinearModel {
    /// State names and units (rows of A, B; columns of A, C).
    pub states: Vec<SignalInfo>,
    /// Input names and units (columns of B, D).
    pub inputs: Vec<SignalInfo>,
    /// Output names and units (rows of C, D).
    pub outputs: Vec<SignalInfo>,
    /// Time of the operating point, s.
    pub t0: f64,
    /// The operating point's states.
    pub x0: Vec<f64>,
    /// The operating point's inputs.
    pub u0: Vec<f64>,
    /// f(t0, x0, u0): zero at an equilibrium.
    pub dx0: Vec<f64>,
    /// g(t0, x0, u0): the outputs at the operating point.
    pub y0: Vec<f64>,
    /// df/dx, n_states x n_states.
    pub a: DMatrix<f64>,
    /// df/du, n_states x n_inputs.
    pub b: DMatrix<f64>,
    /// dg/dx, n_outputs x n_states.
    pub c: DMatrix<f64>,
    /// dg/du, n_outputs x n_inputs.
    pub d: DMatrix<f64>,
}

/// One mode of a linear model: a real eigenvalue, or a complex-conjugate
/// pair (reported once, by the member with positive imaginary part).
#[derive(Clone, Debug)]
pub struct Mode {
    /// The eigenvalue lambda, 1/s.
    pub eigenvalue: Complex<f64>,
    /// How many times the eigenvalue is repeated (1 for a simple one; the
    /// number of integrators and rigid-body motions for lambda = 0).
    pub multiplicity: usize,
    /// Natural frequency |lambda| / (2 pi), Hz (for a real eigenvalue the
    /// corner frequency 1 / (2 pi tau)).
    pub frequency_hz: f64,
    /// Damped frequency |Im lambda| / (2 pi), Hz; 0 for a real eigenvalue.
    pub damped_frequency_hz: f64,
    /// Damping ratio -Re lambda / |lambda|: in (0, 1) for a damped
    /// oscillation, 1 for a stable real eigenvalue, negative for an
    /// unstable one; `None` for lambda = 0 (an integrator or rigid-body
    /// mode).
    pub damping_ratio: Option<f64>,
    /// Every state's participation factor in this mode (shares summing to
    /// 1), largest first: (state index, share).
    pub participation: Vec<(usize, f64)>,
    /// The states that dominate the mode: those whose share is at least a
    /// quarter of the largest share (at most eight), largest first.
    pub dominant: Vec<usize>,
    /// How well the mode's vectors are determined: for a simple eigenvalue
    /// ||A v - lambda v|| / (||A|| ||v||) of the right eigenvector (about
    /// 1e-15 when well determined); for a repeated one the largest of the
    /// singular values of (A - lambda I) / ||A|| taken as zero (see
    /// [`LinearModel::modes`]).
    pub residual: f64,
}

impl Model {
    /// Linearises the model about (t, x, u): A, B, C, D by forward-mode
    /// differentiation of the compiled tapes (see the module documentation).
    ///
    /// ```
    /// use bondsim_engine::{BondGraph, ResistorLaw, StorageLaw};
    /// // A mass on a spring and damper: x' = A x with A = [[-c/m, -k], [1/m, 0]].
    /// let mut g = BondGraph::new();
    /// let j = g.one("v").unwrap();
    /// let m = g.inertia("m", StorageLaw::Linear(1.0 / 2.0), "kg m/s").unwrap();
    /// let k = g.compliance("k", StorageLaw::Linear(50.0), "m").unwrap();
    /// let c = g.resistor("c", ResistorLaw::Linear(3.0)).unwrap();
    /// for e in [m, k, c] { g.bond(j, e).unwrap(); }
    /// let model = g.compile().unwrap();
    /// let lin = model.linearize(0.0, &[0.0, 0.0], &[]).unwrap();
    /// assert_eq!(lin.a[(0, 0)], -1.5); // p' = -c p / m - k q
    /// assert_eq!(lin.a[(0, 1)], -50.0);
    /// assert_eq!(lin.a[(1, 0)], 0.5); // q' = p / m
    /// let modes = lin.modes();
    /// assert_eq!(modes.len(), 1); // one damped oscillation
    /// assert!((modes[0].frequency_hz - 5.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
    /// ```
    pub fn linearize(&self, t: f64, x: &[f64], u: &[f64]) -> Result<LinearModel, LinearizeError> {
        let ns = self.state_count();
        let nu = self.inputs().len();
        if x.len() != ns {
            return Err(LinearizeError::WrongLength {
                what: "state",
                expected: ns,
                found: x.len(),
            });
        }
        if u.len() != nu {
            return Err(LinearizeError::WrongLength {
                what: "input",
                expected: nu,
                found: u.len(),
            });
        }
        if !t.is_finite() {
            return Err(LinearizeError::NonFinite {
                what: "time",
                name: "t".into(),
                value: t,
            });
        }
        let states: Vec<SignalInfo> = self
            .states()
            .iter()
            .map(|s| SignalInfo {
                name: s.name.clone(),
                unit: s.unit.clone(),
            })
            .collect();
        for (v, s) in x.iter().zip(&states) {
            if !v.is_finite() {
                return Err(LinearizeError::NonFinite {
                    what: "state",
                    name: s.name.clone(),
                    value: *v,
                });
            }
        }
        for (v, s) in u.iter().zip(self.inputs()) {
            if !v.is_finite() {
                return Err(LinearizeError::NonFinite {
                    what: "input",
                    name: s.name.clone(),
                    value: *v,
                });
            }
        }
        let inner = &self.inner;
        let f = jacobian::differentiate(&inner.rhs, t, x, u);
        let g = jacobian::differentiate(&inner.out, t, x, u);
        let ny = self.outputs().len();
        let column = |k: usize| {
            if k < ns {
                states[k].name.clone()
            } else {
                self.inputs()[k - ns].name.clone()
            }
        };
        let split = |jac: &jacobian::TapeJacobian,
                     rows: usize,
                     row_name: &dyn Fn(usize) -> String|
         -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizeError> {
            let nd = jac.n_dir;
            let mut m1 = DMatrix::zeros(rows, ns);
            let mut m2 = DMatrix::zeros(rows, nu);
            for i in 0..rows {
                for k in 0..nd {
                    let v = jac.rows[i * nd + k];
                    if !v.is_finite() {
                        return Err(LinearizeError::NonFiniteJacobian {
                            row: row_name(i),
                            column: column(k),
                            value: v,
                        });
                    }
                    if k < ns {
                        m1[(i, k)] = v;
                    } else {
                        m2[(i, k - ns)] = v;
                    }
                }
            }
            Ok((m1, m2))
        };
        let (a, b) = split(&f, ns, &|i| format!("{}'", states[i].name))?;
        let (c, d) = split(&g, ny, &|i| self.outputs()[i].name.clone())?;
        Ok(LinearModel {
            states,
            inputs: self.inputs().to_vec(),
            outputs: self.outputs().to_vec(),
            t0: t,
            x0: x.to_vec(),
            u0: u.to_vec(),
            dx0: f.values,
            y0: g.values,
            a,
            b,
            c,
            d,
        })
    }
}

/// A starting vector for inverse iteration with no special structure (so it
/// is not orthogonal to any eigenvector in practice), fixed for
/// reproducibility.
fn start_vector(n: usize) -> DVector<Complex<f64>> {
    DVector::from_iterator(
        n,
        (0..n).map(|i| {
            let t = i as f64;
            Complex::new(1.0 + 0.37 * (1.3 * t).sin(), 0.29 * (0.7 * t + 0.4).cos())
        }),
    )
}

/// An eigenvector of `m` for eigenvalue `lambda` by inverse iteration.
fn inverse_iteration(m: &DMatrix<f64>, lambda: Complex<f64>) -> DVector<Complex<f64>> {
    let n = m.nrows();
    let mc: DMatrix<Complex<f64>> = m.map(|v| Complex::new(v, 0.0));
    let scale = lambda.norm().max(m.norm()).max(1e-300);
    let mut v = start_vector(n);
    // A shift a hair off lambda keeps the LU factors finite; inverse
    // iteration converges by the ratio of distances to the nearest other
    // eigenvalue, so a tiny offset converges in one or two steps.
    for offset in [1e-10, 1e-8, 1e-6] {
        let sigma = lambda + Complex::new(offset * scale, offset * scale);
        let shifted = &mc - DMatrix::from_diagonal_element(n, n, sigma);
        let lu = shifted.lu();
        let mut w = v.clone();
        let mut ok = true;
        for _ in 0..3 {
            match lu.solve(&w) {
                Some(next) if next.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => {
                    let norm = next.norm();
                    if norm == 0.0 || !norm.is_finite() {
                        ok = false;
                        break;
                    }
                    w = next / Complex::new(norm, 0.0);
                }
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            return w;
        }
        v = start_vector(n);
    }
    v
}

/// Participation shares of the states in the eigenspace of a repeated
/// eigenvalue `lambda` of multiplicity `m`, and the largest singular value
/// taken as zero.
///
/// The right and left eigenvectors V, W (n x g) are the singular vectors of
/// the singular values of (A - lambda I)/||A|| below 1e-9 (at least one, at
/// most m): g is the geometric multiplicity, smaller than m when lambda is
/// defective (a chain of integrators, x' = p / m and p' = 0, has one
/// eigenvector for two eigenvalues). When W^T V is invertible the shares
/// are the diagonal of the eigenprojector V (W^T V)^-1 W^T in magnitude
/// (for g = m = 1 the classical participation factors); when it is not (a
/// defective eigenvalue, whose left and right eigenvectors are orthogonal)
/// they are the row norms ||V_k||^2 + ||W_k||^2: the states the
/// eigenvectors are made of. (Powers (A - lambda I)^m would give the whole
/// generalised eigenspace, but their singular values lose all accuracy for a
/// matrix as non-normal as a vehicle's, whose entries span ten decades.)
fn invariant_subspace_shares(a: &DMatrix<f64>, lambda: Complex<f64>, m: usize) -> (Vec<f64>, f64) {
    let n = a.nrows();
    let scale = a.norm().max(1e-300);
    let nullspace = |mat: &DMatrix<f64>| -> (DMatrix<Complex<f64>>, f64) {
        let b: DMatrix<Complex<f64>> = mat.map(|x| Complex::new(x / scale, 0.0))
            - DMatrix::from_diagonal_element(n, n, lambda / Complex::new(scale, 0.0));
        let svd = b.svd(false, true);
        let vt = svd.v_t.expect("requested");
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|i, j| svd.singular_values[*i].total_cmp(&svd.singular_values[*j]));
        let g = order
            .iter()
            .take(m)
            .filter(|i| svd.singular_values[**i] <= 1e-9)
            .count()
            .max(1);
        let chosen = &order[..g.min(order.len())];
        let worst = chosen
            .iter()
            .map(|i| svd.singular_values[*i])
            .fold(0.0, f64::max);
        let v = DMatrix::from_fn(n, chosen.len(), |r, c| vt[(chosen[c], r)].conj());
        (v, worst)
    };
    let (v, rv) = nullspace(a);
    let (w, rw) = nullspace(&a.transpose());
    let wtv = w.transpose() * &v;
    let invertible = v.ncols() == w.ncols() && {
        let sv = wtv.clone().svd(false, false).singular_values;
        let (lo, hi) = sv
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), s| (l.min(*s), h.max(*s)));
        lo > 1e-8 * hi
    };
    let shares = match wtv.try_inverse().filter(|_| invertible) {
        Some(inv) => {
            let p = &v * inv * w.transpose();
            (0..n).map(|k| p[(k, k)].norm()).collect()
        }
        None => (0..n)
            .map(|k| v.row(k).norm_squared() + w.row(k).norm_squared())
            .collect(),
    };
    (shares, rv.max(rw))
}

impl LinearModel {
    /// The eigenvalues of A, 1/s, sorted by natural frequency |lambda|, then
    /// by imaginary part.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let mut ev: Vec<Complex<f64>> = if self.a.nrows() == 0 {
            Vec::new()
        } else {
            self.a.complex_eigenvalues().iter().copied().collect()
        };
        ev.sort_by(|p, q| p.norm().total_cmp(&q.norm()).then(p.im.total_cmp(&q.im)));
        ev
    }

    /// The modes: one per real eigenvalue and one per complex-conjugate
    /// pair, in the order of [`eigenvalues`](Self::eigenvalues), each with
    /// its frequency, damping ratio and participation factors. Repeated
    /// eigenvalues are one mode with their multiplicity: all eigenvalues
    /// within `10 (eps ||A||)^(1/3)` of zero (integrators and rigid-body
    /// motions, whose Jordan blocks the Schur form splits by about that
    /// much), and non-zero ones within 1e-9 |lambda| of each other.
    pub fn modes(&self) -> Vec<Mode> {
        let n = self.a.nrows();
        let norm_a = self.a.norm().max(1e-300);
        // Eigenvalues this close to the real axis are taken as real (the
        // Schur form resolves them to about eps ||A||).
        let tol = 1e-9 * norm_a.max(1.0);
        let zero_tol = 10.0 * (f64::EPSILON * norm_a.max(1.0)).cbrt();
        let at = self.a.transpose();
        // Clusters of (nearly) equal eigenvalues: (representative, size).
        let mut clusters: Vec<(Complex<f64>, usize)> = Vec::new();
        for lambda in self.eigenvalues() {
            let lambda = if lambda.norm() <= zero_tol {
                Complex::new(0.0, 0.0)
            } else if lambda.im.abs() <= tol {
                Complex::new(lambda.re, 0.0)
            } else {
                lambda
            };
            let near = |c: &Complex<f64>| {
                (c - lambda).norm() <= 1e-9 * lambda.norm()
                    || (c.norm() == 0.0 && lambda.norm() == 0.0)
            };
            match clusters.iter_mut().find(|(c, _)| near(c)) {
                Some(c) => c.1 += 1,
                None => clusters.push((lambda, 1)),
            }
        }
        let mut out = Vec::new();
        for (lambda, mult) in clusters {
            if lambda.im < 0.0 {
                continue; // the conjugate of a pair already reported
            }
            let (raw, residual) = if mult == 1 {
                let v = inverse_iteration(&self.a, lambda);
                let w = inverse_iteration(&at, lambda);
                let ac: DMatrix<Complex<f64>> = self.a.map(|x| Complex::new(x, 0.0));
                let r = &ac * &v - &v * lambda;
                let residual = r.norm() / (norm_a * v.norm().max(1e-300));
                (
                    (0..n).map(|k| (v[k] * w[k]).norm()).collect::<Vec<f64>>(),
                    residual,
                )
            } else {
                invariant_subspace_shares(&self.a, lambda, mult)
            };
            let mut share: Vec<(usize, f64)> = raw.into_iter().enumerate().collect();
            let total: f64 = share.iter().map(|(_, s)| s).sum();
            if total > 0.0 && total.is_finite() {
                for s in &mut share {
                    s.1 /= total;
                }
            }
            share.sort_by(|p, q| q.1.total_cmp(&p.1).then(p.0.cmp(&q.0)));
            let top = share.first().map_or(0.0, |s| s.1);
            let dominant = share
                .iter()
                .filter(|(_, s)| *s >= 0.25 * top && *s > 0.0)
                .take(8)
                .map(|(k, _)| *k)
                .collect();
            let mag = lambda.norm();
            out.push(Mode {
                eigenvalue: lambda,
                multiplicity: mult,
                frequency_hz: mag / (2.0 * PI),
                damped_frequency_hz: lambda.im.abs() / (2.0 * PI),
                damping_ratio: if mag == 0.0 {
                    None
                } else {
                    Some(-lambda.re / mag)
                },
                participation: share,
                dominant,
                residual,
            });
        }
        out
    }

    /// The frequency response G(j 2 pi f) = C_i (j 2 pi f I - A)^-1 B_j +
    /// D_ij of input `input` to output `output` at each frequency (Hz).
    pub fn frequency_response(
        &self,
        input: usize,
        output: usize,
        freqs_hz: &[f64],
    ) -> Result<Vec<Complex<f64>>, LinearizeError> {
        if input >= self.inputs.len() {
            return Err(LinearizeError::NoSuchSignal {
                what: "input",
                index: input,
                count: self.inputs.len(),
            });
        }
        if output >= self.outputs.len() {
            return Err(LinearizeError::NoSuchSignal {
                what: "output",
                index: output,
                count: self.outputs.len(),
            });
        }
        let n = self.a.nrows();
        let ac: DMatrix<Complex<f64>> = self.a.map(|x| Complex::new(x, 0.0));
        let b: DVector<Complex<f64>> = self.b.column(input).map(|x| Complex::new(x, 0.0));
        let mut out = Vec::with_capacity(freqs_hz.len());
        for &f in freqs_hz {
            if !f.is_finite() || f < 0.0 {
                return Err(LinearizeError::BadFrequency(f));
            }
            let s = Complex::new(0.0, 2.0 * PI * f);
            let m = DMatrix::from_diagonal_element(n, n, s) - &ac;
            let z = if n == 0 {
                DVector::zeros(0)
            } else {
                m.lu().solve(&b).ok_or(LinearizeError::OnPole(f))?
            };
            let mut g = Complex::new(self.d[(output, input)], 0.0);
            for k in 0..n {
                g += z[k] * self.c[(output, k)];
            }
            if !(g.re.is_finite() && g.im.is_finite()) {
                return Err(LinearizeError::OnPole(f));
            }
            out.push(g);
        }
        Ok(out)
    }

    /// `n` frequencies spaced evenly on a log scale from `lo` to `hi`, Hz.
    pub fn log_frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        if n <= 1 {
            return vec![lo];
        }
        let (a, b) = (lo.log10(), hi.log10());
        (0..n)
            .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
            .collect()
    }

    /// A frequency range that spans the model's modes: a decade below the
    /// slowest non-zero natural frequency to a decade above the fastest,
    /// within [1e-3, 1e5] Hz (0.01 to 100 Hz for a model with no modes).
    pub fn default_frequency_range(&self) -> (f64, f64) {
        let tol = 1e-9 * self.a.norm().max(1.0);
        let f: Vec<f64> = self
            .eigenvalues()
            .iter()
            .filter(|l| l.norm() > tol)
            .map(|l| l.norm() / (2.0 * PI))
            .collect();
        if f.is_empty() {
            return (0.01, 100.0);
        }
        let lo = f.iter().copied().fold(f64::INFINITY, f64::min) / 10.0;
        let hi = f.iter().copied().fold(0.0, f64::max) * 10.0;
        (
            lo.clamp(1e-3, 1e5),
            hi.clamp(1e-3, 1e5).max(lo.clamp(1e-3, 1e5) * 10.0),
        )
    }
}

/// Unwraps a sequence of phases (degrees) so successive values differ by
/// less than 180 degrees.
pub fn unwrap_degrees(phases: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(phases.len());
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for &p in phases {
        if let Some(q) = prev {
            let d = p + offset - q;
            offset -= 360.0 * (d / 360.0).round();
        }
        let v = p + offset;
        out.push(v);
        prev = Some(v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lm(a: DMatrix<f64>) -> LinearModel {
        let n = a.nrows();
        let names = (0..n)
            .map(|i| SignalInfo {
                name: format!("x{i}"),
                unit: String::new(),
            })
            .collect();
        LinearModel {
            states: names,
            inputs: vec![SignalInfo {
                name: "u".into(),
                unit: String::new(),
            }],
            outputs: vec![SignalInfo {
                name: "y".into(),
                unit: String::new(),
            }],
            t0: 0.0,
            x0: vec![0.0; n],
            u0: vec![0.0],
            dx0: vec![0.0; n],
            y0: vec![0.0],
            b: DMatrix::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 }),
            c: DMatrix::from_fn(1, n, |_, j| if j == 0 { 1.0 } else { 0.0 }),
            d: DMatrix::zeros(1, 1),
            a,
        }
    }

    #[test]
    fn modes_of_a_block_diagonal_system_name_their_block() {
        // An oscillator (wn = 3, zeta = 0.2) in x0, x1 and a real pole -7 in x2.
        let (wn, z) = (3.0, 0.2);
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[0.0, 1.0, 0.0, -wn * wn, -2.0 * z * wn, 0.0, 0.0, 0.0, -7.0],
        );
        let modes = lm(a).modes();
        assert_eq!(modes.len(), 2);
        let osc = modes.iter().find(|m| m.eigenvalue.im > 0.0).unwrap();
        assert!((osc.frequency_hz - wn / (2.0 * PI)).abs() < 1e-12);
        assert!((osc.damping_ratio.unwrap() - z).abs() < 1e-12);
        let mut dom = osc.dominant.clone();
        dom.sort();
        assert_eq!(dom, [0, 1]);
        assert!(osc.residual < 1e-12, "{}", osc.residual);
        let real = modes.iter().find(|m| m.eigenvalue.im == 0.0).unwrap();
        assert_eq!(real.dominant, [2]);
        assert!((real.damping_ratio.unwrap() - 1.0).abs() < 1e-15);
        assert!((real.participation[0].1 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn first_order_lag_response_is_the_closed_form() {
        // x' = -a x + u, y = x: G = 1 / (j w + a).
        let a = 4.0;
        let m = lm(DMatrix::from_element(1, 1, -a));
        let f = [0.0, 0.1, 1.0, 10.0];
        let g = m.frequency_response(0, 0, &f).unwrap();
        for (fi, gi) in f.iter().zip(&g) {
            let want = Complex::new(1.0, 0.0) / Complex::new(a, 2.0 * PI * fi);
            assert!((gi - want).norm() < 1e-14, "{fi}: {gi} vs {want}");
        }
        assert!(m.frequency_response(1, 0, &f).is_err());
        assert!(m.frequency_response(0, 0, &[f64::NAN]).is_err());
    }

    #[test]
    fn integrator_has_no_damping_ratio_and_a_pole_at_zero() {
        let m = lm(DMatrix::from_element(1, 1, 0.0));
        let modes = m.modes();
        assert_eq!(modes[0].damping_ratio, None);
        assert_eq!(
            m.frequency_response(0, 0, &[0.0]),
            Err(LinearizeError::OnPole(0.0))
        );
    }

    #[test]
    fn phase_unwrapping_removes_jumps() {
        let u = unwrap_degrees(&[170.0, -175.0, -160.0, 178.0]);
        assert_eq!(u, [170.0, 185.0, 200.0, 178.0]);
    }
}
