//! Scenario parsing and every error path.

use super::*;
use crate::test_plant::TestCar;

const BASE: &str = r#"
[sim]
duration = 10.0
step = 0.001
integrator = "rk4"

[initial]
speed = 12.5
"#;

const FULL: &str = r#"
[sim]
duration = 10.0
step = 0.001
integrator = "dopri5"
tick = 0.001
rtol = 1e-7
atol = 1e-9
max_step = 0.01
max_steps = 5000
seed = 9

[initial]
speed = 12.5

[driver.steer]
kind = "ramp"
amplitude_deg = 45.0
start = 0.5
duration = 1.0

[road]
kind = "random"
seed = 1
iso_class = "C"
waviness = 2.0
n_min = 0.011
n_max = 2.83
components = 128
correlation = 0.2
grid_spacing = 0.01

[control]
suspension = "skyhook"
yaw = "brake"
[control.skyhook]
damping = 3328.0
force_limit = inf
period = 0.001
[control.steer]
kp = 50.0
ki = 500.0
current_limit = 10.0
period = 0.002
[control.brake]
kp = 200.0
ki = 2000.0
current_limit = 25.0
slip_limit = 0.12
slip_action = "scale"
deadband = 0.02
period = 0.001

[sensors.yaw_rate]
noise_std = 0.001
lag = 0.01
delay = 0.002
sample_period = 0.002
quantum = 0.0001
bias = 0.0005

[vehicle]
file = "../vehicle/default.toml"
mass = 1600.0

[output]
interval = 0.01
columns = ["wheel_speed_fl", "measured_yaw_rate"]
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse_str(text, "test.toml")
}

fn with(extra: &str) -> String {
    format!("{BASE}\n{extra}\n")
}

/// Replaces `from` with `to` in BASE.
fn base_with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from));
    BASE.replace(from, to)
}

fn expect_parse_error(text: &str, needle: &str) {
    match parse(text) {
        Err(e @ ScenarioError::Parse { .. }) => {
            let msg = e.to_string();
            assert!(msg.starts_with("test.toml"), "{msg}");
            assert!(msg.contains(needle), "`{needle}` not in: {msg}");
        }
        other => panic!("expected a parse error mentioning `{needle}`, got {other:?}"),
    }
}

fn expect_invalid(text: &str, key: &str) {
    match parse(text) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            assert_eq!(e.key(), Some(key), "{e}");
            let msg = e.to_string();
            assert!(msg.starts_with("test.toml"), "{msg}");
            assert!(msg.contains(&format!("`{key}`")), "{msg}");
            assert!(msg.contains("expected"), "{msg}");
            // The line of the key, or of its table, when the file has it.
            let lines = crate::scenario::KeyLines::of(text);
            if let Some(l) = lines.line(key) {
                assert!(msg.starts_with(&format!("test.toml:{l}: `")), "{msg}");
            }
        }
        other => panic!("expected an invalid-value error for `{key}`, got {other:?}"),
    }
}

#[test]
fn minimal_scenario_gets_defaults() {
    let sc = parse(BASE).unwrap();
    assert_eq!(sc.sim.integrator, IntegratorKind::Rk4);
    assert_eq!(sc.tick(), 0.001);
    assert_eq!(sc.driver.steer.kind, SteerKind::None);
    assert_eq!(sc.road.kind, RoadKind::Smooth);
    assert_eq!(sc.control.suspension, SuspensionMode::Passive);
    assert_eq!(sc.control.yaw, YawMode::None);
    assert_eq!(sc.control.skyhook.damping, 3328.0);
    assert!(sc.sensors.is_empty() && sc.vehicle.is_empty());
    assert_eq!(sc.output.interval, 0.01);
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    assert!(parts.road.is_smooth());
    assert_eq!(parts.controllers.len(), 1);
    assert_eq!(parts.controllers[0].name(), "passive suspension");
    assert_eq!(parts.initial_speed, 12.5);
}

