//! Linearly implicit Rosenbrock method ROS34PW2 for stiff systems.

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]
// Coefficients as published, to the digits given.
#![allow(clippy::excessive_precision)]

use super::{
    DenseLu, Integrator, IntegratorError, IntegratorSettings, IntegratorStats, Matrix, OdeSystem,
    check_call, error_norm, step_after_accept, step_after_reject,
};

// ROS34PW2 (Rang & Angermann, BIT 45, 2005): 4 stages, order 3, embedded
// order 2, stiffly accurate and L-stable. Standard (untransformed) form of
// Hairer & Wanner, "Solving ODEs II", eq. IV.7.4:
//   (I - h g J) k_i = h f(t + c_i h, x + sum_j a_ij k_j)
//                     + h J sum_j g_ij k_j + (g + sum_j g_ij) h^2 f_t
//   x_new = x + sum_i b_i k_i,   error = sum_i (b_i - bh_i) k_i.
const G: f64 = 4.358_665_215_084_590e-1;
const C: [f64; 4] = [0.0, 8.717_330_430_169_180e-1, 7.315_799_577_888_524e-1, 1.0];
const A: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_180e-1, 0.0, 0.0],
    [8.445_706_001_536_942e-1, -1.129_906_423_648_418e-1, 0.0],
    [0.0, 0.0, 1.0],
];
const GAM: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_180e-1, 0.0, 0.0],
    [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, 0.0],
    [
        2.421_238_070_609_535e-1,
        -1.223_250_583_904_515,
        5.452_602_553_351_021e-1,
    ],
];
const B: [f64; 4] = [
    2.421_238_070_609_535e-1,
    -1.223_250_583_904_515,
    1.545_260_255_335_102,
    4.358_665_215_084_590e-1,
];
const BH: [f64; 4] = [
    3.781_090_314_581_937e-1,
    -9.604_229_221_242_318e-2,
    0.5,
    2.179_332_607_542_295e-1,
];

/// Adaptive ROS34PW2 with a finite-difference Jacobian and a dense LU.
///
/// Each step evaluates the Jacobian `J = df/dx` by forward differences
/// (`dim` extra right-hand-side evaluations, increment
/// `sqrt(eps * max(1e-5, |x_j|))`) and `df/dt` likewise, factorises
/// `I - h gamma J` and solves four linear systems. A rejected step reuses
/// the Jacobian with a smaller `h`. Error control as in [`super::Dopri5`]
/// with exponent `1/3`. Allocation-free after construction.
///
/// ```
/// use bondsim_ode::{Integrator, IntegratorSettings, OdeSystem, Ros34pw2};
/// // A stiff linear decay, x' = -1e6 (x - 1): an explicit method needs
/// // about a million steps, this takes a few dozen.
/// struct Stiff;
/// impl OdeSystem for Stiff {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -1e6 * (x[0] - 1.0); }
/// }
/// let mut ros = Ros34pw2::new(1, &IntegratorSettings::default()).unwrap();
/// let mut x = [0.0];
/// ros.integrate(&mut Stiff, 0.0, 1.0, &mut x).unwrap();
/// assert!((x[0] - 1.0).abs() < 1e-6);
/// assert!(ros.stats().accepted < 200);
/// ```
#[derive(Debug, Clone)]
pub struct Ros34pw2 {
    rtol: f64,
    atol: f64,
    h_init: f64,
    max_step: f64,
    max_steps: usize,
    h_next: Option<f64>,
    jac: Matrix,
    lu: DenseLu,
    f0: Vec<f64>,
    ft: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    gsum: Vec<f64>,
    ftmp: Vec<f64>,
    y1: Vec<f64>,
    err: Vec<f64>,
    stats: IntegratorStats,
}

impl Ros34pw2 {
    /// A ROS34PW2 integrator for `dim` states; uses `step` (first trial
    /// step), `rtol`, `atol`, `max_step` and `max_steps` of `settings`.
    pub fn new(dim: usize, settings: &IntegratorSettings) -> Result<Self, IntegratorError> {
        settings.validate()?;
        Ok(Self {
            rtol: settings.rtol,
            atol: settings.atol,
            h_init: settings.step,
            max_step: settings.max_step,
            max_steps: settings.max_steps,
            h_next: None,
            jac: Matrix::zeros(dim),
            lu: DenseLu::new(dim),
            f0: vec![0.0; dim],
            ft: vec![0.0; dim],
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
            gsum: vec![0.0; dim],
            ftmp: vec![0.0; dim],
            y1: vec![0.0; dim],
            err: vec![0.0; dim],
            stats: IntegratorStats::default(),
        })
    }

