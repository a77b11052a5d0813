//! `bondsim model linearize` through the binary: the JSON keys, the
//! matrices of the RLC against the hand-derived ones, the files written by
//! `--out`, a Bode diagram against the DC motor's transfer function, the
//! vehicle at 12.5 m/s, and the errors.

mod common;
use common::{TempDir, bondsim, example, stderr};

use std::path::PathBuf;

use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let o = bondsim(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("valid JSON")
}

/// A folder `out` (not yet created) in a fresh temporary folder, and the
/// guard that removes both when the test ends.
fn tmp(name: &str) -> (TempDir, PathBuf) {
    let dir = TempDir::new(&format!("linearize-{name}"));
    let out = dir.join("out");
    (dir, out)
}

#[test]
fn rlc_json_has_the_keys_and_the_hand_derived_matrix() {
    let v = json(&["model", "linearize", &example("rlc.toml"), "--json"]);
    for key in [
        "states",
        "inputs",
        "outputs",
        "A",
        "B",
        "C",
        "D",
        "eigenvalues",
        "modes",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["states"], serde_json::json!(["L.p", "C.q"]));
    // p' = -R/L p - q/C ; q' = p/L (R = 1, L = 0.5, C = 0.02).
    assert_eq!(v["A"], serde_json::json!([[-2.0, -50.0], [2.0, 0.0]]));
    assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 2);
    let mode = &v["modes"][0];
    let f = mode["frequency_hz"].as_f64().unwrap();
    assert!(
        (f - 10.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12,
        "{f}"
    );
    assert!((mode["damping_ratio"].as_f64().unwrap() - 0.1).abs() < 1e-12);
    assert_eq!(mode["dominant_states"].as_array().unwrap().len(), 2);
}

#[test]
fn at_sets_states_and_inputs_and_out_writes_named_csv() {
    let (_tmp, dir) = tmp("qc");
    let d = dir.display().to_string();
    let tyre = (340.0 * 9.81 / 200000.0).to_string();
    let spring = (300.0 * 9.81 / 20000.0).to_string();
    let o = bondsim(&[
        "model",
        "linearize",
        &example("quarter_car.toml"),
        "--at",
        &format!("tyre.q={tyre}"),
        "--at",
        &format!("spring.q={spring}"),
        "--at",
        "road_velocity=0",
        "--out",
        &d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(dir.join("A.csv")).unwrap();
    let mut lines = a.lines();
    assert_eq!(
        lines.next().unwrap(),
        "A,body.p,wheel.p,spring.q,tyre.q,body_height,road_height"
    );
    // The wheel row: pw' = c/mb pb - c/mw pw - ks qs + kt qt.
    let wheel: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(wheel[0], "wheel.p");
    let kt: f64 = wheel[4].parse().unwrap();
    assert!((kt - 200000.0).abs() < 1e-9 * 200000.0, "{kt}");
    let b = std::fs::read_to_string(dir.join("B.csv")).unwrap();
    assert!(b.starts_with("B,road_velocity\n"), "{b}");
    let c = std::fs::read_to_string(dir.join("C.csv")).unwrap();
    assert!(
        c.lines().nth(2).unwrap().starts_with("suspension_force,"),
        "{c}"
    );
    assert!(dir.join("D.csv").exists() && dir.join("modes.csv").exists());
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("linear.json")).unwrap()).unwrap();
    // At the static equilibrium every state derivative is zero.
    assert!(v["operating_point"]["largest_derivative"].as_f64().unwrap() < 1e-9);
    // A second run into the same folder needs --force.
    let again = bondsim(&[
        "model",
        "linearize",
        &example("quarter_car.toml"),
        "--out",
        &d,
    ]);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
}

