//! Closed-loop runs with the test plant: the demo scenarios, determinism,
//! breakpoint handling, error paths.

use std::path::{Path, PathBuf};

use bondsim_drive::closed_loop::{from_parts, simulation, standard_output};
use bondsim_drive::controller::{BrakeYaw, BrakeYawParams, NeutralSteer, SteerYaw, SteerYawParams};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::road::{RandomRoadParams, Road};
use bondsim_drive::scenario::Scenario;
use bondsim_drive::test_plant::TestCar;
use bondsim_ode::IntegratorKind;
use bondsim_sim::controller::{Commands, Controller, Measurements};
use bondsim_sim::error::SetupError;
use bondsim_sim::plant::Plant;
use bondsim_sim::runner::{OutputSpec, SensorSuite, SimConfig, SimError, Simulation};
use bondsim_sim::sensor::SensorConfig;
use bondsim_sim::trace::Trace;

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"))
}

fn run_scenario(sc: &Scenario) -> Trace {
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let car = TestCar::default();
    let x0 = car.initial_state(parts.initial_speed);
    let mut sim = from_parts(car, x0, parts).unwrap();
    sim.run(|_| {}).unwrap()
}

fn load(name: &str) -> Scenario {
    Scenario::from_file(&scenario_path(name)).unwrap()
}

fn mean_after(tr: &Trace, col: &str, t0: f64) -> f64 {
    let t = tr.column("t").unwrap();
    let v = tr.column(col).unwrap();
    let sel: Vec<f64> = t
        .iter()
        .zip(&v)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, v)| *v)
        .collect();
    sel.iter().sum::<f64>() / sel.len() as f64
}

fn short(mut sc: Scenario, duration: f64) -> Scenario {
    sc.sim.duration = duration;
    sc
}

#[test]
fn demo_scenarios_parse_as_specified() {
    for name in [
        "uncontrolled",
        "steer_control",
        "brake_control",
        "brake_control_measured",
    ] {
        let sc = load(name);
        assert_eq!(sc.sim.duration, 10.0, "{name}");
        assert_eq!(sc.sim.step, 0.001);
        assert_eq!(sc.sim.integrator, IntegratorKind::Rk4);
        assert_eq!(sc.initial.speed, 12.5);
        let st = &sc.driver.steer;
        assert_eq!(
            (st.amplitude_deg, st.start, st.duration),
            (Some(45.0), Some(0.5), Some(1.0))
        );
        assert_eq!(sc.road.kind, bondsim_drive::scenario::RoadKind::Random);
        assert_eq!(
            sc.control.suspension,
            bondsim_drive::scenario::SuspensionMode::Skyhook
        );
    }
    use bondsim_drive::scenario::YawMode;
    assert_eq!(load("uncontrolled").control.yaw, YawMode::None);
    assert_eq!(load("steer_control").control.yaw, YawMode::Steer);
    assert_eq!(load("brake_control").control.yaw, YawMode::Brake);
}

#[test]
fn demo_runs_reproduce_the_papers_trends() {
    let un = run_scenario(&load("uncontrolled"));
    assert_eq!(un.len(), 1001);
    let ratio = mean_after(&un, "yaw_rate", 5.0) / mean_after(&un, "yaw_rate_ref", 5.0);
    assert!(
        (0.72..0.9).contains(&ratio),
        "uncontrolled yaw ratio {ratio}"
    );
    let ay = mean_after(&un, "ay", 5.0) / 9.81;
    assert!((0.15..0.25).contains(&ay), "ay {ay} g");
    // The rough road modulates the normal forces.
    let n = un.column("normal_force_fl").unwrap();
    let (lo, hi) = n
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(hi - lo > 1000.0, "normal force range {lo}..{hi}");

    let st = run_scenario(&load("steer_control"));
    let ratio = mean_after(&st, "yaw_rate", 5.0) / mean_after(&st, "yaw_rate_ref", 5.0);
    assert!(
        (ratio - 1.0).abs() < 0.02,
        "steer-controlled yaw ratio {ratio}"
    );
    assert!(mean_after(&st, "steer_motor_current", 5.0) > 0.5);

    // The brake controller with its reference at the measured speed (the
    // paper's reading, reference at the initial speed, loses the car: see
    // tests/vehicle_demo.rs).
    let br = run_scenario(&load("brake_control_measured"));
    let ratio = mean_after(&br, "yaw_rate", 5.0) / mean_after(&br, "yaw_rate_ref", 5.0);
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "brake-controlled yaw ratio {ratio}"
    );
    assert!(mean_after(&br, "brake_current_rl", 3.0) > 0.5);
    assert_eq!(
        br.column("brake_current_fr")
            .unwrap()
            .iter()
            .cloned()
            .fold(0.0, f64::max),
        0.0
    );
    // Braking slows the car (Fig. 14).
    let u_end = |tr: &Trace| *tr.column("u").unwrap().last().unwrap();
    assert!(u_end(&br) < u_end(&un) - 1.0);
}

