//! Numerical integration of `x' = f(t, x)` from `t0` to `t1`.
//!
//! Three methods behind one trait, [`Integrator`] (and, chosen at run time,
//! [`AnyIntegrator`]); [`Solver`] steps any of them one accepted step at a
//! time with dense output (`interpolate(t)` within the last step):
//!
//! * [`Rk4`]: classical fixed-step Runge-Kutta of order 4;
//! * [`Dopri5`]: adaptive Dormand-Prince 5(4) with error control;
//! * [`Ros34pw2`]: the linearly implicit Rosenbrock method ROS34PW2 of
//!   order 3 (embedded order 2) with a finite-difference Jacobian, for
//!   stiff systems.
//!
//! Every method integrates from `t0` to `t1` *exactly*: the last step is
//! shortened to land on `t1`, and the right-hand side is never evaluated
//! past `t1`. The runner therefore integrates piecewise between controller
//! ticks, so a change of input at a tick is never stepped across. The
//! adaptive methods do not reuse a derivative from the previous call (no
//! FSAL carry-over), because the inputs may have changed at `t0`. The two
//! adaptive methods share one step-size driver (`adaptive.rs`): they differ
//! only in how a trial step and its error estimate are computed.
//!
//! This crate has no dependencies: it knows nothing but `f(t, x, dx)`.

mod adaptive;
mod dopri5;
mod lu;
mod rk4;
mod rosenbrock;
mod solver;

pub use dopri5::Dopri5;
pub use lu::DenseLu;
pub use rk4::Rk4;
pub use rosenbrock::Ros34pw2;
pub use solver::Solver;

mod error;
mod matrix;

pub use error::{IntegratorError, SettingError};
pub use matrix::Matrix;

use error::{positive, positive_or_inf};

/// A first-order system of ordinary differential equations.
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes `dx = f(t, x)`. Must not allocate; called many times per step.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
}

/// A method that advances an [`OdeSystem`] over an interval.
pub trait Integrator {
    /// Advances `x` from `t0` to exactly `t1` (`t1 >= t0`; `t1 == t0` is a
    /// no-op). On error `x` holds the last accepted state. `Ok` means every
    /// entry of `x` is finite (given a finite `x` to start from): a state
    /// that became NaN or infinite is [`IntegratorError::NonFinite`], so a
    /// caller needs no scan of its own.
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), IntegratorError>;

    /// Work done since construction or the last [`Integrator::reset`].
    fn stats(&self) -> IntegratorStats;

    /// Clears the statistics and any step size remembered between calls, so
    /// that a new run repeats an earlier one bit for bit.
    fn reset(&mut self);
}

/// Counters of the work an integrator did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegratorStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (adaptive methods only).
    pub rejected: u64,
    /// Right-hand-side evaluations, including those for Jacobians.
    pub rhs_evals: u64,
    /// Jacobian evaluations (implicit method only).
    pub jacobians: u64,
}

/// Smallest relative tolerance accepted: 50 times the double-precision
/// unit round-off. Below it no step size can meet the tolerance.
pub const MIN_RTOL: f64 = 1e-14;

/// Which method the runner uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegratorKind {
    /// [`Rk4`], fixed step.
    #[default]
    Rk4,
    /// [`Dopri5`], adaptive explicit.
    Dopri5,
    /// [`Ros34pw2`], adaptive linearly implicit (stiff).
    Implicit,
}

impl IntegratorKind {
    /// The names [`IntegratorKind::from_name`] accepts, in declaration order.
    pub const NAMES: &'static [&'static str] = &["rk4", "dopri5", "implicit"];

    /// The method called `name` (`rk4`, `dopri5` or `implicit`, as in
    /// scenario and run files and on the command line).
    ///
    /// ```
    /// use bondsim_ode::IntegratorKind;
    /// assert_eq!(IntegratorKind::from_name("dopri5"), Some(IntegratorKind::Dopri5));
    /// assert_eq!(IntegratorKind::from_name("euler"), None);
    /// assert_eq!(IntegratorKind::Implicit.name(), "implicit");
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rk4" => Some(Self::Rk4),
            "dopri5" => Some(Self::Dopri5),
            "implicit" => Some(Self::Implicit),
            _ => None,
        }
    }

    /// The name [`IntegratorKind::from_name`] reads back.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::Dopri5 => "dopri5",
            Self::Implicit => "implicit",
        }
    }
}

