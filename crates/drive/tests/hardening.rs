//! Inputs that used to crash, hang or give silent nonsense (issue 11): a
//! steer transition shorter than the integrator step, runs too large for
//! memory, steps too small to finish, tolerances that cannot be met.

use bondsim_drive::closed_loop::from_parts;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::test_plant::TestCar;
use bondsim_ode::{Dopri5, Integrator, IntegratorError, IntegratorSettings, OdeSystem};
use bondsim_sim::trace::Trace;

fn scenario(sim: &str, rest: &str) -> String {
    format!("[sim]\n{sim}\n[initial]\nspeed = 12.5\n{rest}")
}

fn run(text: &str) -> Trace {
    let sc = Scenario::parse_str(text, "test.toml").unwrap();
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let car = TestCar::default();
    let x0 = car.initial_state(parts.initial_speed);
    let mut sim = from_parts(car, x0, parts).unwrap();
    sim.run(|_| {}).unwrap()
}

fn error(text: &str) -> String {
    Scenario::parse_str(text, "test.toml")
        .unwrap_err()
        .to_string()
}

/// The road-wheel angle the car integrated from the driver's rate against
/// the driver's command, at the end of a step steer whose transition is
/// shorter than (or about) the integrator step. Before: 5e-324 put NaN in
/// the first row and never steered, 1e-12 dropped the steer, and any
/// transition at or below the RK4 step left +4.7 % (Simpson's rule on a
/// half sine is pi / 3 of the area).
#[test]
fn a_steer_transition_shorter_than_the_step_is_integrated_exactly() {
    for integrator in ["rk4", "dopri5", "implicit"] {
        for (kind, key, transition) in [
            ("step", "transition", "5e-324"),
            ("step", "transition", "1e-12"),
            ("step", "transition", "1e-4"),
            ("step", "transition", "0.001"),
            ("step", "transition", "0.0025"),
            ("step", "transition", "0.05"),
            ("ramp", "duration", "5e-324"),
            ("ramp", "duration", "1e-12"),
            ("ramp", "duration", "0.0004"),
        ] {
            let text = scenario(
                &format!("duration = 0.3\nstep = 0.001\nintegrator = \"{integrator}\""),
                &format!(
                    "[driver.steer]\nkind = \"{kind}\"\namplitude_deg = 45\nstart = 0.1\n{key} = {transition}\n"
                ),
            );
            let transition = format!("{kind} {transition}");
            let tr = run(&text);
            assert!(
                tr.data().iter().all(|v| v.is_finite()),
                "{integrator} {transition}: non-finite trace value"
            );
            let delta = tr.column("delta").unwrap();
            let command = tr.column("driver_delta").unwrap();
            let (d, c) = (*delta.last().unwrap(), *command.last().unwrap());
            let want = 45f64.to_radians() / 18.3;
            assert!((c - want).abs() < 1e-12, "{integrator} {transition}: {c}");
            assert!(
                (d - c).abs() < 1e-6 * want,
                "{integrator} {transition}: delta {d} against the command {c} ({:+.3} %)",
                100.0 * (d / c - 1.0)
            );
        }
    }
}

/// A sine driver with RK4: the angle integrated over each step matches the
/// profile at every trace row (the mean rate per step is its exact
/// integral).
#[test]
fn a_sine_driver_is_integrated_exactly_with_rk4() {
    let text = scenario(
        "duration = 1.0\nstep = 0.005\ntick = 0.005",
        "[driver.steer]\nkind = \"sine\"\namplitude_deg = 30\nfrequency = 7\nstart = 0.013\n[output]\ninterval = 0.005\n",
    );
    let tr = run(&text);
    let delta = tr.column("delta").unwrap();
    let command = tr.column("driver_delta").unwrap();
    let worst = delta
        .iter()
        .zip(&command)
        .map(|(d, c)| (d - c).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "worst angle error {worst} rad");
}

