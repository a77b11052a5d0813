//! FMVSS 126: A against the linear bicycle model, the verdicts of the
//! Table 1 car and of a car made to oversteer, the report's keys.

use bondsim_drive::driver::SteerProfile;
use bondsim_safety::bicycle::Bicycle;
use bondsim_safety::fmvss126::{self, BOS, SIS_RATE, SPEED, a_from_sis, amplitudes};
use bondsim_safety::{Control, Procedure, RunSpec, TestSetup};
use bondsim_vehicle::params::VehicleParams;

#[test]
fn a_matches_the_bicycle_model_driven_by_the_same_ramp() {
    let setup = TestSetup::new(VehicleParams::default(), vec![Control::None]);
    let spec = RunSpec::open_loop(
        "SIS",
        fmvss126::SIS_DURATION,
        SPEED,
        SteerProfile::constant_rate(SIS_RATE, BOS, 270f64.to_radians()).unwrap(),
    );
    let tr = setup.run(Control::None, &spec).unwrap();
    let (a_model, _, _) = a_from_sis(
        &tr.column("handwheel_angle").unwrap(),
        &tr.column("ay").unwrap(),
    )
    .unwrap();
    // The bicycle model, same ramp, same speed, same fit.
    let bike = Bicycle::from_params(&setup.params);
    let ramp = |t: f64| SIS_RATE * (t - BOS).max(0.0);
    let samples = bike.simulate(SPEED, ramp, 1e-3, fmvss126::SIS_DURATION);
    let angle: Vec<f64> = samples.iter().map(|s| ramp(s.0)).collect();
    let ay: Vec<f64> = samples.iter().map(|s| s.2).collect();
    let (a_bike, _, _) = a_from_sis(&angle, &ay).unwrap();
    // Its steady state, for scale: the lag of the ramp adds to it.
    let steady = (bike.wheelbase() / (SPEED * SPEED) + bike.understeer_gradient()) * 0.3 * 9.81
        / bike.steering_ratio;
    eprintln!(
        "A model {:.3} deg, bicycle {:.3} deg, bicycle steady state {:.3} deg",
        a_model.to_degrees(),
        a_bike.to_degrees(),
        steady.to_degrees()
    );
    assert!(
        a_bike > steady,
        "the ramp's lag adds to the steady-state angle"
    );
    assert!(
        (a_model - a_bike).abs() < 0.02 * a_bike,
        "{} vs {}",
        a_model,
        a_bike
    );
}

#[test]
fn amplitude_series() {
    // A = 20 deg: 6.5 A = 130 < 270, so up to 270 deg, last run at 270.
    let a = 20f64.to_radians();
    let s = amplitudes(a);
    assert!((s[0] - 1.5 * a).abs() < 1e-12 && (s[1] - 2.0 * a).abs() < 1e-12);
    assert!((s.last().unwrap().to_degrees() - 270.0).abs() < 1e-9);
    assert!(s.windows(2).all(|w| w[1] > w[0]));
    // A = 50 deg: 6.5 A = 325 > 300: capped at 300.
    let s = amplitudes(50f64.to_radians());
    assert!((s.last().unwrap().to_degrees() - 300.0).abs() < 1e-9);
    assert!(s.iter().all(|v| v.to_degrees() <= 300.0 + 1e-9));
}

#[test]
#[ignore]
fn print_report() {
    let setup = TestSetup::default();
    let r = Procedure::from_name("fmvss126")
        .unwrap()
        .run(&setup)
        .unwrap();
    println!("{}", r.markdown());
}

fn variant(file: &str) -> VehicleParams {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../vehicle/variants")
        .join(file);
    VehicleParams::from_file(&path).unwrap()
}