/// Settings shared by the methods; each uses those that apply to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorSettings {
    /// The method.
    pub kind: IntegratorKind,
    /// Step size \[s\]. For [`Rk4`] the fixed step (each interval is split
    /// into `ceil(len / step)` equal steps, so no step is longer). For the
    /// adaptive methods the first trial step. Default 1e-3 s. Too large:
    /// RK4 loses accuracy or goes unstable (stiff tyre and brake modes);
    /// too small: run time grows in proportion.
    pub step: f64,
    /// Relative tolerance of the adaptive methods \[-\]. Default 1e-6. Too
    /// large: visible errors; too small: many tiny steps.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods \[state units\]. Default
    /// 1e-8. Guards states near zero; too large hides small states' errors.
    pub atol: f64,
    /// Largest step of the adaptive methods \[s\]; `inf` for no limit.
    /// Default `inf` (intervals between controller ticks bound it anyway).
    pub max_step: f64,
    /// Most steps in one call to `integrate` (adaptive methods). Default
    /// 100 000. Too small: [`IntegratorError::MaxStepsExceeded`] on hard
    /// problems; too large: a failing run takes long to report.
    pub max_steps: usize,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        Self {
            kind: IntegratorKind::Rk4,
            step: 1e-3,
            rtol: 1e-6,
            atol: 1e-8,
            max_step: f64::INFINITY,
            max_steps: 100_000,
        }
    }
}

impl IntegratorSettings {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), SettingError> {
        positive("step", self.step)?;
        positive("rtol", self.rtol)?;
        if self.rtol < MIN_RTOL {
            return Err(SettingError::new(
                "rtol",
                "at least 1e-14 (double precision resolves about 2e-16 relative; a tighter tolerance cannot be met)",
                self.rtol,
            ));
        }
        positive("atol", self.atol)?;
        positive_or_inf("max_step", self.max_step)?;
        if self.max_steps == 0 {
            return Err(SettingError::new("max_steps", "an integer >= 1", 0));
        }
        Ok(())
    }
}

/// One of the three methods, chosen at run time.
#[derive(Debug, Clone)]
pub enum AnyIntegrator {
    /// Fixed-step RK4.
    Rk4(Rk4),
    /// Adaptive Dormand-Prince.
    Dopri5(Dopri5),
    /// Stiff Rosenbrock.
    Implicit(Ros34pw2),
}

impl AnyIntegrator {
    /// Builds the method `settings.kind` for a system of `dim` states.
    pub fn new(settings: &IntegratorSettings, dim: usize) -> Result<Self, IntegratorError> {
        settings.validate()?;
        Ok(match settings.kind {
            IntegratorKind::Rk4 => Self::Rk4(Rk4::new(dim, settings.step)?),
            IntegratorKind::Dopri5 => Self::Dopri5(Dopri5::new(dim, settings)?),
            IntegratorKind::Implicit => Self::Implicit(Ros34pw2::new(dim, settings)?),
        })
    }
}

impl AnyIntegrator {
    /// One accepted step from `(t, x)` toward `t_end`; `fresh`: `x` was
    /// set since the last step.
    pub(crate) fn step_toward<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        x: &mut [f64],
        fresh: bool,
    ) -> Result<f64, IntegratorError> {
        match self {
            Self::Rk4(i) => i.step_toward(sys, t, t_end, x),
            Self::Dopri5(i) => i.step_toward(sys, t, t_end, x, fresh),
            Self::Implicit(i) => i.step_toward(sys, t, t_end, x, fresh),
        }
    }
}

impl Integrator for AnyIntegrator {
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), IntegratorError> {
        match self {
            Self::Rk4(i) => i.integrate(sys, t0, t1, x),
            Self::Dopri5(i) => i.integrate(sys, t0, t1, x),
            Self::Implicit(i) => i.integrate(sys, t0, t1, x),
        }
    }

    fn stats(&self) -> IntegratorStats {
        match self {
            Self::Rk4(i) => i.stats(),
            Self::Dopri5(i) => i.stats(),
            Self::Implicit(i) => i.stats(),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Rk4(i) => i.reset(),
            Self::Dopri5(i) => i.reset(),
            Self::Implicit(i) => i.reset(),
        }
    }
}