#[test]
fn full_scenario_parses_every_key() {
    let sc = parse(FULL).unwrap();
    assert_eq!(sc.sim.integrator, IntegratorKind::Dopri5);
    assert_eq!(sc.sim.seed, 9);
    assert_eq!(sc.sim.max_step, Some(0.01));
    assert_eq!(sc.driver.steer.kind, SteerKind::Ramp);
    assert_eq!(sc.road.iso_class, Some(IsoClass::C));
    assert_eq!(sc.control.skyhook.force_limit, f64::INFINITY);
    assert_eq!(
        sc.control.brake.slip_action,
        crate::controller::SlipAction::Scale
    );
    assert_eq!(sc.sensors["yaw_rate"].delay, 0.002);
    assert_eq!(sc.vehicle["mass"].as_float(), Some(1600.0));
    assert_eq!(sc.output.columns.len(), 2);
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let names: Vec<&str> = parts.controllers.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["skyhook", "brake yaw PI"]);
    assert_eq!(parts.config.integrator.max_steps, 5000);
    assert!(
        parts
            .config
            .output
            .columns
            .contains(&"measured_yaw_rate".to_string())
    );
    assert_eq!(parts.driver.breakpoints(), &[0.5, 1.5]);
    let p = parts.road.params().unwrap();
    assert_eq!((p.seed, p.components), (1, 128));
}

#[test]
fn integer_values_are_accepted_for_floats() {
    let sc = parse("[sim]\nduration = 10\n[initial]\nspeed = 12\n").unwrap();
    assert_eq!(sc.sim.duration, 10.0);
}

#[test]
fn unknown_keys_are_rejected_at_every_level() {
    let cases = [
        (with("bogus = 1"), "bogus"),
        (
            base_with("duration = 10.0", "duration = 10.0\nsteps = 2"),
            "steps",
        ),
        (base_with("speed = 12.5", "speed = 12.5\nyaw = 0.1"), "yaw"),
        (with("[driver]\nwheel = 1"), "wheel"),
        (
            with("[driver.steer]\nkind = \"ramp\"\namplitude = 1"),
            "amplitude",
        ),
        (with("[road]\nroughness = 3"), "roughness"),
        (with("[control]\nabs = true"), "abs"),
        (with("[control.skyhook]\ngain = 1"), "gain"),
        (with("[control.steer]\nkd = 1"), "kd"),
        (with("[control.brake]\nslip = 0.1"), "slip"),
        (with("[sensors.yaw_rate]\nnoise = 0.1"), "noise"),
        (with("[output]\nfile = \"x.csv\""), "file"),
    ];
    for (text, key) in cases {
        expect_parse_error(&text, key);
    }
}

#[test]
fn vehicle_table_is_opaque() {
    let sc = parse(&with(
        "[vehicle]\nanything = 1\n[vehicle.tyre]\nmodel = \"pacejka\"",
    ))
    .unwrap();
    assert!(sc.vehicle.contains_key("tyre"));
}

#[test]
fn unknown_kinds_are_rejected() {
    let cases = [
        (with("[driver.steer]\nkind = \"zigzag\""), "zigzag"),
        (with("[road]\nkind = \"gravel\""), "gravel"),
        (base_with("\"rk4\"", "\"euler\""), "euler"),
        (with("[control]\nsuspension = \"active\""), "active"),
        (with("[control]\nyaw = \"torque\""), "torque"),
        (with("[control.brake]\nslip_action = \"pump\""), "pump"),
        (with("[road]\nkind = \"random\"\niso_class = \"Z\""), "Z"),
    ];
    for (text, needle) in cases {
        expect_parse_error(&text, needle);
    }
}

#[test]
fn wrong_types_and_missing_sections_are_rejected() {
    expect_parse_error(
        &base_with("duration = 10.0", "duration = \"long\""),
        "duration",
    );
    expect_parse_error("[sim]\nduration = 1.0\n", "initial");
    expect_parse_error("[initial]\nspeed = 1.0\n", "sim");
    expect_parse_error(&with("[road]\nkind = \"random\"\nseed = -1"), "seed");
    expect_parse_error("[sim\nduration = 1", "sim");
}

