//! Classical fixed-step fourth-order Runge-Kutta.

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{Integrator, IntegratorError, IntegratorStats, OdeSystem, check_call};
use crate::error::positive;

/// Fixed-step RK4; allocation-free after construction.
///
/// Each call splits `\[t0, t1\]` into `n = ceil((t1 - t0) / step)` equal steps
/// (a tolerance of 1e-9 steps avoids an extra sliver step from rounding), so
/// it lands on `t1` exactly and no step is longer than `step`.
///
/// ```
/// use bondsim_ode::{Integrator, OdeSystem, Rk4};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
/// }
/// let mut rk4 = Rk4::new(1, 0.01).unwrap();
/// let mut x = [1.0];
/// rk4.integrate(&mut Decay, 0.0, 1.0, &mut x).unwrap();
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Rk4 {
    step: f64,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    stats: IntegratorStats,
}

impl Rk4 {
    /// An RK4 integrator for `dim` states with largest step `step` \[s\]
    /// (finite, > 0). Too large a step loses accuracy or stability; the
    /// cost grows as `1 / step`.
    pub fn new(dim: usize, step: f64) -> Result<Self, IntegratorError> {
        positive("step", step)?;
        Ok(Self {
            step,
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
            stats: IntegratorStats::default(),
        })
    }

    /// The largest step \[s\].
    pub fn step(&self) -> f64 {
        self.step
    }

    fn one_step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, x: &mut [f64]) {
        let n = x.len();
        sys.rhs(t, x, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4);
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        self.stats.accepted += 1;
        self.stats.rhs_evals += 4;
    }
}

impl Rk4 {
    /// One step from `(t, x)` toward `t_end`: of the full step, or of what
    /// is left when that is less than 1.01 steps (so no sliver remains).
    pub(crate) fn step_toward<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        x: &mut [f64],
    ) -> Result<f64, IntegratorError> {
        check_call(self.k1.len(), sys.dim(), x.len(), t, t_end)?;
        let remaining = t_end - t;
        if remaining <= 0.0 {
            return Ok(t);
        }
        let (h, t_next) = if remaining <= 1.01 * self.step {
            (remaining, t_end)
        } else {
            (self.step, t + self.step)
        };
        self.one_step(sys, t, h, x);
        if x.iter().all(|v| v.is_finite()) {
            Ok(t_next)
        } else {
            Err(IntegratorError::NonFinite { t: t_next })
        }
    }
}

impl Integrator for Rk4 {
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), IntegratorError> {
        check_call(self.k1.len(), sys.dim(), x.len(), t0, t1)?;
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        let n = ((span / self.step) - 1e-9).ceil().max(1.0) as u64;
        let nf = n as f64;
        let mut t = t0;
        for k in 1..=n {
            // Times from the step index, so rounding does not accumulate and
            // the last step ends on t1 exactly.
            let t_next = if k == n {
                t1
            } else {
                t0 + span * (k as f64) / nf
            };
            self.one_step(sys, t, t_next - t, x);
            t = t_next;
        }
        if x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(IntegratorError::NonFinite { t: t1 })
        }
    }

    fn stats(&self) -> IntegratorStats {
        self.stats
    }

    fn reset(&mut self) {
        self.stats = IntegratorStats::default();
    }
}