#[test]
fn bode_of_the_dc_motor_is_its_transfer_function() {
    let (_tmp, dir) = tmp("bode");
    let d = dir.display().to_string();
    let o = bondsim(&[
        "model",
        "linearize",
        &example("dc_motor.toml"),
        "--out",
        &d,
        "--bode",
        "voltage:speed",
        "--fmin",
        "0.01",
        "--fmax",
        "1000",
        "--points",
        "50",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(dir.join("bode_voltage_speed.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let csv = std::fs::read_to_string(dir.join("bode_voltage_speed.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "frequency_hz,gain_db,phase_deg,re,im"
    );
    let (ra, la, kt, b, j) = (1.5, 0.01, 0.2, 0.001, 0.02);
    let mut n = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        // speed / voltage = kt / ((La s + Ra)(J s + b) + kt^2).
        let w = 2.0 * std::f64::consts::PI * v[0];
        let (re1, im1) = (ra, la * w);
        let (re2, im2) = (b, j * w);
        let (dre, dim) = (re1 * re2 - im1 * im2 + kt * kt, re1 * im2 + im1 * re2);
        let gain = kt / (dre * dre + dim * dim).sqrt();
        let phase = -dim.atan2(dre).to_degrees();
        assert!((v[1] - 20.0 * gain.log10()).abs() < 1e-9, "{line}");
        assert!((v[2] - phase).abs() < 1e-7, "{line}: {phase}");
        n += 1;
    }
    assert_eq!(n, 50);
}

#[test]
fn vehicle_at_12_5_has_body_wheel_hop_and_lateral_modes_and_a_bicycle() {
    let v = json(&["model", "linearize", "--speed", "12.5", "--json"]);
    assert_eq!(v["operating_point"]["speed"], 12.5);
    let modes = v["modes"].as_array().unwrap();
    let dominated_by = |s: &str| {
        modes
            .iter()
            .filter(|m| {
                m["dominant_states"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|d| d.as_str().unwrap().ends_with(s))
            })
            .count()
    };
    assert_eq!(dominated_by("unsprung_mass.p"), 4);
    assert!(dominated_by("body.mass_z.p") >= 1);
    assert!(dominated_by("body.yaw_inertia.p") >= 1);
    let bike = &v["bicycle"];
    assert_eq!(bike["eigenvalues"].as_array().unwrap().len(), 2);
    assert!(bike["understeer_gradient"].as_f64().unwrap() > 0.0);
    // The text form prints the same modes and the bicycle line.
    let o = bondsim(&["model", "linearize", "--speed", "12.5"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("linear bicycle model at 12.5 m/s"), "{text}");
    assert!(text.contains("straight running at 12.5 m/s"), "{text}");
}

#[test]
fn bad_arguments_are_errors_that_say_what_was_expected() {
    let rlc = example("rlc.toml");
    for (args, want) in [
        (vec!["--at", "L.q=1"], "did you mean `L.p`"),
        (vec!["--at", "L.p"], "expected NAME=VALUE"),
        (vec!["--at", "L.p=nan"], "not a finite number"),
        (vec!["--at", "L.p=1e999"], "not a finite number"),
    ] {
        let mut a = vec!["model", "linearize", rlc.as_str()];
        a.extend(args);
        let o = bondsim(&a);
        assert_eq!(o.status.code(), Some(1), "{a:?}");
        assert!(stderr(&o).contains(want), "{a:?}: {}", stderr(&o));
    }
    let o = bondsim(&["model", "linearize", "--speed", "-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("expected a forward speed >= 0"),
        "{}",
        stderr(&o)
    );
    // --speed is for the built-in vehicle only; --bode needs --out.
    let o = bondsim(&["model", "linearize", &rlc, "--speed", "3"]);
    assert_eq!(o.status.code(), Some(2));
    let o = bondsim(&["model", "linearize", &rlc, "--bode", "a:b"]);
    assert_eq!(o.status.code(), Some(2));
    let (_tmp, dir) = tmp("badbode");
    let d = dir.display().to_string();
    let motor = example("dc_motor.toml");
    for (spec, want) in [
        ("voltage:sped", "no output `sped` (did you mean `speed`?)"),
        ("volts:speed", "no input `volts`"),
        ("voltage", "expected INPUT:OUTPUT"),
    ] {
        let o = bondsim(&[
            "model",
            "linearize",
            &motor,
            "--out",
            &d,
            "--force",
            "--bode",
            spec,
        ]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains(want), "{spec}: {}", stderr(&o));
    }
    let o = bondsim(&[
        "model",
        "linearize",
        &motor,
        "--out",
        &d,
        "--force",
        "--bode",
        "voltage:speed",
        "--fmin",
        "10",
        "--fmax",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("0 < fmin < fmax"), "{}", stderr(&o));
}