#[test]
fn bad_sim_values() {
    expect_invalid(
        &base_with("duration = 10.0", "duration = -1.0"),
        "sim.duration",
    );
    expect_invalid(
        &base_with("duration = 10.0", "duration = 0.0"),
        "sim.duration",
    );
    expect_invalid(
        &base_with("duration = 10.0", "duration = nan"),
        "sim.duration",
    );
    expect_invalid(
        &base_with("duration = 10.0", "duration = inf"),
        "sim.duration",
    );
    expect_invalid(&base_with("step = 0.001", "step = 20.0"), "sim.step");
    expect_invalid(&base_with("step = 0.001", "step = -0.001"), "sim.step");
    expect_invalid(&base_with("step = 0.001", "step = inf"), "sim.step");
    expect_invalid(
        &base_with("step = 0.001", "step = 0.001\ntick = 11.0"),
        "sim.tick",
    );
    expect_invalid(
        &base_with("step = 0.001", "step = 0.001\nrtol = 0.0"),
        "sim.rtol",
    );
    expect_invalid(
        &base_with("step = 0.001", "step = 0.001\natol = nan"),
        "sim.atol",
    );
    expect_invalid(
        &base_with("step = 0.001", "step = 0.001\nmax_steps = 0"),
        "sim.max_steps",
    );
    expect_invalid(&base_with("speed = 12.5", "speed = -3.0"), "initial.speed");
    expect_invalid(&base_with("speed = 12.5", "speed = nan"), "initial.speed");
}

#[test]
fn bad_driver_values() {
    let steer = |body: &str| with(&format!("[driver.steer]\n{body}"));
    expect_invalid(
        &steer("kind = \"ramp\"\nduration = 1.0"),
        "driver.steer.amplitude_deg",
    );
    expect_invalid(
        &steer("kind = \"ramp\"\namplitude_deg = 45.0"),
        "driver.steer.duration",
    );
    expect_invalid(
        &steer("kind = \"ramp\"\namplitude_deg = 45.0\nduration = 0.0"),
        "driver.steer.duration",
    );
    expect_invalid(
        &steer("kind = \"ramp\"\namplitude_deg = nan\nduration = 1.0"),
        "driver.steer.amplitude_deg",
    );
    expect_invalid(
        &steer("kind = \"ramp\"\namplitude_deg = 45.0\nduration = 1.0\nstart = -1.0"),
        "driver.steer.start",
    );
    expect_invalid(
        &steer("kind = \"ramp\"\namplitude_deg = 45.0\nduration = 1.0\nfrequency = 1.0"),
        "driver.steer.frequency",
    );
    expect_invalid(
        &steer("kind = \"sine\"\namplitude_deg = 5.0"),
        "driver.steer.frequency",
    );
    expect_invalid(
        &steer("kind = \"sine\"\namplitude_deg = 5.0\nfrequency = -1.0"),
        "driver.steer.frequency",
    );
    expect_invalid(
        &steer("kind = \"step\"\namplitude_deg = 5.0\ntransition = 0.0"),
        "driver.steer.transition",
    );
    expect_invalid(
        &steer("kind = \"step\"\namplitude_deg = 5.0\nduration = 1.0"),
        "driver.steer.duration",
    );
    expect_invalid(
        &steer("kind = \"none\"\namplitude_deg = 5.0"),
        "driver.steer.amplitude_deg",
    );
    // The good variants parse.
    for body in [
        "kind = \"step\"\namplitude_deg = 5.0",
        "kind = \"sine\"\namplitude_deg = 5.0\nfrequency = 0.5\nstart = 1.0",
        "kind = \"none\"",
    ] {
        parse(&steer(body)).unwrap();
    }
}

