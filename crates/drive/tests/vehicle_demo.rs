//! The three demo scenarios on the real vehicle (the bond-graph model): the
//! paper's qualitative results, the controllers' requirements, and
//! determinism.

use std::path::{Path, PathBuf};

mod common;
use common::TempDir;

use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::{simulation_from_file, simulation_from_scenario};
use bondsim_sim::trace::Trace;

fn path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file)
}

fn run(file: &str) -> Trace {
    simulation_from_file(&path(file))
        .unwrap()
        .run(|_| {})
        .unwrap()
}

/// Mean of `v` over t >= 5 s (the steady part of the manoeuvre).
fn steady_mean(t: &[f64], v: &[f64]) -> f64 {
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= 5.0).collect();
    idx.iter().map(|&i| v[i]).sum::<f64>() / idx.len() as f64
}

#[test]
fn uncontrolled_car_understeers_to_about_80_percent_at_0_2_g() {
    let tr = run("uncontrolled.toml");
    let t = tr.column("t").unwrap();
    let ratio = steady_mean(&t, &tr.column("yaw_rate").unwrap())
        / steady_mean(&t, &tr.column("yaw_rate_ref").unwrap());
    let ay = steady_mean(&t, &tr.column("ay").unwrap()) / 9.81;
    eprintln!("uncontrolled: r / r_neutral = {ratio:.3}, ay = {ay:.3} g");
    assert!((ratio - 0.8).abs() < 0.05, "{ratio}");
    assert!((ay - 0.2).abs() < 0.03, "{ay}");
}

#[test]
fn steering_pi_holds_the_yaw_error_under_5_percent() {
    let tr = run("steer_control.toml");
    let t = tr.column("t").unwrap();
    let r = tr.column("yaw_rate").unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let err: Vec<f64> = r.iter().zip(&rr).map(|(a, b)| (a - b).abs()).collect();
    let rel = steady_mean(&t, &err) / steady_mean(&t, &rr);
    eprintln!("steer control: mean |r - r_ref| / r_ref over t >= 5 s = {rel:.4}");
    assert!(rel < 0.05, "{rel}");
}

#[test]
fn brake_pi_respects_the_slip_limit() {
    let tr = run("brake_control.toml");
    let t = tr.column("t").unwrap();
    let limit = 0.12;
    let tol = 0.03;
    let mut worst: f64 = 0.0;
    for c in ["fl", "fr", "rl", "rr"] {
        let s = tr.column(&format!("slip_{c}")).unwrap();
        let i = tr.column(&format!("brake_current_{c}")).unwrap();
        for k in 0..t.len() {
            if i[k] > 0.0 {
                worst = worst.max(s[k].abs());
            }
        }
    }
    let r = steady_mean(&t, &tr.column("yaw_rate").unwrap());
    let rr = steady_mean(&t, &tr.column("yaw_rate_ref").unwrap());
    let u = tr.column("u").unwrap();
    eprintln!(
        "brake control: worst braked-wheel slip {worst:.3}, r / r_ref = {:.3}, final speed {:.2} m/s",
        r / rr,
        u[u.len() - 1]
    );
    assert!(
        worst <= limit + tol,
        "slip {worst} exceeds the limit {limit} by more than {tol}"
    );
    assert!(u[u.len() - 1] < u[0] - 2.0, "braking slows the car");
}

