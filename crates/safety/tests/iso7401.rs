//! ISO 7401: the frequency response against the linear bicycle model at
//! low frequency, the step's steady state, and the report's keys.

use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_vehicle::params::VehicleParams;

#[test]
fn step_and_frequency_response_of_table_1() {
    let setup = TestSetup::new(VehicleParams::default(), vec![Control::None]);
    let r = Procedure::from_name("iso7401")
        .unwrap()
        .run(&setup)
        .unwrap();
    println!("{}", r.markdown());
    let j = r.json();
    for key in [
        "yaw_rate_response_time_s",
        "yaw_rate_peak_response_time_s",
        "yaw_rate_overshoot",
        "lateral_acceleration_response_time_s",
        "frequency_response",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    // The step was sized for 4 m/s^2 on the bicycle model.
    let ay = j["steady_lateral_acceleration_m_s2"].as_f64().unwrap();
    assert!((ay - 4.0).abs() < 0.4, "{ay}");
    // The yaw gain follows the bicycle model's: within 5 % from 1.3 Hz
    // up, within 15 % below (where the full model's gain ripples by about
    // +-10 % about it: see docs/safety-tests.md).
    let fr = j["frequency_response"].as_array().unwrap();
    assert_eq!(fr.len(), 8);
    for f in fr {
        let (hz, g, bg) = (
            f["frequency_hz"].as_f64().unwrap(),
            f["gain_per_s"].as_f64().unwrap(),
            f["bicycle_gain_per_s"].as_f64().unwrap(),
        );
        let tol = if hz >= 1.3 { 0.05 } else { 0.15 };
        assert!((g - bg).abs() < tol * bg, "{hz} Hz: {g} vs {bg}");
    }
    // Phase lags grow with frequency.
    let p: Vec<f64> = fr
        .iter()
        .map(|f| f["phase_deg"].as_f64().unwrap())
        .collect();
    assert!(p[0] < 0.0 && p.last().unwrap() < &p[0], "{p:?}");
}

#[test]
fn an_oversteering_car_near_its_critical_speed_fails() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../vehicle/variants/rear_heavy.toml");
    let r = Procedure::from_name("iso7401")
        .unwrap()
        .run(&TestSetup::new(
            VehicleParams::from_file(&path).unwrap(),
            vec![Control::None],
        ))
        .unwrap();
    assert!(!r.variants[0].pass, "{}", r.markdown());
}

#[test]
#[ignore]
fn print_all_variants() {
    for file in [None, Some("rear_heavy.toml")] {
        let params = match file {
            Some(f) => VehicleParams::from_file(
                std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../../vehicle/variants")
                    .join(f),
            )
            .unwrap(),
            None => VehicleParams::default(),
        };
        let r = Procedure::from_name("iso7401")
            .unwrap()
            .run(&TestSetup::new(params, vec![]))
            .unwrap();
        println!("{file:?}\n{}", r.markdown());
    }
}
