//! ISO 7401: the random-steer frequency response against the full model
//! linearised about straight running (closed form) and the bicycle model,
//! the continuous sines against it, the step's steady state, and the
//! report's keys.

use bondsim_safety::iso7401::SPEED;
use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_vehicle::Vehicle;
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
        "frequency_response_sine",
        "frequency_response_method",
        "low_coherence_frequencies_hz",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    // The speed measured in the step run, not the target copied: Table 1
    // uncontrolled slows by about 0.5 % in the turn, within the 2 % that
    // makes it a constant-speed test.
    assert_eq!(j["target_speed_m_s"].as_f64(), Some(SPEED));
    let (mean, lo, hi) = (
        j["speed_m_s"].as_f64().unwrap(),
        j["speed_min_m_s"].as_f64().unwrap(),
        j["speed_max_m_s"].as_f64().unwrap(),
    );
    assert!(
        lo < mean && mean < hi && hi <= SPEED * (1.0 + 1e-9),
        "{lo} {mean} {hi}"
    );
    assert!(lo > 0.98 * SPEED && lo < 0.999 * SPEED, "{lo}");
    assert!(r.variants[0].could_not_run.is_none());
    // The step was sized for 4 m/s^2 on the bicycle model.
    let ay = j["steady_lateral_acceleration_m_s2"].as_f64().unwrap();
    assert!((ay - 4.0).abs() < 0.4, "{ay}");
    // The frequency response of the random steer: 0.1 .. 2.5 Hz every 0.1
    // Hz, each point against the full model linearised about straight
    // running at the test speed (its closed-form response C (jw - A)^-1 B,
    // handwheel rate to yaw rate, times jw for the angle): within 3.5 of
    // the estimate's random errors plus 3 % (the run is nonlinear at 1
    // m/s^2 RMS, and the speed hold acts), coherent (>= 0.9).
    let fr = j["frequency_response"].as_array().unwrap();
    assert_eq!(fr.len(), 25);
    let car = Vehicle::new(VehicleParams::default()).unwrap();
    let lin = car.linearize_straight(SPEED).unwrap();
    let ui = lin
        .inputs
        .iter()
        .position(|s| s.name == "handwheel_rate")
        .unwrap();
    let yi = lin
        .outputs
        .iter()
        .position(|s| s.name == "yaw_rate")
        .unwrap();
    let freqs: Vec<f64> = fr
        .iter()
        .map(|f| f["frequency_hz"].as_f64().unwrap())
        .collect();
    let g = lin.frequency_response(ui, yi, &freqs).unwrap();
    let mut ripple = Vec::new();
    for (f, g) in fr.iter().zip(&g) {
        let w = std::f64::consts::TAU * f["frequency_hz"].as_f64().unwrap();
        // Rate to angle: multiply by jw.
        let (re, im) = (-w * g.im, w * g.re);
        let (lg, lp) = (re.hypot(im), im.atan2(re).to_degrees());
        let (hz, gain, phase, coh, eps) = (
            f["frequency_hz"].as_f64().unwrap(),
            f["gain_per_s"].as_f64().unwrap(),
            f["phase_deg"].as_f64().unwrap(),
            f["coherence"].as_f64().unwrap(),
            f["random_error"].as_f64().unwrap(),
        );
        let bike = f["bicycle_gain_per_s"].as_f64().unwrap();
        // And near the bicycle model's (within 15 %: the full model's yaw
        // resonance sits above it at 0.8-0.9 Hz).
        assert!(
            (gain / bike - 1.0).abs() < 0.15,
            "{hz} Hz: {gain} vs bicycle {bike}"
        );
        ripple.push(20.0 * (gain / lg).log10());
        eprintln!(
            "{hz:.1} Hz: H1 {gain:.4} {phase:.1} deg coh {coh:.3} eps {eps:.3} | linearised {lg:.4} {lp:.1} deg | bicycle {bike:.4}"
        );
        assert!(coh >= 0.9, "{hz} Hz: coherence {coh}");
        assert!(
            (gain / lg - 1.0).abs() < 3.5 * eps + 0.03,
            "{hz} Hz: gain {gain} vs linearised {lg}"
        );
        let dp = (phase - lp + 180.0).rem_euclid(360.0) - 180.0;
        assert!(
            dp.abs().to_radians() < 3.5 * eps + 0.05,
            "{hz} Hz: phase {phase} vs linearised {lp}"
        );
    }
    // No ripple: the gain departs from the linearised model's by less
    // than 0.25 dB anywhere (it was -0.94 .. +0.87 dB from the sine fits
    // before the pitch-heave fix: docs/safety-tests.md). The bump at 0.8-0.9
    // Hz above the bicycle model is the full model's (the linearised one
    // has it), not an estimation artefact.
    let dev = ripple.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    eprintln!("largest deviation from the linearised model: {dev:.3} dB");
    assert!(dev < 0.25, "{dev} dB");
    // The continuous sines agree with the random steer's estimate.
    let sines = j["frequency_response_sine"].as_array().unwrap();
    assert_eq!(sines.len(), 8);
    for sf in sines {
        let hz = sf["frequency_hz"].as_f64().unwrap();
        let gs = sf["gain_per_s"].as_f64().unwrap();
        let near = fr
            .iter()
            .min_by(|a, b| {
                let d = |x: &serde_json::Value| (x["frequency_hz"].as_f64().unwrap() - hz).abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        if (near["frequency_hz"].as_f64().unwrap() - hz).abs() < 1e-9 {
            let gh = near["gain_per_s"].as_f64().unwrap();
            assert!(
                (gs / gh - 1.0).abs() < 0.05,
                "{hz} Hz: sine {gs} vs H1 {gh}"
            );
        }
    }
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