#[test]
fn slip_limiter_cuts_the_current_in_closed_loop() {
    let mut sc = short(load("brake_control_measured"), 4.0);
    sc.control.brake.slip_limit = 0.02;
    let tr = run_scenario(&sc);
    let t = tr.column("t").unwrap();
    let i = tr.column("brake_current_rl").unwrap();
    let slip = tr.column("slip_rl").unwrap();
    let braking: Vec<usize> = (0..t.len()).filter(|&k| t[k] > 2.0).collect();
    let cut = braking.iter().filter(|&&k| i[k] == 0.0).count();
    let on = braking.iter().filter(|&&k| i[k] > 0.0).count();
    assert!(
        cut > 5 && on > 5,
        "cut {cut}, on {on}: the current should pulse"
    );
    let worst = braking.iter().map(|&k| slip[k].abs()).fold(0.0, f64::max);
    assert!(worst < 0.06, "slip {worst} far beyond the limit");
}

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let sc = short(load("brake_control"), 2.0);
    let a = run_scenario(&sc);
    let b = run_scenario(&sc);
    assert_eq!(a.columns(), b.columns());
    let bits = |t: &Trace| t.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    // Running the same Simulation twice also repeats exactly.
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let car = TestCar::default();
    let x0 = car.initial_state(12.5);
    let mut sim = from_parts(car, x0, parts).unwrap();
    let c = sim.run(|_| {}).unwrap();
    let d = sim.run(|_| {}).unwrap();
    assert_eq!(bits(&c), bits(&d));
    assert_eq!(bits(&a), bits(&c));
    // Another road seed, another road and another trace.
    let mut other = sc.clone();
    other.road.seed = Some(2);
    let e = run_scenario(&other);
    assert_ne!(a.column("normal_force_fl"), e.column("normal_force_fl"));
}

#[test]
fn sensor_noise_is_seeded() {
    let mut sc = short(load("steer_control"), 1.0);
    sc.sensors.insert(
        "yaw_rate".into(),
        SensorConfig {
            noise_std: 0.01,
            ..Default::default()
        },
    );
    let a = run_scenario(&sc);
    let b = run_scenario(&sc);
    assert_eq!(a.column("measured_yaw_rate"), b.column("measured_yaw_rate"));
    sc.sim.seed = 77;
    let c = run_scenario(&sc);
    assert_ne!(a.column("measured_yaw_rate"), c.column("measured_yaw_rate"));
    // The measurement differs from the truth by the noise.
    let (m, r) = (
        a.column("measured_yaw_rate").unwrap(),
        a.column("yaw_rate").unwrap(),
    );
    let rms = (m.iter().zip(&r).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / m.len() as f64).sqrt();
    assert!((rms / 0.01 - 1.0).abs() < 0.2, "noise rms {rms}");
}

