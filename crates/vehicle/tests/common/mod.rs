//! Test helpers: fixed-step RK4 (from bondsim-ode) over the vehicle model.
#![allow(dead_code)]

use bondsim_engine::Evaluator;
use bondsim_ode::{Integrator, OdeSystem, Rk4};

/// The model with inputs held over one step, as an ODE system.
struct Held<'a> {
    ev: &'a mut Evaluator,
    u: Vec<f64>,
    n: usize,
}

impl OdeSystem for Held<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.ev.derivatives(t, x, &self.u, dx);
    }
}

/// Advances `x` by `steps` RK4 steps of `h` (bondsim-ode's [`Rk4`]) with
/// inputs from `u(t)` held over each step, calling `each(t, x)` after every
/// step. Returns false if `each` asked to stop.
pub fn rk4(
    ev: &mut Evaluator,
    x: &mut [f64],
    t0: f64,
    h: f64,
    steps: usize,
    mut u: impl FnMut(f64) -> Vec<f64>,
    mut each: impl FnMut(f64, &[f64]) -> bool,
) -> bool {
    let n = x.len();
    let mut integ = Rk4::new(n, h).expect("a positive step");
    for i in 0..steps {
        let t = t0 + i as f64 * h;
        let mut sys = Held { ev, u: u(t), n };
        // The only error of a one-step RK4 call is a non-finite result,
        // which is left in `x` for `each` to see, as before.
        let _finite = integ.integrate(&mut sys, t, t + h, x).is_ok();
        if !each(t + h, x) {
            return false;
        }
    }
    true
}
