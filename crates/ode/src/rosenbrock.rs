//! Linearly implicit Rosenbrock method ROS34PW2 for stiff systems.

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]
// Coefficients as published, to the digits given.
#![allow(clippy::excessive_precision)]

use crate::adaptive::{self, Control, Embedded};
use crate::{
    DenseLu, Integrator, IntegratorError, IntegratorSettings, IntegratorStats, Matrix, OdeSystem,
    check_call, error_norm,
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
    control: Control,
    /// The linearisation is valid at the current `(t, x)`.
    fresh: bool,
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
}

impl Ros34pw2 {
    /// A ROS34PW2 integrator for `dim` states; uses `step` (first trial
    /// step), `rtol`, `atol`, `max_step` and `max_steps` of `settings`.
    pub fn new(dim: usize, settings: &IntegratorSettings) -> Result<Self, IntegratorError> {
        settings.validate()?;
        Ok(Self {
            control: Control::new(settings),
            fresh: false,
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
        self.control.stats.rhs_evals += n as u64 + 2;
        self.control.stats.jacobians += 1;
    }

    /// One trial step of size `h` from the linearisation at `(t, x)`;
    /// result in `y1`, returns the error norm (infinite if non-finite).
    fn stages<S: OdeSystem + ?Sized>(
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
                self.control.stats.rhs_evals += 1;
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
        let e = error_norm(&self.err, x, &self.y1, self.control.rtol, self.control.atol);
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
        let e = self.stages(sys, t, h, x)?;
        x.copy_from_slice(&self.y1);
        self.control.stats.accepted += 1;
        Ok(e)
    }
}

impl Embedded for Ros34pw2 {
    const EXPONENT: f64 = 1.0 / 3.0;

    fn dim(&self) -> usize {
        self.y1.len()
    }

    fn control(&mut self) -> &mut Control {
        &mut self.control
    }

    fn begin<S: OdeSystem + ?Sized>(&mut self, _sys: &mut S, _t: f64, _x: &[f64]) {
        self.fresh = false;
    }

    /// Linearises at `(t, x)` first unless that was done for an earlier,
    /// rejected trial from the same point.
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        h: f64,
        x: &[f64],
    ) -> Result<f64, IntegratorError> {
        if !self.fresh {
            self.linearise(sys, t, t_end, x);
            self.fresh = true;
        }
        self.stages(sys, t, h, x)
    }

    fn accept(&mut self, x: &mut [f64]) {
        x.copy_from_slice(&self.y1);
        self.fresh = false;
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
        adaptive::integrate(self, sys, t0, t1, x)
    }

    fn stats(&self) -> IntegratorStats {
        self.control.stats
    }

    fn reset(&mut self) {
        self.control.reset();
    }
}

impl Ros34pw2 {
    /// One accepted step from `(t, x)` toward `t_end` (never past it);
    /// returns the time reached.
    pub(crate) fn step_toward<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        x: &mut [f64],
        fresh: bool,
    ) -> Result<f64, IntegratorError> {
        adaptive::step(self, sys, t, t_end, x, fresh)
    }
}