#[test]
fn driver_breakpoints_off_the_tick_grid_are_not_stepped_across() {
    // With no steering controller, the test car's road-wheel angle is the
    // integral of g * handwheel_rate: piecewise linear, so RK4 reproduces it
    // exactly only if it stops at the ramp's corners.
    let car = TestCar::default();
    let x0 = car.initial_state(12.5);
    let driver = SteerProfile::ramp(0.8, 0.500_37, 0.777_7).unwrap();
    let config = SimConfig {
        duration: 2.0,
        output: standard_output(0.001, &[]),
        ..Default::default()
    };
    let mut sim = simulation(
        car,
        x0,
        config,
        TestCar::default().geometry(),
        vec![],
        SensorSuite::new(),
        Road::smooth(),
        driver.clone(),
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let t = tr.column("t").unwrap();
    let delta = tr.column("delta").unwrap();
    let g = 1.0 / 18.3;
    for (t, d) in t.iter().zip(&delta) {
        assert!((d - g * driver.angle(*t)).abs() < 1e-13, "t {t}: {d}");
    }
}

#[test]
fn adaptive_integrators_agree_with_rk4() {
    let base = short(load("steer_control"), 2.0);
    let reference = run_scenario(&base);
    for kind in [IntegratorKind::Dopri5, IntegratorKind::Implicit] {
        let mut sc = base.clone();
        sc.sim.integrator = kind;
        sc.sim.rtol = 1e-7;
        sc.sim.atol = 1e-9;
        let tr = run_scenario(&sc);
        let (a, b) = (
            reference.column("yaw_rate").unwrap(),
            tr.column("yaw_rate").unwrap(),
        );
        let worst = a
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{kind:?}: yaw rate differs by {worst}");
    }
}

#[test]
fn progress_is_reported_and_csv_round_trips() {
    let sc = short(load("uncontrolled"), 0.5);
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let car = TestCar::default();
    let x0 = car.initial_state(12.5);
    let mut sim = from_parts(car, x0, parts).unwrap();
    let mut seen = Vec::new();
    let tr = sim.run(|p| seen.push(p.fraction())).unwrap();
    assert_eq!(seen.len(), tr.len());
    assert_eq!(*seen.last().unwrap(), 1.0);
    assert!(seen.windows(2).all(|w| w[1] > w[0]));
    let mut buf = Vec::new();
    tr.write_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(text.starts_with("t,u,v,yaw_rate,yaw_rate_ref,ay,ax,delta,"));
    assert_eq!(Trace::read_csv(buf.as_slice()).unwrap(), tr);
    let stats = sim.integrator_stats();
    assert_eq!(stats.accepted, 500);
}

/// A plant with only the runner's required signals (and a "gain" input).
struct Tiny {
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl Tiny {
    fn new(outputs: &[&str]) -> Self {
        let mut inputs: Vec<String> = ["fl", "fr", "rl", "rr"]
            .iter()
            .map(|c| format!("road_velocity_{c}"))
            .collect();
        inputs.push("handwheel_rate".into());
        inputs.push("steer_motor_current".into());
        Self {
            states: vec!["u".into()],
            inputs,
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
        }
    }
}

impl Plant for Tiny {
    fn state_names(&self) -> &[String] {
        &self.states
    }
    fn input_names(&self) -> &[String] {
        &self.inputs
    }
    fn output_names(&self) -> &[String] {
        &self.outputs
    }
    fn derivatives(&mut self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = 0.0;
    }
    fn outputs(&mut self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.fill(x[0]);
    }
}

fn tiny_sim(
    plant: Tiny,
    controllers: Vec<Box<dyn Controller>>,
    sensors: SensorSuite,
    columns: &[&str],
) -> Result<Simulation<Tiny>, SimError> {
    let config = SimConfig {
        duration: 0.1,
        output: OutputSpec {
            interval: 0.01,
            columns: columns.iter().map(|s| s.to_string()).collect(),
        },
        ..Default::default()
    };
    simulation(
        plant,
        vec![1.0],
        config,
        TestCar::default().geometry(),
        controllers,
        sensors,
        Road::smooth(),
        SteerProfile::none(),
    )
}

#[test]
fn wiring_errors_are_typed() {
    // Missing forward-speed output.
    let r = tiny_sim(Tiny::new(&["yaw_rate"]), vec![], SensorSuite::new(), &["t"]);
    assert!(
        matches!(r, Err(SimError::Setup(SetupError::MissingSignal { .. }))),
        "{r:?}"
    );
    // A controller needing a missing measurement.
    let steer = SteerYaw::new(SteerYawParams::default(), NeutralSteer::new(2.85).unwrap()).unwrap();
    let r = tiny_sim(
        Tiny::new(&["u"]),
        vec![Box::new(steer)],
        SensorSuite::new(),
        &["t"],
    );
    match r {
        Err(e @ SimError::Bind { .. }) => assert!(e.to_string().contains("yaw_rate"), "{e}"),
        other => panic!("{other:?}"),
    }
    // Two controllers writing one command.
    let mk = || SteerYaw::new(SteerYawParams::default(), NeutralSteer::new(2.85).unwrap()).unwrap();
    let r = tiny_sim(
        Tiny::new(&["u", "yaw_rate"]),
        vec![Box::new(mk()), Box::new(mk())],
        SensorSuite::new(),
        &["t"],
    );
    assert!(
        matches!(
            &r,
            Err(SimError::Bind {
                source: SetupError::CommandConflict { .. },
                ..
            })
        ),
        "{r:?}"
    );
    // A command the plant does not take.
    let brake = BrakeYaw::new(BrakeYawParams::default(), NeutralSteer::new(2.85).unwrap()).unwrap();
    assert!(
        tiny_sim(
            Tiny::new(&["u", "yaw_rate"]),
            vec![Box::new(brake)],
            SensorSuite::new(),
            &["t"]
        )
        .is_err()
    );
    // A sensor for an unknown signal.
    let mut sensors = SensorSuite::new();
    sensors.insert("ay".into(), SensorConfig::default());
    let r = tiny_sim(Tiny::new(&["u"]), vec![], sensors, &["t"]);
    assert!(matches!(
        r,
        Err(SimError::Setup(SetupError::UnknownSensorSignal { .. }))
    ));
    // An unknown trace column.
    let r = tiny_sim(
        Tiny::new(&["u"]),
        vec![],
        SensorSuite::new(),
        &["t", "wheel_speed_fl"],
    );
    assert!(matches!(
        r,
        Err(SimError::Setup(SetupError::MissingSignal { .. }))
    ));
    // Initial state of the wrong size.
    let r = simulation(
        Tiny::new(&["u"]),
        vec![1.0, 2.0],
        SimConfig::default(),
        TestCar::default().geometry(),
        vec![],
        SensorSuite::new(),
        Road::smooth(),
        SteerProfile::none(),
    );
    assert!(matches!(
        r,
        Err(SimError::Setup(SetupError::InitialState { .. }))
    ));
    // A good tiny run, with inputs and measurements as columns.
    let mut sim = tiny_sim(
        Tiny::new(&["u"]),
        vec![],
        SensorSuite::new(),
        &[
            "t",
            "u",
            "steer_motor_current",
            "measured_u",
            "handwheel_angle",
        ],
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    assert_eq!(tr.len(), 11);
    assert_eq!(tr.row(10).unwrap(), &[0.1, 1.0, 0.0, 1.0, 0.0]);
}

/// A controller whose period is not a multiple of the tick.
struct Odd;

impl Controller for Odd {
    fn period(&self) -> f64 {
        0.0015
    }
    fn bind(&mut self, _m: &Measurements, _c: &mut Commands) -> Result<(), SetupError> {
        Ok(())
    }
    fn update(&mut self, _t: f64, _m: &Measurements, _c: &mut Commands) {}
    fn name(&self) -> &str {
        "odd"
    }
}

#[test]
fn controller_periods_must_fit_the_tick() {
    let r = tiny_sim(
        Tiny::new(&["u"]),
        vec![Box::new(Odd)],
        SensorSuite::new(),
        &["t"],
    );
    match r {
        Err(e @ SimError::Param(_)) => assert!(e.to_string().contains("odd"), "{e}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn random_road_reaches_the_wheels_with_the_wheelbase_delay() {
    // Record the road inputs: the rear wheel sees the front wheel's input
    // L / U later.
    let car = TestCar::default();
    let x0 = car.initial_state(12.5);
    let road = Road::random(
        &RandomRoadParams {
            seed: 5,
            ..Default::default()
        },
        -3.0,
        60.0,
    )
    .unwrap();
    let config = SimConfig {
        duration: 2.0,
        output: standard_output(
            0.001,
            &["road_velocity_fl".into(), "road_velocity_rl".into()],
        ),
        ..Default::default()
    };
    let mut sim = simulation(
        car,
        x0,
        config,
        TestCar::default().geometry(),
        vec![],
        SensorSuite::new(),
        road,
        SteerProfile::none(),
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let f = tr.column("road_velocity_fl").unwrap();
    let r = tr.column("road_velocity_rl").unwrap();
    let u = tr.column("u").unwrap();
    assert!(f.iter().any(|v| v.abs() > 0.05));
    // The speed decays slightly; the delay is about 2.85 / 12.5 s = 228 ticks.
    let lag = (2.85 / u[500] / 1e-3).round() as usize;
    let err: f64 = (1000..1500).map(|k| (r[k + lag] - f[k]).abs()).sum::<f64>() / 500.0;
    let size: f64 = (1000..1500).map(|k| f[k].abs()).sum::<f64>() / 500.0;
    assert!(
        err < 0.1 * size,
        "rear does not repeat front: {err} vs {size}"
    );
}