#[test]
fn same_seed_same_trace_other_seed_other_road() {
    let a = run("uncontrolled.toml");
    let b = run("uncontrolled.toml");
    assert_eq!(a.columns(), b.columns());
    assert!(
        a.data()
            .iter()
            .zip(b.data())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    let text = std::fs::read_to_string(path("uncontrolled.toml")).unwrap();
    let other = text.replacen(
        "seed = 1               # the same road",
        "seed = 2               # another road",
        1,
    );
    assert_ne!(text, other, "the scenario's road seed line changed");
    let mut scenario = Scenario::parse_str(&other, "seed2.toml").unwrap();
    scenario.source = Some(path("uncontrolled.toml"));
    let c = simulation_from_scenario(&scenario)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let nf_a = a.column("normal_force_fl").unwrap();
    let nf_c = c.column("normal_force_fl").unwrap();
    assert!(nf_a.iter().zip(&nf_c).any(|(x, y)| (x - y).abs() > 1.0));
}

#[test]
fn road_level_calibrated_to_a_stated_rms_cg_acceleration() {
    let text = std::fs::read_to_string(path("uncontrolled.toml")).unwrap();
    let text = text.replace("iso_class = \"C\"", "rms_cg_acceleration = 0.5");
    assert!(text.contains("rms_cg_acceleration = 0.5"));
    let mut scenario = Scenario::parse_str(&text, "calibrated.toml").unwrap();
    scenario.source = Some(path("uncontrolled.toml"));
    scenario.output.columns.push("az".into());
    let (gd0, pilot) = bondsim_drive::vehicle_plant::calibrate_road(&scenario, 0.5).unwrap();
    let tr = simulation_from_scenario(&scenario)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let t = tr.column("t").unwrap();
    let az = tr.column("az").unwrap();
    let tail: Vec<f64> = t
        .iter()
        .zip(&az)
        .filter(|(t, _)| **t >= 1.0)
        .map(|(_, a)| *a)
        .collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let rms = (tail.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
    eprintln!("calibrated Gd(n0) = {gd0:.3e} m^3: RMS az {rms:.4} m/s^2 (pilot {pilot:.4})");
    assert!((rms - 0.5).abs() < 0.025, "{rms}");
    // Without a plant the scenario cannot be built, and says why.
    let err = scenario
        .build(&bondsim_drive::test_plant::TestCar::default().geometry())
        .unwrap_err();
    assert_eq!(err.key(), Some("road.rms_cg_acceleration"));
    // A bad target names the key.
    let bad = text.replace("rms_cg_acceleration = 0.5", "rms_cg_acceleration = -1.0");
    let err = Scenario::parse_str(&bad, "bad.toml").unwrap_err();
    assert_eq!(err.key(), Some("road.rms_cg_acceleration"));
    assert!(err.to_string().starts_with("bad.toml"), "{err}");
}

#[test]
fn vehicle_section_overrides_and_errors_name_the_file_and_key() {
    let dir = TempDir::new("vehicle-section");
    let base = std::fs::read_to_string(path("uncontrolled.toml")).unwrap();
    let setup = |vehicle_toml: &str, section: &str| {
        std::fs::write(dir.join("car.toml"), vehicle_toml).unwrap();
        let file = dir.join("s.toml");
        std::fs::write(&file, format!("{base}\n[vehicle]\n{section}")).unwrap();
        simulation_from_file(&file)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    // A file plus an inline override: both apply.
    let ok = setup(
        "[body]\nmass = 1500.0\n",
        "file = \"car.toml\"\n[vehicle.tyre]\nmodel = \"pacejka\"\n",
    );
    assert!(ok.is_ok(), "{ok:?}");
    let p = {
        let mut s = Scenario::parse_str(
            &format!(
                "{base}\n[vehicle]\nfile = \"car.toml\"\n[vehicle.tyre]\nmodel = \"dugoff\"\n"
            ),
            "x.toml",
        )
        .unwrap();
        s.source = Some(dir.join("s.toml"));
        bondsim_drive::vehicle_plant::vehicle_params(&s).unwrap()
    };
    assert_eq!(p.body.mass, 1500.0);
    assert_eq!(p.tyre.model, bondsim_vehicle::params::TyreModelKind::Dugoff);
    // Errors name the vehicle file, the key and the line.
    let e = setup(
        "[body]\nmass = 1500.0\nbogus = 1\n",
        "file = \"car.toml\"\n",
    )
    .unwrap_err();
    assert!(e.contains("car.toml:3") && e.contains("body.bogus"), "{e}");
    let e = setup("[body]\nmass = -1.0\n", "file = \"car.toml\"\n").unwrap_err();
    assert!(e.contains("car.toml:2") && e.contains("body.mass"), "{e}");
    let e = setup("", "file = \"missing.toml\"\n").unwrap_err();
    assert!(e.contains("s.toml") && e.contains("missing.toml"), "{e}");
    let e = setup("", "[vehicle.body]\nmass = nan\n").unwrap_err();
    assert!(e.contains("s.toml") && e.contains("body.mass"), "{e}");
}

/// RK4 at 1 ms, Dormand-Prince and the implicit Rosenbrock method agree on
/// the vehicle (3 s of the steering-control case).
#[test]
fn integrators_agree_on_the_vehicle() {
    let base = std::fs::read_to_string(path("steer_control.toml")).unwrap();
    let base = base.replace("duration = 10.0", "duration = 3.0");
    let run_with = |integrator: &str| {
        let text = base.replace(
            "integrator = \"rk4\"",
            &format!("integrator = \"{integrator}\""),
        );
        let mut s = Scenario::parse_str(&text, "integrators.toml").unwrap();
        s.source = Some(path("steer_control.toml"));
        simulation_from_scenario(&s).unwrap().run(|_| {}).unwrap()
    };
    let rk4 = run_with("rk4");
    for other in ["dopri5", "implicit"] {
        let tr = run_with(other);
        for col in ["yaw_rate", "ay", "delta", "normal_force_fl"] {
            let a = rk4.column(col).unwrap();
            let b = tr.column(col).unwrap();
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                worst < 1e-3 * scale,
                "{other} vs rk4 on {col}: {worst} of {scale}"
            );
        }
    }
}

/// A shipped scenario with its trace every 1 ms (the controller's tick), so
/// windowed means and slip-limiter releases are counted tick by tick.
fn run_1ms(file: &str, edit: impl Fn(&mut Scenario)) -> Trace {
    let mut s = Scenario::from_file(&path(file)).unwrap();
    s.output.interval = 0.001;
    edit(&mut s);
    simulation_from_scenario(&s).unwrap().run(|_| {}).unwrap()
}

/// Rows with `a <= t < b`.
fn window(t: &[f64], a: f64, b: f64) -> Vec<usize> {
    (0..t.len()).filter(|&i| t[i] >= a && t[i] < b).collect()
}

/// Mean of `num` over the window divided by the mean of `den`.
fn ratio(t: &[f64], num: &[f64], den: &[f64], a: f64, b: f64) -> f64 {
    let w = window(t, a, b);
    w.iter().map(|&i| num[i]).sum::<f64>() / w.iter().map(|&i| den[i]).sum::<f64>()
}

fn mean(t: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let w = window(t, a, b);
    w.iter().map(|&i| v[i]).sum::<f64>() / w.len() as f64
}

/// Ticks where the brake controller is active (reference above its 0.01
/// rad/s deadband) yet commands no current to either candidate wheel: the
/// slip limiter released the brake.
fn releases(tr: &Trace, a: f64, b: f64) -> usize {
    let t = tr.column("t").unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let rl = tr.column("brake_current_rl").unwrap();
    let fr = tr.column("brake_current_fr").unwrap();
    window(&t, a, b)
        .into_iter()
        .filter(|&i| rr[i] > 0.01 && rl[i] == 0.0 && fr[i] == 0.0)
        .count()
}

struct Story {
    yaw: [f64; 3],
    current: [f64; 5],
    releases: [usize; 5],
}

const YAW_WINDOWS: [(f64, f64); 3] = [(1.5, 3.0), (3.0, 5.0), (5.0, 10.0)];
const CURRENT_WINDOWS: [(f64, f64); 5] =
    [(0.5, 1.5), (1.5, 3.0), (3.0, 5.0), (5.0, 7.5), (7.5, 10.0)];

fn story(tr: &Trace) -> Story {
    let t = tr.column("t").unwrap();
    let r = tr.column("yaw_rate").unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let i = tr.column("brake_current_rl").unwrap();
    let s = Story {
        yaw: YAW_WINDOWS.map(|(a, b)| ratio(&t, &r, &rr, a, b)),
        current: CURRENT_WINDOWS.map(|(a, b)| mean(&t, &i, a, b)),
        releases: CURRENT_WINDOWS.map(|(a, b)| releases(tr, a, b)),
    };
    eprintln!(
        "r/r_ref {:.3?}, mean RL current {:.2?} A, releases {:?}",
        s.yaw, s.current, s.releases
    );
    s
}

/// The paper's Figs. 12-13 (brake control, reference at the initial speed
/// U0 = 12.5 m/s): the error is removed quickly at the start of the turn;
/// then, as braking slows the car, the controller cannot keep it at
/// U0 delta / L and loses it; the left-rear current grows, with spikes from
/// the 12 % slip limit. Numbers from the demo (docs/reproduction.md).
#[test]
fn brake_control_in_the_papers_reading_loses_the_car_as_it_slows() {
    let tr = run_1ms("brake_control.toml", |_| {});
    let s = story(&tr);
    let t = tr.column("t").unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let delta = tr.column("driver_delta").unwrap();
    // The reference is U0 delta / L throughout, not u delta / L.
    for k in (0..t.len()).step_by(97) {
        assert!((rr[k] - 12.5 * delta[k] / 2.85).abs() < 1e-12, "t {}", t[k]);
    }
    // Yaw rate over the reference: held, then slipping, then lost.
    for (got, want, tol) in [
        (s.yaw[0], 1.000, 0.01),
        (s.yaw[1], 0.980, 0.015),
        (s.yaw[2], 0.403, 0.03),
    ] {
        assert!((got - want).abs() < tol, "yaw ratio {got} vs {want}");
    }
    // Left-rear current: rising in every window, steeply at the end. (The
    // last window, below 2.7 m/s, moved from 22.1 to 20.5 A when the brakes
    // got stiction: the held wheels no longer creep.)
    for (got, want) in s.current.iter().zip([3.03, 4.02, 6.52, 8.33, 20.5]) {
        assert!(
            (got - want).abs() < 0.05 * want,
            "RL current {got} vs {want}"
        );
    }
    assert!(s.current.windows(2).all(|w| w[1] > w[0]), "{:?}", s.current);
    // Slip-limit releases: none before 1.5 s, then growing.
    assert_eq!(s.releases[0], 0);
    assert!(s.releases[1] > 0 && s.releases[2] > 10 * s.releases[1]);
    assert!(s.releases[3] > s.releases[2]);
    // Braking slows the car to rest.
    let u = tr.column("u").unwrap();
    assert!(u[u.len() - 1] < 0.1, "u(10 s) {}", u[u.len() - 1]);
}

/// The same loss of control on a smooth road: it comes from the reference,
/// not from the road.
#[test]
fn the_loss_of_control_does_not_need_the_rough_road() {
    let tr = run_1ms("brake_control.toml", |s| {
        s.road = Default::default();
    });
    let s = story(&tr);
    assert!((s.yaw[0] - 1.0).abs() < 0.01, "{:?}", s.yaw);
    assert!(s.yaw[2] < 0.6, "{:?}", s.yaw);
    assert!(s.current[4] > 2.0 * s.current[1], "{:?}", s.current);
    assert!(s.releases[3] + s.releases[4] > 100, "{:?}", s.releases);
}

/// Our improvement (reference at the measured speed): the same car holds the
/// neutral-steer yaw rate to the end, the current falls as the car slows,
/// and the slip limiter never acts.
#[test]
fn brake_control_with_the_measured_speed_keeps_the_car() {
    let tr = run_1ms("brake_control_measured.toml", |_| {});
    let s = story(&tr);
    for y in s.yaw {
        assert!((y - 1.0).abs() < 0.005, "{:?}", s.yaw);
    }
    assert!(s.current.windows(2).all(|w| w[1] < w[0]), "{:?}", s.current);
    assert_eq!(s.releases.iter().sum::<usize>(), 0);
    let u = tr.column("u").unwrap();
    assert!(u[u.len() - 1] > 7.0, "u(10 s) {}", u[u.len() - 1]);
}

/// The steering controller still attains the neutral-steer yaw rate with the
/// reference held at the initial speed: it hardly slows the car.
#[test]
fn steering_control_attains_neutral_steer_with_the_initial_speed_reference() {
    use bondsim_drive::controller::ReferenceSpeed;
    let tr = run_1ms("steer_control.toml", |s| {
        s.control.steer.reference_speed = ReferenceSpeed::Initial;
    });
    let t = tr.column("t").unwrap();
    let r = tr.column("yaw_rate").unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let delta = tr.column("driver_delta").unwrap();
    let k = t.len() - 1;
    assert!((rr[k] - 12.5 * delta[k] / 2.85).abs() < 1e-12);
    for (a, b) in YAW_WINDOWS {
        let q = ratio(&t, &r, &rr, a, b);
        eprintln!("steer control, U0 reference: r/r_ref {a}-{b} s = {q:.4}");
        assert!((q - 1.0).abs() < 0.01, "{a}-{b} s: {q}");
    }
}

/// `reference_speed` is read from the scenario for both controllers, and a
/// bad value names the key.
#[test]
fn reference_speed_key_is_parsed_and_checked() {
    use bondsim_drive::controller::ReferenceSpeed;
    let base = std::fs::read_to_string(path("brake_control.toml")).unwrap();
    let with = |v: &str| {
        base.replace(
            "reference_speed = \"initial\"",
            &format!("reference_speed = {v}"),
        )
    };
    let sc = Scenario::parse_str(&with("10.0"), "fixed.toml").unwrap();
    assert_eq!(
        sc.control.brake.reference_speed,
        ReferenceSpeed::Fixed(10.0)
    );
    let sc = Scenario::parse_str(&with("\"measured\""), "m.toml").unwrap();
    assert_eq!(sc.control.brake.reference_speed, ReferenceSpeed::Measured);
    let sc = Scenario::parse_str(&base, "b.toml").unwrap();
    assert_eq!(sc.control.brake.reference_speed, ReferenceSpeed::Initial);
    assert_eq!(sc.control.steer.reference_speed, ReferenceSpeed::Measured);
    let e = Scenario::parse_str(&with("\"entry\""), "bad.toml").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("bad.toml") && msg.contains("reference_speed") && msg.contains("initial"),
        "{msg}"
    );
    let e = Scenario::parse_str(&with("-3.0"), "neg.toml").unwrap_err();
    assert_eq!(e.key(), Some("control.brake.reference_speed"), "{e}");
    let steer = std::fs::read_to_string(path("steer_control.toml")).unwrap();
    let steer = steer.replace("[control.steer]", "[control.steer]\nreference_speed = nan");
    let e = Scenario::parse_str(&steer, "nan.toml").unwrap_err();
    assert_eq!(e.key(), Some("control.steer.reference_speed"), "{e}");
    // A fixed speed holds the trace's reference (and the controller's) there.
    let mut s = Scenario::parse_str(&with("10.0"), "fixed.toml").unwrap();
    s.source = Some(path("brake_control.toml"));
    s.sim.duration = 1.0;
    let tr = simulation_from_scenario(&s).unwrap().run(|_| {}).unwrap();
    let rr = tr.column("yaw_rate_ref").unwrap();
    let delta = tr.column("driver_delta").unwrap();
    let k = rr.len() - 1;
    assert!((rr[k] - 10.0 * delta[k] / 2.85).abs() < 1e-12);
}