    /// Evaluates `f0 = f(t, x)`, the Jacobian and `df/dt` at `(t, x)`;
    /// `t_max` bounds the time increment so `f` is never evaluated past it.
    fn linearise<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, t_max: f64, x: &[f64]) {
        let n = x.len();
        sys.rhs(t, x, &mut self.f0);
        self.tmp.copy_from_slice(x);
        for j in 0..n {
            let xj = x[j];
            let d = (f64::EPSILON * xj.abs().max(1e-5)).sqrt();
            self.tmp[j] = xj + d;
            let d = self.tmp[j] - xj; // the increment actually represented
            sys.rhs(t, &self.tmp, &mut self.ftmp);
            for i in 0..n {
                self.jac[(i, j)] = (self.ftmp[i] - self.f0[i]) / d;
            }
            self.tmp[j] = xj;
        }
        // Forward difference in time, backward if that would pass t_max.
        let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
        let ta = if t + dt <= t_max { t + dt } else { t - dt };
        let dt = ta - t;
        sys.rhs(ta, x, &mut self.ftmp);
        for i in 0..n {
            self.ft[i] = (self.ftmp[i] - self.f0[i]) / dt;
        }
        self.stats.rhs_evals += n as u64 + 2;
        self.stats.jacobians += 1;
    }

    /// One trial step of size `h` from the linearisation at `(t, x)`;
    /// result in `y1`, returns the error norm (infinite if non-finite).
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &[f64],
    ) -> Result<f64, IntegratorError> {
        let n = x.len();
        {
            let m = self.lu.matrix_mut();
            for j in 0..n {
                for i in 0..n {
                    m[(i, j)] = -h * G * self.jac[(i, j)];
                }
                m[(j, j)] += 1.0;
            }
        }
        if !self.lu.factorize() {
            return Err(IntegratorError::Singular { t });
        }
        for s in 0..4 {
            // Stage argument and the sum of g_ij k_j.
            let mut gamma_s = G;
            for i in 0..n {
                self.tmp[i] = x[i];
                self.gsum[i] = 0.0;
            }
            for j in 0..s {
                let (a, g) = (A[s][j], GAM[s][j]);
                gamma_s += g;
                let kj = &self.k[j];
                for i in 0..n {
                    self.tmp[i] += a * kj[i];
                    self.gsum[i] += g * kj[i];
                }
            }
            if s == 0 {
                self.ftmp.copy_from_slice(&self.f0);
            } else {
                sys.rhs(t + C[s] * h, &self.tmp, &mut self.ftmp);
                self.stats.rhs_evals += 1;
            }
            let ks = &mut self.k[s];
            for i in 0..n {
                let mut jg = 0.0;
                if s > 0 {
                    for j in 0..n {
                        jg += self.jac[(i, j)] * self.gsum[j];
                    }
                }
                ks[i] = h * (self.ftmp[i] + jg) + gamma_s * h * h * self.ft[i];
            }
            self.lu.solve_in_place(ks);
        }
        for i in 0..n {
            let mut y = x[i];
            let mut e = 0.0;
            for s in 0..4 {
                y += B[s] * self.k[s][i];
                e += (B[s] - BH[s]) * self.k[s][i];
            }
            self.y1[i] = y;
            self.err[i] = e;
        }
        let e = error_norm(&self.err, x, &self.y1, self.rtol, self.atol);
        Ok(if e.is_finite() && self.y1.iter().all(|v| v.is_finite()) {
            e
        } else {
            f64::INFINITY
        })
    }

    /// Takes one step of size `h` from `(t, x)` without error control and
    /// returns the scaled error norm. Used to measure the order.
    pub fn single_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<f64, IntegratorError> {
        check_call(self.y1.len(), sys.dim(), x.len(), t, t + h)?;
        self.linearise(sys, t, t + h, x);
        let e = self.trial(sys, t, h, x)?;
        x.copy_from_slice(&self.y1);
        self.stats.accepted += 1;
        Ok(e)
    }
}

impl Integrator for Ros34pw2 {
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), IntegratorError> {
        check_call(self.y1.len(), sys.dim(), x.len(), t0, t1)?;
        let mut t = t0;
        let mut h = self.h_next.unwrap_or(self.h_init).min(self.max_step);
        let mut steps = 0usize;
        let mut fresh = false; // linearisation valid at the current (t, x)
        while t < t1 {
            if steps >= self.max_steps {
                return Err(IntegratorError::MaxStepsExceeded {
                    max_steps: self.max_steps,
                    t0,
                    t1,
                    t,
                });
            }
            steps += 1;
            if !fresh {
                self.linearise(sys, t, t1, x);
                fresh = true;
            }
            let remaining = t1 - t;
            let last = h >= remaining * 0.99;
            let h_try = if last { remaining } else { h };
            let e = self.trial(sys, t, h_try, x)?;
            if e <= 1.0 {
                t = if last { t1 } else { t + h_try };
                x.copy_from_slice(&self.y1);
                fresh = false;
                self.stats.accepted += 1;
                h = step_after_accept(h, h_try, e, 1.0 / 3.0, self.max_step, last);
            } else {
                self.stats.rejected += 1;
                h = step_after_reject(t, h_try, e, 1.0 / 3.0)?;
            }
        }
        self.h_next = Some(h);
        Ok(())
    }

    fn stats(&self) -> IntegratorStats {
        self.stats
    }

    fn reset(&mut self) {
        self.stats = IntegratorStats::default();
        self.h_next = None;
    }
}