#[test]
fn runs_too_large_for_memory_are_refused_at_once() {
    for (sim, rest, key) in [
        ("duration = 1e15", "", "sim.duration"),
        ("duration = 1e9", "", "sim.duration"),
        (
            "duration = 1e5",
            "[output]\ninterval = 0.001\n",
            "output.interval",
        ),
        (
            "duration = 10",
            "[sensors.yaw_rate]\ndelay = 1e6\n",
            "sensors.yaw_rate.delay",
        ),
        ("duration = 10\nstep = 1e-300", "", "sim.step"),
    ] {
        let e = error(&scenario(sim, rest));
        assert!(e.contains(key), "{sim} {rest}: {e}");
        assert!(e.starts_with("test.toml"), "{e}");
    }
}

#[test]
fn a_trace_never_reserves_more_than_its_cap() {
    // Before: `capacity overflow` panic, or an abort allocating terabytes.
    let mut tr = Trace::new(vec!["t".into(); 30], usize::MAX);
    tr.push_row(&[1.0; 30]);
    assert_eq!(tr.len(), 1);
}

#[test]
fn unmeetable_tolerances_are_reported_as_such() {
    let e = error(&scenario(
        "duration = 1\nintegrator = \"dopri5\"\nrtol = 1e-300\natol = 1e-300",
        "",
    ));
    assert!(e.contains("sim.rtol") && e.contains("cannot be met"), "{e}");

    // An absolute tolerance far below any error: the error norm overflows
    // but the state is finite, so the failure is a step size, not NaN.
    struct Decay;
    impl OdeSystem for Decay {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
            dx[1] = -1e3 * x[1];
        }
    }
    let settings = IntegratorSettings {
        rtol: 1e-14,
        atol: 1e-300,
        ..Default::default()
    };
    let mut d = Dopri5::new(2, &settings).unwrap();
    let mut x = [1.0, 1e-200];
    match d.integrate(&mut Decay, 0.0, 1.0, &mut x) {
        Ok(()) => assert!(x.iter().all(|v| v.is_finite())),
        Err(e) => {
            assert!(
                !matches!(e, IntegratorError::NonFinite { .. }),
                "reported as non-finite: {e}"
            );
            assert!(e.to_string().contains("tolerances"), "{e}");
        }
    }
}

#[test]
fn only_what_the_run_uses_is_validated() {
    // Before: `control.skyhook.period` (a default the user never wrote)
    // failed a passive run with a 2 ms step.
    let text = scenario("duration = 0.1\nstep = 0.002", "");
    Scenario::parse_str(&text, "test.toml").unwrap();
    // A table the user writes is still checked.
    let e = error(&scenario(
        "duration = 0.1\nstep = 0.002",
        "[control.steer]\nkp = -1\n",
    ));
    assert!(e.contains("control.steer.kp"), "{e}");
}

#[test]
fn scenario_errors_name_the_line() {
    for (text, key, line) in [
        (scenario("duration = -1", ""), "sim.duration", 2),
        (
            scenario(
                "duration = 1",
                "[driver.steer]\nkind = \"ramp\"\namplitude_deg = 5\nduration = -1\n",
            ),
            "driver.steer.duration",
            8,
        ),
        (
            scenario("duration = 1", "[sensors.yaw_rate]\nlag = -1\n"),
            "sensors.yaw_rate.lag",
            6,
        ),
        (
            scenario("duration = 1", "[driver.steer]\nkind = \"ramp\"\n"),
            "driver.steer.amplitude_deg",
            5,
        ),
    ] {
        let e = error(&text);
        assert!(
            e.starts_with(&format!("test.toml:{line}: `{key}`")),
            "{e}\n{text}"
        );
    }
}

#[test]
fn messages_carry_no_rust_type_names() {
    // Before: "invalid type: integer `3`, expected struct SensorConfig".
    let e = error(&scenario("duration = 1", "[sensors]\nyaw_rate = 3\n"));
    assert!(!e.contains("struct") && !e.contains("SensorConfig"), "{e}");
    assert!(e.contains("table"), "{e}");
}