#[test]
fn an_oversteering_car_fails_and_the_report_has_its_keys() {
    let setup = TestSetup::new(variant("rear_heavy.toml"), vec![Control::None]);
    let r = Procedure::from_name("fmvss126")
        .unwrap()
        .run(&setup)
        .unwrap();
    let j = r.json();
    assert_eq!(j["pass"], false, "{}", r.markdown());
    assert!(j["A_deg"].as_f64().unwrap() > 0.0);
    let runs = j["runs"].as_array().unwrap();
    assert!(runs.len() >= 2 * 9, "{}", runs.len());
    for run in runs {
        for key in [
            "amplitude_deg",
            "direction",
            "yaw_ratio_1_00",
            "yaw_ratio_1_75",
            "lateral_displacement_m",
            "pass",
        ] {
            assert!(run.get(key).is_some(), "{key} missing in {run}");
        }
    }
    assert!(runs.iter().any(|r| r["pass"] == false));
    // Every criterion has limit, margin and pass.
    for c in j["criteria"].as_array().unwrap() {
        assert!(
            c["limit"].is_number() && c["margin"].is_number() && c["pass"].is_boolean(),
            "{c}"
        );
    }
    assert!(r.markdown().contains("## Verdict"));
}

/// Table 1 (an understeering car): it spins uncontrolled at the large
/// amplitudes; the brake PI makes it pass. (Before the consistent attitude
/// coupling of the vehicle, `docs/vehicle-model.md`, this held for the
/// front-heavy variant instead, and Table 1 failed with brake control at
/// 9 A; with `body.attitude_coupling = "paper"` it still does.)
#[test]
fn brake_control_changes_the_verdict_of_an_understeering_car() {
    let setup = TestSetup::new(
        VehicleParams::default(),
        vec![Control::None, Control::Brake],
    );
    let r = Procedure::from_name("r140").unwrap().run(&setup).unwrap();
    assert!(
        !r.variants[0].pass && r.variants[1].pass,
        "{}",
        r.verdict_sentence()
    );
    assert_eq!(r.controller_changes_verdict(), Some(true));
    assert_eq!(r.procedure, "r140");
}

#[test]
fn swd_measurement_on_a_synthetic_trace() {
    // Yaw rate: +0.3 rad/s lobe, then -0.5 rad/s peak at 1.8 s, decaying
    // linearly to -0.1 at COS + 1 and -0.05 at COS + 1.75; y = 0.5 t^2
    // after BOS.
    let cos = BOS + 1.0 / 0.7 + 0.5;
    let names = ["t", "yaw_rate", "y", "u"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut tr = bondsim_sim::trace::Trace::new(names, 1000);
    for k in 0..=900 {
        let t = k as f64 * 0.005;
        let r = if t < 1.0 {
            0.3 * ((t - BOS).max(0.0) * std::f64::consts::PI * 2.0).sin()
        } else if t < 1.8 {
            -0.5 * (t - 1.0) / 0.8
        } else if t < cos + 1.0 {
            -0.5 + 0.4 * (t - 1.8) / (cos + 1.0 - 1.8)
        } else {
            -0.1 + 0.05 * (t - cos - 1.0) / 0.75
        };
        let y = 0.5 * (t - BOS).max(0.0).powi(2);
        tr.push_row(&[t, r, y, 22.0]);
    }
    let m = fmvss126::measure_swd(&tr, 1.0).unwrap();
    assert!((m.peak_yaw_rate - 0.5).abs() < 1e-9);
    // (linear interpolation across the kink at COS + 1 s: within 1e-3)
    assert!(
        (m.ratio_1_00.unwrap() - 0.2).abs() < 1e-3,
        "{:?}",
        m.ratio_1_00
    );
    assert!(
        (m.ratio_1_75.unwrap() - 0.1).abs() < 1e-3,
        "{:?}",
        m.ratio_1_75
    );
    assert!((m.displacement - 0.5 * 1.07 * 1.07).abs() < 1e-6);
    assert!((m.cos - BOS - 1.928_571).abs() < 1e-6);
    // Right first: the same trace mirrored gives no reversal.
    let m = fmvss126::measure_swd(&tr, -1.0).unwrap();
    assert!(m.displacement < 0.0);
}
