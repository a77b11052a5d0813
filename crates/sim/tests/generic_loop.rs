//! The generic loop on small plants with exact solutions: sources through
//! feeds, breakpoints, command slots, wiring errors.

use bondsim_sim::controller::{CmdId, Commands, Controller, MeasId, Measurements};
use bondsim_sim::error::SetupError;
use bondsim_sim::feed::Feed;
use bondsim_sim::ode::{IntegratorKind, IntegratorSettings};
use bondsim_sim::plant::Plant;
use bondsim_sim::runner::{OutputSpec, SensorSuite, SimConfig, SimError, Simulation};
use bondsim_sim::source::{Source, Sources};
use bondsim_sim::table::Table;

/// Two integrators `x_i' = u_i`, outputs `y_i = x_i`.
struct Integrators {
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    units: Vec<String>,
}

impl Integrators {
    fn new() -> Self {
        Self {
            states: vec!["x1".into(), "x2".into()],
            inputs: vec!["u1".into(), "u2".into()],
            outputs: vec!["y1".into(), "y2".into()],
            units: vec!["m".into(), "m".into()],
        }
    }
}

impl Plant for Integrators {
    fn state_names(&self) -> &[String] {
        &self.states
    }
    fn input_names(&self) -> &[String] {
        &self.inputs
    }
    fn output_names(&self) -> &[String] {
        &self.outputs
    }
    fn derivatives(&mut self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(u);
    }
    fn outputs(&mut self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
    fn state_units(&self) -> &[String] {
        &self.units
    }
    fn output_units(&self) -> &[String] {
        &self.units
    }
}

fn config(kind: IntegratorKind, columns: &[&str]) -> SimConfig {
    SimConfig {
        duration: 2.0,
        tick: 0.01,
        integrator: IntegratorSettings {
            kind,
            step: 0.01,
            ..Default::default()
        },
        output: OutputSpec {
            interval: 0.01,
            columns: columns.iter().map(|s| s.to_string()).collect(),
        },
        seed: 0,
    }
}

fn sources(list: &[(&str, Source)]) -> Vec<Box<dyn Feed>> {
    let mut s = Sources::new();
    for (n, src) in list {
        s.insert(*n, src.clone()).unwrap();
    }
    vec![Box::new(s)]
}

#[test]
fn sources_off_the_tick_grid_are_integrated_exactly() {
    // A step at 0.503 s and a ramp 0.2..1.237 s: integrals are piecewise
    // linear / quadratic, which RK4 reproduces exactly only if the loop
    // stops at every breakpoint.
    let feeds = sources(&[
        (
            "u1",
            Source::Step {
                at: 0.503,
                before: 1.0,
                after: -2.0,
            },
        ),
        (
            "u2",
            Source::Ramp {
                start: 0.2,
                duration: 1.037,
                from: 0.0,
                to: 3.0,
            },
        ),
    ]);
    let mut sim = Simulation::new(
        Integrators::new(),
        vec![0.0, 0.0],
        config(IntegratorKind::Rk4, &["t", "x1", "x2", "u1", "y2"]),
        Vec::new(),
        SensorSuite::new(),
        feeds,
    )
    .unwrap();
    assert_eq!(sim.column_units(), ["s", "m", "m", "", "m"]);
    let tr = sim.run(|_| {}).unwrap();
    let t = tr.column("t").unwrap();
    let x1 = tr.column("x1").unwrap();
    let x2 = tr.column("x2").unwrap();
    for k in 0..t.len() {
        let tk = t[k];
        let e1 = if tk < 0.503 {
            tk
        } else {
            0.503 - 2.0 * (tk - 0.503)
        };
        let slope = 3.0 / 1.037;
        let e2 = if tk < 0.2 {
            0.0
        } else if tk < 1.237 {
            0.5 * slope * (tk - 0.2).powi(2)
        } else {
            0.5 * 3.0 * 1.037 + 3.0 * (tk - 1.237)
        };
        assert!((x1[k] - e1).abs() < 1e-12, "x1 at {tk}: {} vs {e1}", x1[k]);
        assert!((x2[k] - e2).abs() < 1e-12, "x2 at {tk}: {} vs {e2}", x2[k]);
    }
    assert_eq!(tr.column("y2").unwrap(), x2);
}

#[test]
fn sine_and_table_sources_through_an_adaptive_method() {
    let tab = Table::new(vec![0.0, 1.0, 1.5], vec![0.0, 2.0, 2.0], "test").unwrap();
    let feeds = sources(&[
        (
            "u1",
            Source::Sine {
                amplitude: 2.0,
                frequency: 1.0,
                phase: 0.0,
                offset: 0.5,
                start: 0.0,
            },
        ),
        ("u2", Source::Table(tab)),
    ]);
    let mut cfg = config(IntegratorKind::Dopri5, &["t", "x1", "x2"]);
    cfg.integrator.rtol = 1e-10;
    cfg.integrator.atol = 1e-12;
    let mut sim = Simulation::new(
        Integrators::new(),
        vec![0.0, 0.0],
        cfg,
        Vec::new(),
        SensorSuite::new(),
        feeds,
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let w = 2.0 * std::f64::consts::PI;
    let x1 = tr.column("x1").unwrap();
    let x2 = tr.column("x2").unwrap();
    for (k, t) in tr.column("t").unwrap().iter().enumerate() {
        let e1 = 0.5 * t + 2.0 / w * (1.0 - (w * t).cos());
        let e2 = if *t <= 1.0 {
            t * t
        } else {
            1.0 + 2.0 * (t - 1.0)
        };
        assert!((x1[k] - e1).abs() < 1e-8, "x1 at {t}: {} vs {e1}", x1[k]);
        assert!((x2[k] - e2).abs() < 1e-8, "x2 at {t}: {} vs {e2}", x2[k]);
    }
}

/// Holds `u2` at the measured `y1` (a zero-order hold of a feedback).
struct Follow {
    slots: Option<(MeasId, CmdId)>,
}

impl Controller for Follow {
    fn period(&self) -> f64 {
        0.1
    }
    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        self.slots = Some((meas.id("y1")?, cmd.claim("u2")?));
        Ok(())
    }
    fn update(&mut self, _t: f64, meas: &Measurements, cmd: &mut Commands) {
        if let Some((y, u)) = self.slots {
            cmd.set(u, meas.get(y));
        }
    }
    fn name(&self) -> &str {
        "follow"
    }
}

#[test]
fn controllers_command_the_inputs_no_feed_drives_with_zero_order_hold() {
    let feeds = sources(&[("u1", Source::Constant(1.0))]);
    let controllers: Vec<Box<dyn Controller>> = vec![Box::new(Follow { slots: None })];
    let mut sim = Simulation::new(
        Integrators::new(),
        vec![0.0, 0.0],
        config(IntegratorKind::Rk4, &["t", "x1", "x2", "u2"]),
        controllers,
        SensorSuite::new(),
        feeds,
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    // x1 = t; u2 is held at x1(0.1 k) over [0.1 k, 0.1 (k + 1)), so
    // x2(0.1 n) = sum_{k < n} 0.1 * 0.1 k = 0.01 n (n - 1) / 2.
    let t = tr.column("t").unwrap();
    let x2 = tr.column("x2").unwrap();
    for n in 0..=20usize {
        let k = n * 10;
        let exact = 0.01 * (n * n.saturating_sub(1)) as f64 / 2.0;
        assert!(
            (x2[k] - exact).abs() < 1e-12,
            "x2 at {}: {} vs {exact}",
            t[k],
            x2[k]
        );
    }
    // Repeated runs are bit-identical.
    assert_eq!(sim.run(|_| {}).unwrap(), tr);
}

fn new_sim(
    feeds: Vec<Box<dyn Feed>>,
    controllers: Vec<Box<dyn Controller>>,
    cols: &[&str],
) -> Result<Simulation<Integrators>, SimError> {
    Simulation::new(
        Integrators::new(),
        vec![0.0, 0.0],
        config(IntegratorKind::Rk4, cols),
        controllers,
        SensorSuite::new(),
        feeds,
    )
}

#[test]
fn wiring_errors_are_typed() {
    // Two feeds on one input.
    let mut two = sources(&[("u1", Source::Constant(1.0))]);
    two.extend(sources(&[("u1", Source::Constant(2.0))]));
    let e = new_sim(two, vec![], &[]).unwrap_err();
    assert!(
        matches!(e, SimError::Setup(SetupError::InputConflict { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("u1"), "{e}");
    // A source for an input the plant lacks.
    let e = new_sim(sources(&[("u9", Source::Constant(1.0))]), vec![], &[]).unwrap_err();
    assert!(
        e.to_string().contains("u9") && e.to_string().contains("u1, u2"),
        "{e}"
    );
    // A controller cannot claim a fed input.
    let e = new_sim(
        sources(&[("u2", Source::Constant(1.0))]),
        vec![Box::new(Follow { slots: None })],
        &[],
    )
    .unwrap_err();
    assert!(matches!(e, SimError::Bind { .. }), "{e}");
    // An unknown trace column lists what is traceable.
    let e = new_sim(vec![], vec![], &["t", "nope"]).unwrap_err();
    assert!(
        e.to_string().contains("nope") && e.to_string().contains("x1"),
        "{e}"
    );
    // A bad source parameter is refused when inserted.
    let mut s = Sources::new();
    let e = s
        .insert(
            "u1",
            Source::Sine {
                amplitude: 1.0,
                frequency: 0.0,
                phase: 0.0,
                offset: 0.0,
                start: 0.0,
            },
        )
        .unwrap_err();
    assert_eq!(e.key, "inputs.u1.frequency");
    // Default columns: t and every output.
    let sim = new_sim(vec![], vec![], &[]).unwrap();
    assert_eq!(sim.column_names(), ["t", "y1", "y2"]);
}

/// Drives `u1` with `1 + y1` as observed at the last tick: an input that
/// changes when the feed observes the outputs, as the road's does.
struct Observing {
    seen: f64,
    input: usize,
}

impl Feed for Observing {
    fn name(&self) -> &str {
        "observing"
    }
    fn bind(
        &mut self,
        plant: bondsim_sim::feed::PlantSignals<'_>,
    ) -> Result<Vec<usize>, SetupError> {
        self.input = plant.inputs.iter().position(|n| n == "u1").unwrap();
        Ok(vec![self.input])
    }
    fn write_inputs(&self, _t: f64, _piece: f64, u: &mut [f64]) {
        u[self.input] = 1.0 + self.seen;
    }
    fn observe(&mut self, _t: f64, y: &[f64]) {
        self.seen = y[0];
    }
    fn reset(&mut self) {
        self.seen = 0.0;
    }
}

#[test]
fn trace_rows_record_fed_inputs_as_written_after_the_feeds_observe() {
    // Rows every 5 ticks: the loop writes the fed inputs for a row only,
    // after the feed observed the outputs; the integration writes them
    // at every stage. u1 = 1 + x1(t_k) over each tick, so
    // x1(t_{k+1}) = x1(t_k) + h (1 + x1(t_k)) (to RK4's rounding), and the
    // row at t_k holds
    // u1 = 1 + x1(t_k) (the value the tick's integration uses).
    let mut cfg = config(IntegratorKind::Rk4, &["t", "x1", "u1", "u2"]);
    cfg.output.interval = 0.05;
    let feeds: Vec<Box<dyn Feed>> = vec![Box::new(Observing {
        seen: 0.0,
        input: 0,
    })];
    let mut sim = Simulation::new(
        Integrators::new(),
        vec![0.0, 0.0],
        cfg,
        Vec::new(),
        SensorSuite::new(),
        feeds,
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let (x1, u1, u2) = (
        tr.column("x1").unwrap(),
        tr.column("u1").unwrap(),
        tr.column("u2").unwrap(),
    );
    assert_eq!(tr.len(), 41);
    let mut x = 0.0f64;
    for k in 0..=200usize {
        if k % 5 == 0 {
            let r = k / 5;
            assert_eq!(x1[r], x, "x1 at tick {k}");
            assert_eq!(u1[r], 1.0 + x, "u1 at tick {k}");
            // Claimed by no controller: stays zero.
            assert_eq!(u2[r], 0.0);
        }
        // RK4 with the constant derivative d over [t_k, t_{k+1}], as the
        // integrator rounds it.
        let tk = |k: usize| if k >= 200 { 2.0 } else { k as f64 * 0.01 };
        let (h, d) = (tk(k + 1) - tk(k), 1.0 + x);
        x += h / 6.0 * (d + 2.0 * (d + d) + d);
    }
    assert_eq!(sim.run(|_| {}).unwrap(), tr);
}

/// `x1' = -10 x1` (overflows for |x1| > 1.8e307), `x2' = 1 / x2 - 1`
/// (singular at x2 = 0).
struct Fragile {
    names: Vec<String>,
    units: Vec<String>,
    none: Vec<String>,
}

impl Plant for Fragile {
    fn state_names(&self) -> &[String] {
        &self.names
    }
    fn input_names(&self) -> &[String] {
        &self.none
    }
    fn output_names(&self) -> &[String] {
        &self.names
    }
    fn derivatives(&mut self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = -10.0 * x[0];
        dx[1] = 1.0 / x[1] - 1.0;
    }
    fn outputs(&mut self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
    fn state_units(&self) -> &[String] {
        &self.units
    }
}

/// Derivatives that are not finite at the initial state are a typed error
/// naming the state and its value, with every integrator (before: the
/// integrator's "state became non-finite at t = 0 s").
#[test]
fn a_non_finite_start_names_the_state_and_its_value() {
    let run = |kind: IntegratorKind, x0: Vec<f64>| {
        let plant = Fragile {
            names: vec!["x1".into(), "x2".into()],
            units: vec!["N".into(), "1".into()],
            none: vec![],
        };
        let mut sim = Simulation::new(
            plant,
            x0,
            config(kind, &[]),
            vec![],
            SensorSuite::new(),
            vec![],
        )
        .unwrap();
        sim.run(|_| {}).unwrap_err()
    };
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::Dopri5,
        IntegratorKind::Implicit,
    ] {
        let e = run(kind, vec![1e308, 1.0]);
        let SimError::NonFiniteStart(s) = &e else {
            panic!("{kind:?}: {e}")
        };
        assert_eq!(s.derivative, "x1");
        assert_eq!(s.derivative_value, f64::NEG_INFINITY);
        assert_eq!(s.culprit, Some(("x1".to_string(), 1e308)));
        assert!(
            e.to_string().starts_with(
                "the initial state `x1` = 1e308 N is too large for the model to evaluate"
            ),
            "{e}"
        );
        // A singular point, not a large value.
        let e = run(kind, vec![1.0, 0.0]);
        assert_eq!(
            e.to_string(),
            "the model cannot be evaluated at the initial state (`x1` = 1): its derivatives are \
             not finite before the first step (d(x2)/dt = inf at t = 0 s), and no single initial \
             value is the cause; check the initial values and the model's parameters",
            "{kind:?}"
        );
    }
}
