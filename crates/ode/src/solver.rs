//! Step-by-step integration with dense output.

use crate::{
    AnyIntegrator, Integrator, IntegratorError, IntegratorSettings, IntegratorStats, OdeSystem,
};

/// A solver that advances one accepted step at a time and interpolates
/// within the last step.
///
/// [`Solver::step`] takes one step of the chosen method (RK4: one step of
/// at most `settings.step`; the adaptive methods: trials until one is
/// accepted, with the same step-size control as
/// [`Integrator::integrate`]), never past the given end time.
/// [`Solver::interpolate`] gives the state anywhere in the last step by
/// cubic Hermite interpolation between its end points and their
/// derivatives (third-order accurate, continuous with continuous first
/// derivative across steps); each step costs one evaluation of `f` more
/// than the method itself for it. Stepping a system to `t1` with
/// `step(sys, t1)` repeatedly gives the same states, bit for bit, as one
/// call of `integrate(sys, t0, t1, x)`.
///
/// ```
/// use bondsim_ode::{IntegratorKind, IntegratorSettings, OdeSystem, Solver};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
/// }
/// let settings = IntegratorSettings { kind: IntegratorKind::Dopri5, rtol: 1e-9, ..Default::default() };
/// let mut solver = Solver::new(&settings, 0.0, &[1.0]).unwrap();
/// let mut x = [0.0];
/// while solver.t() < 2.0 {
///     solver.step(&mut Decay, 2.0).unwrap();
///     let (a, b) = solver.last_step();
///     solver.interpolate(0.5 * (a + b), &mut x).unwrap();
///     assert!((x[0] - (-0.5 * (a + b)).exp()).abs() < 1e-6);
/// }
/// assert_eq!(solver.t(), 2.0);
/// assert!((solver.state()[0] - (-2.0f64).exp()).abs() < 1e-8);
/// ```
#[derive(Debug, Clone)]
pub struct Solver {
    method: AnyIntegrator,
    t: f64,
    x: Vec<f64>,
    /// `f(t, x)`, valid when `has_f`.
    f: Vec<f64>,
    has_f: bool,
    t_prev: f64,
    x_prev: Vec<f64>,
    f_prev: Vec<f64>,
    /// The state was set since the last step (the method restarts).
    fresh: bool,
    dense_evals: u64,
}

impl Solver {
    /// A solver for `x' = f(t, x)` from `(t0, x0)` with the method and
    /// settings of `settings`.
    pub fn new(
        settings: &IntegratorSettings,
        t0: f64,
        x0: &[f64],
    ) -> Result<Self, IntegratorError> {
        let method = AnyIntegrator::new(settings, x0.len())?;
        if !t0.is_finite() {
            return Err(IntegratorError::InvalidInterval { t0, t1: t0 });
        }
        let n = x0.len();
        Ok(Self {
            method,
            t: t0,
            x: x0.to_vec(),
            f: vec![0.0; n],
            has_f: false,
            t_prev: t0,
            x_prev: x0.to_vec(),
            f_prev: vec![0.0; n],
            fresh: true,
            dense_evals: 0,
        })
    }

    /// The current time \[s\].
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Restarts from `(t, x)` (after an input jump, say): the next step
    /// starts afresh and there is no last step to interpolate in.
    pub fn set_state(&mut self, t: f64, x: &[f64]) -> Result<(), IntegratorError> {
        if x.len() != self.x.len() {
            return Err(IntegratorError::DimensionMismatch {
                expected: self.x.len(),
                found: x.len(),
            });
        }
        if !t.is_finite() {
            return Err(IntegratorError::InvalidInterval { t0: t, t1: t });
        }
        self.t = t;
        self.t_prev = t;
        self.x.copy_from_slice(x);
        self.x_prev.copy_from_slice(x);
        self.has_f = false;
        self.fresh = true;
        Ok(())
    }

    /// The interval `(start, end)` of the last step; `(t, t)` before the
    /// first.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_prev, self.t)
    }

    /// Takes one accepted step toward `t_end` (never past it) and returns
    /// the time reached; `t_end <= t` does nothing.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t_end: f64,
    ) -> Result<f64, IntegratorError> {
        if sys.dim() != self.x.len() {
            return Err(IntegratorError::DimensionMismatch {
                expected: self.x.len(),
                found: sys.dim(),
            });
        }
        if !t_end.is_finite() {
            return Err(IntegratorError::InvalidInterval {
                t0: self.t,
                t1: t_end,
            });
        }
        if t_end <= self.t {
            return Ok(self.t);
        }
        if !self.has_f {
            sys.rhs(self.t, &self.x, &mut self.f);
            self.dense_evals += 1;
        }
        self.t_prev = self.t;
        self.x_prev.copy_from_slice(&self.x);
        std::mem::swap(&mut self.f_prev, &mut self.f);
        self.has_f = false;
        let t = self
            .method
            .step_toward(sys, self.t, t_end, &mut self.x, self.fresh)?;
        self.fresh = false;
        self.t = t;
        if self.x.iter().any(|v| !v.is_finite()) {
            return Err(IntegratorError::NonFinite { t });
        }
        sys.rhs(t, &self.x, &mut self.f);
        self.dense_evals += 1;
        self.has_f = true;
        Ok(t)
    }

    /// The state at `t` within the last step ([`Solver::last_step`]),
    /// written to `out`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), IntegratorError> {
        if out.len() != self.x.len() {
            return Err(IntegratorError::DimensionMismatch {
                expected: self.x.len(),
                found: out.len(),
            });
        }
        let (a, b) = (self.t_prev, self.t);
        let slack = 1e-12 * a.abs().max(b.abs()).max(1.0);
        if !(t >= a - slack && t <= b + slack) {
            return Err(IntegratorError::OutsideStep {
                t,
                start: a,
                end: b,
            });
        }
        let h = b - a;
        if h <= 0.0 {
            out.copy_from_slice(&self.x);
            return Ok(());
        }
        let s = ((t - a) / h).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let ends = self
            .x_prev
            .iter()
            .zip(&self.f_prev)
            .zip(&self.x)
            .zip(&self.f);
        for (o, (((x0, f0), x1), f1)) in out.iter_mut().zip(ends) {
            *o = h00 * x0 + h10 * h * f0 + h01 * x1 + h11 * h * f1;
        }
        Ok(())
    }

    /// The method's work ([`Solver::dense_evaluations`] not included).
    pub fn stats(&self) -> IntegratorStats {
        self.method.stats()
    }

    /// Evaluations of `f` made for dense output (one per step, one more
    /// after each restart).
    pub fn dense_evaluations(&self) -> u64 {
        self.dense_evals
    }
}
