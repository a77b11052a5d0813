//! Shared test helpers: RK4 (from bondsim-ode) over a compiled model.
#![allow(dead_code)]

use bondsim_engine::{Evaluator, Model};
use bondsim_ode::{Integrator, OdeSystem, Rk4};

/// The model with constant inputs, as an ODE system.
struct Frozen<'a> {
    ev: Evaluator,
    u: &'a [f64],
    n: usize,
}

impl OdeSystem for Frozen<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.ev.derivatives(t, x, self.u, dx);
    }
}

/// Integrates from t = 0 to `t_end` with `steps` RK4 steps (bondsim-ode's
/// [`Rk4`]) and constant inputs `u`; returns the final state.
pub fn rk4(model: &Model, x0: &[f64], u: &[f64], t_end: f64, steps: usize) -> Vec<f64> {
    let n = x0.len();
    let mut sys = Frozen {
        ev: model.evaluator(),
        u,
        n,
    };
    let mut integ = Rk4::new(n, t_end / steps as f64).expect("a positive step");
    let mut x = x0.to_vec();
    integ
        .integrate(&mut sys, 0.0, t_end, &mut x)
        .expect("a finite interval");
    x
}
