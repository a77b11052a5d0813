//! The step-size driver shared by the two adaptive methods.
//!
//! A method with an embedded error estimate ([`Embedded`]: Dormand-Prince
//! 5(4), ROS34PW2) only says how to take one trial step and what its scaled
//! error is; this module decides everything else, identically for both:
//! the first step (the settings' `step`, or the step carried from the last
//! call), the stretch of a step that would leave a sliver shorter than 1 %
//! of it, acceptance (`err <= 1`), the next step
//! (`h * clamp(0.9 err^(-1/(q+1)), 0.2, 5)`, see [`crate::step_factor`]),
//! the `max_steps` limit, and the errors when the step collapses.

use crate::{
    IntegratorError, IntegratorSettings, IntegratorStats, OdeSystem, check_call, min_step,
    step_after_accept, step_after_reject,
};

/// Step-size control state shared by the adaptive methods.
#[derive(Debug, Clone)]
pub(crate) struct Control {
    pub rtol: f64,
    pub atol: f64,
    h_init: f64,
    max_step: f64,
    max_steps: usize,
    /// The step to try next; carried between calls.
    h_next: Option<f64>,
    pub stats: IntegratorStats,
}

impl Control {
    pub fn new(settings: &IntegratorSettings) -> Self {
        Self {
            rtol: settings.rtol,
            atol: settings.atol,
            h_init: settings.step,
            max_step: settings.max_step,
            max_steps: settings.max_steps,
            h_next: None,
            stats: IntegratorStats::default(),
        }
    }

    pub fn reset(&mut self) {
        self.stats = IntegratorStats::default();
        self.h_next = None;
    }

    /// The step the next attempt starts from.
    fn current(&self) -> f64 {
        self.h_next.unwrap_or(self.h_init).min(self.max_step)
    }
}

/// What an adaptive method provides to the driver.
pub(crate) trait Embedded {
    /// `1 / (q + 1)` for an error estimate of order `q`.
    const EXPONENT: f64;
    /// Number of states.
    fn dim(&self) -> usize;
    /// The control state.
    fn control(&mut self) -> &mut Control;
    /// Called when integration (re)starts at `(t, x)`, before the first
    /// trial.
    fn begin<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, x: &[f64]);
    /// One trial step of size `h` from `(t, x)`, never evaluating `f` past
    /// `t_end`; keeps the result and returns the scaled error norm
    /// (infinite when the result is not finite).
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        h: f64,
        x: &[f64],
    ) -> Result<f64, IntegratorError>;
    /// Writes the kept trial result into `x` (the step is accepted).
    fn accept(&mut self, x: &mut [f64]);
}

/// Where one call of the driver is.
struct Span {
    t0: f64,
    t1: f64,
    t: f64,
    h: f64,
    steps: usize,
}

/// One trial from `span.t` toward `span.t1`; `Ok(true)` when accepted
/// (then `x` and `span.t` have advanced).
fn attempt<M: Embedded, S: OdeSystem + ?Sized>(
    m: &mut M,
    sys: &mut S,
    span: &mut Span,
    x: &mut [f64],
) -> Result<bool, IntegratorError> {
    let (max_steps, max_step) = {
        let c = m.control();
        (c.max_steps, c.max_step)
    };
    if span.steps >= max_steps {
        return Err(IntegratorError::MaxStepsExceeded {
            max_steps,
            t0: span.t0,
            t1: span.t1,
            t: span.t,
        });
    }
    span.steps += 1;
    let t = span.t;
    let remaining = span.t1 - t;
    // Stretch a step that would leave a sliver shorter than 1 % of h.
    let last = span.h >= remaining * 0.99;
    let h_try = if last { remaining } else { span.h };
    if h_try < min_step(t) && !last {
        return Err(IntegratorError::StepSizeTooSmall { t, h: h_try });
    }
    let e = m.trial(sys, t, span.t1, h_try, x)?;
    if e <= 1.0 {
        span.t = if last { span.t1 } else { t + h_try };
        m.accept(x);
        m.control().stats.accepted += 1;
        span.h = step_after_accept(span.h, h_try, e, M::EXPONENT, max_step, last);
        Ok(true)
    } else {
        m.control().stats.rejected += 1;
        span.h = step_after_reject(t, h_try, e, M::EXPONENT)?;
        Ok(false)
    }
}

/// [`crate::Integrator::integrate`] for an adaptive method: from `t0` to
/// exactly `t1`.
pub(crate) fn integrate<M: Embedded, S: OdeSystem + ?Sized>(
    m: &mut M,
    sys: &mut S,
    t0: f64,
    t1: f64,
    x: &mut [f64],
) -> Result<(), IntegratorError> {
    check_call(m.dim(), sys.dim(), x.len(), t0, t1)?;
    let mut span = Span {
        t0,
        t1,
        t: t0,
        h: m.control().current(),
        steps: 0,
    };
    if t1 > t0 {
        m.begin(sys, t0, x);
    }
    while span.t < t1 {
        attempt(m, sys, &mut span, x)?;
    }
    m.control().h_next = Some(span.h);
    Ok(())
}

/// One accepted step from `(t, x)` toward `t_end` (never past it); returns
/// the time reached. `fresh` says whether `x` changed since the last step
/// (then the method restarts at `(t, x)`).
pub(crate) fn step<M: Embedded, S: OdeSystem + ?Sized>(
    m: &mut M,
    sys: &mut S,
    t: f64,
    t_end: f64,
    x: &mut [f64],
    fresh: bool,
) -> Result<f64, IntegratorError> {
    check_call(m.dim(), sys.dim(), x.len(), t, t_end)?;
    if t_end <= t {
        return Ok(t);
    }
    let mut span = Span {
        t0: t,
        t1: t_end,
        t,
        h: m.control().current(),
        steps: 0,
    };
    if fresh {
        m.begin(sys, t, x);
    }
    while !attempt(m, sys, &mut span, x)? {}
    m.control().h_next = Some(span.h);
    Ok(span.t)
}