#[test]
fn bad_road_values() {
    let road = |body: &str| with(&format!("[road]\nkind = \"random\"\n{body}"));
    expect_invalid(&road("iso_class = \"C\"\ngd0 = 1e-4"), "road");
    expect_invalid(&road("gd0 = -1e-4"), "road.gd0");
    expect_invalid(&road("rms_velocity = 0.0"), "road.rms_velocity");
    expect_invalid(&road("correlation = 2.0"), "road.correlation");
    expect_invalid(&road("n_max = 0.001"), "road.n_max");
    expect_invalid(&road("components = 0"), "road.components");
    expect_invalid(&road("grid_spacing = 0.5"), "road.grid_spacing");
    expect_invalid(&road("waviness = inf"), "road.waviness");
    expect_invalid(
        &with("[road]\nkind = \"smooth\"\niso_class = \"B\""),
        "road.iso_class",
    );
    expect_invalid(
        &(base_with("speed = 12.5", "speed = 0.0")
            + "[road]\nkind = \"random\"\nrms_velocity = 0.1\n"),
        "road.rms_velocity",
    );
    let sc = parse(&road("rms_velocity = 0.2")).unwrap();
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    assert!((parts.road.rms_velocity(12.5) - 0.2).abs() < 1e-12);
    // The road seed defaults to the sim seed.
    let sc =
        parse(&(base_with("integrator", "seed = 4\nintegrator") + "[road]\nkind = \"random\"\n"))
            .unwrap();
    assert_eq!(
        sc.build(&TestCar::default().geometry())
            .unwrap()
            .road
            .params()
            .unwrap()
            .seed,
        4
    );
}

#[test]
fn bad_control_values() {
    expect_invalid(
        &with("[control.skyhook]\ndamping = -1.0"),
        "control.skyhook.damping",
    );
    expect_invalid(
        &with("[control.skyhook]\nforce_limit = 0.0"),
        "control.skyhook.force_limit",
    );
    expect_invalid(
        &with("[control.skyhook]\nperiod = 0.0015"),
        "control.skyhook.period",
    );
    expect_invalid(&with("[control.steer]\nkp = nan"), "control.steer.kp");
    expect_invalid(
        &with("[control.steer]\ncurrent_limit = -5.0"),
        "control.steer.current_limit",
    );
    expect_invalid(
        &with("[control.brake]\nslip_limit = 0.0"),
        "control.brake.slip_limit",
    );
    expect_invalid(
        &with("[control.brake]\nperiod = inf"),
        "control.brake.period",
    );
}

#[test]
fn bad_sensor_and_output_values() {
    expect_invalid(
        &with("[sensors.yaw_rate]\nlag = -0.1"),
        "sensors.yaw_rate.lag",
    );
    expect_invalid(&with("[sensors.ay]\ndelay = 0.0005"), "sensors.ay.delay");
    expect_invalid(
        &with("[sensors.ay]\nnoise_std = inf"),
        "sensors.ay.noise_std",
    );
    expect_invalid(&with("[output]\ninterval = 0.0"), "output.interval");
    expect_invalid(&with("[output]\ninterval = 0.0015"), "output.interval");
}

