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
        // The stage combinations element by element, as zipped slices: no
        // bounds check per element, so the compiler can use both lanes of
        // an SSE register; each element's arithmetic is the same as
        // `x[i] + (0.5 h) k[i]` written out, so the results are the same
        // to the bit.
        fn stage(tmp: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
            for ((o, &xi), &ki) in tmp.iter_mut().zip(x).zip(k) {
                *o = xi + a * ki;
            }
        }
        let half = 0.5 * h;
        sys.rhs(t, x, &mut self.k1);
        stage(&mut self.tmp, x, half, &self.k1);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2);
        stage(&mut self.tmp, x, half, &self.k2);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3);
        stage(&mut self.tmp, x, h, &self.k3);
        sys.rhs(t + h, &self.tmp, &mut self.k4);
        let sixth = h / 6.0;
        let ks = self.k1.iter().zip(&self.k2).zip(&self.k3).zip(&self.k4);
        for (xi, (((&k1, &k2), &k3), &k4)) in x.iter_mut().zip(ks) {
            *xi += sixth * (k1 + 2.0 * (k2 + k3) + k4);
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