#[test]
fn a_misspelt_sensor_gets_a_suggestion_and_its_line() {
    let text = scenario("duration = 0.01", "[sensors.yawrate]\nnoise_std = 0.01\n");
    let sc = Scenario::parse_str(&text, "test.toml").unwrap();
    let e = bondsim_drive::vehicle_plant::simulation_from_scenario(&sc)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `yaw_rate`?"), "{e}");
    assert!(e.contains(":5: `sensors.yawrate`"), "{e}");
}

fn vehicle_run(text: &str) -> Result<Vec<String>, String> {
    let sc = Scenario::parse_str(text, "test.toml").map_err(|e| e.to_string())?;
    let mut sim =
        bondsim_drive::vehicle_plant::simulation_from_scenario(&sc).map_err(|e| e.to_string())?;
    sim.run(|_| {}).map_err(|e| e.to_string())?;
    Ok(bondsim_drive::vehicle_plant::vehicle_run_warnings(&sim))
}

/// Before: `step = 0.5` with RK4 ended with u = -4.8e289 m/s in the trace
/// and exit 0; a tyre stiffness of 1e9 N/m made the car fly.
#[test]
fn a_run_that_leaves_physical_bounds_is_stopped_naming_the_cause() {
    let steer =
        "[driver.steer]\nkind = \"ramp\"\namplitude_deg = 45\nstart = 0.5\nduration = 1.0\n";
    let e = vehicle_run(&scenario(
        "duration = 10\nstep = 0.5",
        &format!("{steer}[output]\ninterval = 0.5\n"),
    ))
    .unwrap_err();
    assert!(
        e.contains("left the model's valid range") && e.contains("sim.step = 0.5 s"),
        "{e}"
    );
    let e = vehicle_run(&scenario(
        "duration = 1",
        &format!("{steer}[vehicle.wheel]\ntyre_stiffness = 1e9\n"),
    ))
    .unwrap_err();
    assert!(e.contains("left the model's valid range at t = "), "{e}");
}

#[test]
fn run_warnings_are_counted() {
    let w = vehicle_run(&scenario(
        "duration = 1.5",
        "[road]\nkind = \"random\"\niso_class = \"G\"\nseed = 3\n",
    ))
    .unwrap();
    assert!(
        w.iter()
            .any(|w| w.contains("all four wheels off the ground")),
        "{w:?}"
    );
    // A plain run has none.
    let w = vehicle_run(&scenario("duration = 0.5", "")).unwrap();
    assert!(w.is_empty(), "{w:?}");
}

/// Before: `/dev/zero` as a scenario or vehicle file was read until memory
/// ran out.
#[cfg(unix)]
#[test]
fn device_files_and_folders_are_refused() {
    for path in ["/dev/zero", "/tmp"] {
        let e = Scenario::from_file(std::path::Path::new(path))
            .unwrap_err()
            .to_string();
        assert!(e.contains(path) && e.contains("not a regular file"), "{e}");
        let e = bondsim_vehicle::params::VehicleParams::from_file(path)
            .unwrap_err()
            .to_string();
        assert!(e.contains(path) && e.contains("not a regular file"), "{e}");
    }
    let text = scenario("duration = 0.1", "[vehicle]\nfile = \"/dev/zero\"\n");
    let e = vehicle_run(&text).unwrap_err();
    assert!(
        e.contains("/dev/zero") && e.contains("not a regular file"),
        "{e}"
    );
}

/// Before: a 15 MB value was repeated into 45 MB of stderr.
#[test]
fn long_values_are_shortened_in_messages() {
    let long = "x".repeat(15_000_000);
    let e = error(&scenario(
        "duration = 1",
        &format!("[driver.steer]\nkind = \"{long}\"\n"),
    ));
    assert!(e.len() < 10_000, "{} bytes", e.len());
}
