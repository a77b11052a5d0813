//! Build a bond graph in Rust, compile it, simulate it and print it.
//!
//! A series RLC circuit driven by a 12 V step: a voltage source, a resistor
//! R = 2 ohm, an inductor L = 0.5 H and a capacitor C = 0.02 F on one
//! 1-junction (common current). States: the inductor's flux linkage
//! `L.p` (Wb) and the capacitor's charge `C.q` (C). Underdamped
//! (zeta = R/2 sqrt(C/L) = 0.2), so the capacitor voltage overshoots 12 V
//! and settles on it; the program prints the equations, a table of the
//! response against the closed form, and the energy balance at the end.
//!
//! ```text
//! cargo run -p bondsim-engine --example rlc_in_rust
//! ```

use bondsim_engine::{GraphBuilder, Model, ResistorLaw, StorageLaw};
use bondsim_ode::{Integrator, OdeSystem, Rk4};

/// The compiled model as an ODE x' = f(t, x) with the input held.
struct Circuit {
    model: Model,
    ev: bondsim_engine::Evaluator,
    u: Vec<f64>,
}

impl OdeSystem for Circuit {
    fn dim(&self) -> usize {
        self.model.state_count()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.ev.derivatives(t, x, &self.u, dx);
    }
}

fn build() -> Result<Model, Box<dyn std::error::Error>> {
    let (r, l, c) = (2.0, 0.5, 0.02);
    // GraphBuilder defers every check to compile(), which names the culprit.
    let mut g = GraphBuilder::new();
    let voltage = g.input("voltage", "V");
    let source = g.mse("V", voltage);
    let loop_ = g.one("loop");
    let resistor = g.resistor("R", ResistorLaw::resistance(r));
    let inductor = g.inertia("L", StorageLaw::inertance(l), "Wb");
    let capacitor = g.compliance("C", StorageLaw::compliance(c), "C");
    g.bond(source, loop_);
    g.bond(loop_, resistor);
    g.bond(loop_, inductor);
    let cap_bond = g.bond(loop_, capacitor);
    g.effort_detector("v_C", "V", cap_bond);
    Ok(g.compile()?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = build()?;
    println!("{}", model.equations_text());
    let ev = model.evaluator();
    let mut sys = Circuit {
        model: model.clone(),
        ev,
        u: vec![12.0],
    };
    let mut rk4 = Rk4::new(sys.dim(), 1e-4)?;
    let mut x = vec![0.0; model.state_count()];
    let mut y = vec![0.0; model.outputs().len()];
    let v_c = model.output_index("v_C").ok_or("output v_C")?;
    // Closed form of the capacitor voltage for a step E at t = 0.
    let (r, l, c, e) = (2.0_f64, 0.5_f64, 0.02_f64, 12.0_f64);
    let alpha = r / (2.0 * l);
    let w0 = 1.0 / (l * c).sqrt();
    let wd = (w0 * w0 - alpha * alpha).sqrt();
    let exact =
        |t: f64| e * (1.0 - (-alpha * t).exp() * ((wd * t).cos() + alpha / wd * (wd * t).sin()));
    println!(
        "{:>6}  {:>12}  {:>12}  {:>10}",
        "t [s]", "v_C [V]", "closed form", "error"
    );
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    for k in 1..=20 {
        let t1 = k as f64 * 0.1;
        rk4.integrate(&mut sys, t, t1, &mut x)?;
        t = t1;
        sys.ev.try_outputs(t, &x, &sys.u, &mut y)?;
        let err = y[v_c] - exact(t);
        worst = worst.max(err.abs());
        println!(
            "{t:>6.2}  {:>12.6}  {:>12.6}  {err:>10.2e}",
            y[v_c],
            exact(t)
        );
    }
    let balance = sys.ev.power_balance(t, &x, &sys.u);
    println!(
        "at t = {t} s: H = {:.6} J, dH/dt = {:.6} W, sources {:.6} W, dissipation {:.6} W, residual {:.1e} W",
        model.energy(&x),
        balance.stored_rate,
        balance.total_source(),
        balance.total_dissipation(),
        balance.residual()
    );
    println!("largest error against the closed form: {worst:.2e} V");
    if worst > 1e-6 {
        return Err(format!("RK4 at 0.1 ms should be within 1e-6 V, was {worst:e}").into());
    }
    Ok(())
}