#[test]
fn files_are_named_in_errors_and_paths_resolve() {
    let dir = std::env::temp_dir().join(format!("bondsim-sim-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, base_with("duration = 10.0", "duration = -2.0")).unwrap();
    let e = Scenario::from_file(&path).unwrap_err();
    assert!(e.to_string().contains("bad.toml"), "{e}");
    let good = dir.join("good.toml");
    std::fs::write(&good, BASE).unwrap();
    let sc = Scenario::from_file(&good).unwrap();
    assert_eq!(sc.resolve("veh.toml"), dir.join("veh.toml"));
    assert_eq!(sc.resolve("/abs/veh.toml"), PathBuf::from("/abs/veh.toml"));
    sc.validate().unwrap();
    let missing = Scenario::from_file(&dir.join("nope.toml")).unwrap_err();
    assert!(matches!(missing, ScenarioError::Io { .. }));
    assert!(missing.to_string().contains("nope.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_geometry_is_rejected_at_build() {
    let sc = parse(BASE).unwrap();
    let g = VehicleGeometry {
        front_axle: -1.0,
        ..TestCar::default().geometry()
    };
    let e = sc.build(&g).unwrap_err();
    assert_eq!(e.key(), Some("vehicle.front_axle"));
}

/// A test file's (or a procedure sweep's) `[control.steer]` and
/// `[control.brake]`: the scenario's own checks, each message naming the
/// file, the key and its line.
#[test]
fn yaw_controls_of_a_test_file_are_checked_as_a_scenarios() {
    let head = "[test]\nprocedure = \"iso4138\"\n";
    let (steer, brake, w) = Scenario::yaw_controls_of(head, "t.toml").unwrap();
    assert_eq!(steer, SteerYawParams::default());
    assert_eq!(brake, BrakeYawParams::default());
    assert!(w.is_empty());
    let text = format!(
        "{head}[control.steer]\nki = 300.0\nreference_speed = \"initial\"\n[control.brake]\nslip_limit = 0.9\n"
    );
    let (steer, brake, w) = Scenario::yaw_controls_of(&text, "t.toml").unwrap();
    assert_eq!(steer.ki, 300.0);
    assert_eq!(steer.reference_speed, ReferenceSpeed::Initial);
    assert_eq!(brake.slip_limit, 0.9);
    // 0.9 is possible but implausible: a warning with its line.
    assert_eq!(w.len(), 1);
    assert!(
        w[0].to_string().starts_with(
            "t.toml:7: `control.brake.slip_limit` = 0.9 is outside the plausible range [0.02, 0.5]"
        ),
        "{}",
        w[0]
    );
    let cases = [
        (
            "[control.steer]\nkii = 5.0\n",
            "t.toml:4: `control.steer.kii`: unknown field `kii`, expected one of `kp`, `ki`",
        ),
        (
            "[control.steer]\nki = \"big\"\n",
            "t.toml:4: `control.steer.ki`: invalid type: string \"big\", expected f64",
        ),
        (
            "[control.steer]\nki = -1.0\n",
            "t.toml:4: `control.steer.ki`: expected a finite number >= 0, found -1",
        ),
        (
            "[control.steer]\nki = nan\n",
            "t.toml:4: `control.steer.ki`: expected a finite number >= 0, found NaN",
        ),
        (
            "[control.steer]\nkp = inf\n",
            "t.toml:4: `control.steer.kp`: expected a finite number >= 0, found inf",
        ),
        (
            "[control.steer]\nki = 1e9\n",
            "t.toml:4: `control.steer.ki`: expected a value in the possible range [0, 1e8] A/rad",
        ),
        (
            "[control.steer]\nperiod = 0.0015\n",
            "t.toml:4: `control.steer.period`: expected a whole multiple of the tick, found 0.0015",
        ),
        (
            "[control.brake]\nslip_action = \"dump\"\n",
            "t.toml:4: `control.brake.slip_action`: unknown variant `dump`, expected `release` or `scale`",
        ),
        (
            "[control]\nyaw = \"steer\"\n",
            "t.toml:4: `control.yaw`: expected `[control.steer]` or `[control.brake]`",
        ),
        (
            "[control]\nsteer = 5\n",
            "t.toml:4: `control.steer`: expected `[control.steer]` or `[control.brake]`",
        ),
    ];
    for (body, want) in cases {
        let e = Scenario::yaw_controls_of(&format!("{head}{body}"), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    let e = Scenario::yaw_controls_of("[control.steer\nki = 1\n", "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.toml: "), "{e}");
}

/// A sweep or test file given where a scenario belongs says which command
/// runs it.
#[test]
fn a_sweep_or_test_file_is_named_as_such() {
    for (text, want) in [
        (
            "[sweep]\nscenario = \"a.toml\"\n",
            "this is a sweep file: run it with `bondsim sweep FILE --out DIR`",
        ),
        (
            "[test]\nprocedure = \"iso4138\"\n",
            "this is a test file: run it with `bondsim test FILE`",
        ),
    ] {
        let e = Scenario::parse_str(text, "f.toml").unwrap_err().to_string();
        assert!(e.starts_with("f.toml: ") && e.ends_with(want), "{e}");
    }
    let e = Scenario::parse_str("[sim]\ndurration = 1\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(!e.contains("this is a"), "{e}");
}