/// Common argument checks.
pub(crate) fn check_call(
    expected: usize,
    sys_dim: usize,
    x_len: usize,
    t0: f64,
    t1: f64,
) -> Result<(), IntegratorError> {
    if sys_dim != expected {
        return Err(IntegratorError::DimensionMismatch {
            expected,
            found: sys_dim,
        });
    }
    if x_len != expected {
        return Err(IntegratorError::DimensionMismatch {
            expected,
            found: x_len,
        });
    }
    if !(t0.is_finite() && t1.is_finite()) || t1 < t0 {
        return Err(IntegratorError::InvalidInterval { t0, t1 });
    }
    Ok(())
}

/// Weighted RMS norm of `err` with scale `atol + rtol * max(|a|, |b|)`.
pub(crate) fn error_norm(err: &[f64], a: &[f64], b: &[f64], rtol: f64, atol: f64) -> f64 {
    let n = err.len().max(1) as f64;
    let mut sum = 0.0;
    for ((e, x0), x1) in err.iter().zip(a).zip(b) {
        let sc = atol + rtol * x0.abs().max(x1.abs());
        let r = e / sc;
        sum += r * r;
    }
    if sum.is_finite() {
        return (sum / n).sqrt();
    }
    // The squares overflowed (tolerances far tighter than the error, e.g.
    // atol = 1e-300): scale by the largest ratio, so a finite error stays
    // finite and is reported as a tolerance that cannot be met rather than
    // as a non-finite state.
    let ratios = err
        .iter()
        .zip(a)
        .zip(b)
        .map(|((e, x0), x1)| (e / (atol + rtol * x0.abs().max(x1.abs()))).abs());
    let m = ratios.clone().fold(0.0, f64::max);
    if !m.is_finite() {
        return f64::INFINITY;
    }
    let sum: f64 = ratios.map(|r| (r / m) * (r / m)).sum();
    m * (sum / n).sqrt()
}

/// Step-size safety factor of the adaptive methods.
const SAFETY: f64 = 0.9;
/// Largest step growth per step.
const FAC_MAX: f64 = 5.0;
/// Largest step shrink per step.
const FAC_MIN: f64 = 0.2;

/// The factor by which an adaptive method scales its step after a trial
/// with scaled error `e`: `clamp(0.9 e^(-exponent), 0.2, 5)` after an
/// accepted step (5 when `e` = 0), `clamp(0.9 e^(-exponent), 0.2, 1)` after
/// a rejected one (0.2 when `e` is not finite). `exponent` is 1 / (order + 1)
/// of the error estimate.
pub(crate) fn step_factor(e: f64, exponent: f64, accepted: bool) -> f64 {
    if accepted {
        if e == 0.0 {
            FAC_MAX
        } else {
            (SAFETY * e.powf(-exponent)).clamp(FAC_MIN, FAC_MAX)
        }
    } else if e.is_finite() {
        (SAFETY * e.powf(-exponent)).clamp(FAC_MIN, 1.0)
    } else {
        FAC_MIN
    }
}

/// The step to carry on with after an accepted trial of `h_try` with scaled
/// error `e`, at most `max_step`. A step shortened to hit the end of the
/// interval (`last`) says little about the scale of the solution, so it does
/// not shrink the carried step `h`.
pub(crate) fn step_after_accept(
    h: f64,
    h_try: f64,
    e: f64,
    exponent: f64,
    max_step: f64,
    last: bool,
) -> f64 {
    let proposal = (h_try * step_factor(e, exponent, true)).min(max_step);
    if last { proposal.max(h) } else { proposal }
}

/// The step to retry with after a rejected trial of `h_try` at `t` with
/// scaled error `e`, or the error when it would be too small to change `t`.
pub(crate) fn step_after_reject(
    t: f64,
    h_try: f64,
    e: f64,
    exponent: f64,
) -> Result<f64, IntegratorError> {
    let h = h_try * step_factor(e, exponent, false);
    if h < min_step(t) {
        return Err(if e.is_finite() {
            IntegratorError::StepSizeTooSmall { t, h }
        } else {
            IntegratorError::NonFinite { t }
        });
    }
    Ok(h)
}

/// Smallest step that still changes `t` meaningfully.
pub(crate) fn min_step(t: f64) -> f64 {
    16.0 * f64::EPSILON * t.abs().max(1.0)
}

#[cfg(test)]
mod tests;
