//! The three demo scenarios on the real vehicle (the bond-graph model): the
//! paper's qualitative results, the controllers' requirements, and
//! determinism.

use std::path::{Path, PathBuf};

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
    let dir = std::env::temp_dir().join(format!("bondsim-vehicle-section-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    std::fs::remove_dir_all(&dir).ok();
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
