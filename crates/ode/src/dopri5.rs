//! Adaptive Dormand-Prince 5(4).

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::adaptive::{self, Control, Embedded};
use crate::{
    Integrator, IntegratorError, IntegratorSettings, IntegratorStats, OdeSystem, check_call,
    error_norm,
};

// Dormand & Prince (1980) coefficients, as in Hairer, Norsett & Wanner,
// "Solving ODEs I", table 5.2.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Difference between the 5th- and 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Adaptive explicit Dormand-Prince 5(4) with local extrapolation (the
/// 5th-order solution is propagated) and the standard error control
/// `h_new = h * clamp(0.9 * err^(-1/5), 0.2, 5)`, where `err` is the RMS of
/// the error estimate scaled by `atol + rtol * |x|`. Allocation-free after
/// construction.
///
/// ```
/// use bondsim_ode::{Dopri5, Integrator, IntegratorSettings, OdeSystem};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
/// }
/// let settings = IntegratorSettings { rtol: 1e-9, atol: 1e-12, ..Default::default() };
/// let mut dp = Dopri5::new(1, &settings).unwrap();
/// let mut x = [1.0];
/// dp.integrate(&mut Decay, 0.0, 2.0, &mut x).unwrap();
/// assert!((x[0] - (-2.0f64).exp()).abs() < 1e-8);
/// ```
#[derive(Debug, Clone)]
pub struct Dopri5 {
    control: Control,
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    tmp: Vec<f64>,
    err: Vec<f64>,
}

impl Dopri5 {
    /// A Dormand-Prince integrator for `dim` states; uses `step` (first
    /// trial step), `rtol`, `atol`, `max_step` and `max_steps` of
    /// `settings` (see [`IntegratorSettings`]).
    pub fn new(dim: usize, settings: &IntegratorSettings) -> Result<Self, IntegratorError> {
        settings.validate()?;
        Ok(Self {
            control: Control::new(settings),
            k: std::array::from_fn(|_| vec![0.0; dim]),
            y1: vec![0.0; dim],
            tmp: vec![0.0; dim],
            err: vec![0.0; dim],
        })
    }

    /// Takes one step of size `h` from `(t, x)` without error control:
    /// writes the 5th-order result into `x` and returns the scaled error
    /// norm of the step (1 = at tolerance). Used to measure the order; the
    /// adaptive loop uses the same code.
    pub fn single_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<f64, IntegratorError> {
        check_call(self.y1.len(), sys.dim(), x.len(), t, t + h)?;
        sys.rhs(t, x, &mut self.k[0]);
        self.control.stats.rhs_evals += 1;
        let e = self.stages(sys, t, h, x);
        x.copy_from_slice(&self.y1);
        self.control.stats.accepted += 1;
        Ok(e)
    }

    /// Computes stages 2..7 from `k\[0\] = f(t, x)`; result in `y1`, returns
    /// the error norm (infinite when the trial produced NaN or inf).
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, x: &[f64]) -> f64 {
        let n = x.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let tmp = &mut self.tmp;
        for i in 0..n {
            tmp[i] = x[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, tmp, k2);
        for i in 0..n {
            tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, tmp, k3);
        for i in 0..n {
            tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, tmp, k4);
        for i in 0..n {
            tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, tmp, k5);
        for i in 0..n {
            tmp[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, tmp, k6);
        for i in 0..n {
            self.y1[i] =
                x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        sys.rhs(t + h, &self.y1, k7);
        self.control.stats.rhs_evals += 6;
        for i in 0..n {
            self.err[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        let e = error_norm(&self.err, x, &self.y1, self.control.rtol, self.control.atol);
        if e.is_finite() && self.y1.iter().all(|v| v.is_finite()) {
            e
        } else {
            f64::INFINITY
        }
    }
}

impl Embedded for Dopri5 {
    const EXPONENT: f64 = 0.2;

    fn dim(&self) -> usize {
        self.y1.len()
    }

    fn control(&mut self) -> &mut Control {
        &mut self.control
    }

    /// `k[0] = f(t, x)`, evaluated afresh: after an accepted step it is
    /// carried over from the last stage (FSAL) instead.
    fn begin<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, x: &[f64]) {
        sys.rhs(t, x, &mut self.k[0]);
        self.control.stats.rhs_evals += 1;
    }

    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        _t_end: f64,
        h: f64,
        x: &[f64],
    ) -> Result<f64, IntegratorError> {
        Ok(self.stages(sys, t, h, x))
    }

    fn accept(&mut self, x: &mut [f64]) {
        x.copy_from_slice(&self.y1);
        let (a, b) = self.k.split_at_mut(6);
        a[0].copy_from_slice(&b[0]);
    }
}

impl Integrator for Dopri5 {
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

impl Dopri5 {
    /// One accepted step from `(t, x)` toward `t_end` (never past it);
    /// returns the time reached. `fresh`: `x` was set or changed since the
    /// last step, so `f(t, x)` is evaluated anew.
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
