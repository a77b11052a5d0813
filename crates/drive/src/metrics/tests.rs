//! The drive's metrics on a synthetic steady turn with known answers.

use super::{DEFAULT_STEADY_FROM, G, catalogue};
use bondsim_sim::metrics::generic::Final;
use bondsim_sim::metrics::{MetricError, MetricSet, MetricValue};
use bondsim_sim::trace::Trace;

/// 0..10 s at 0.01 s: a steady left turn from t = 2 s.
fn turn() -> Trace {
    let names = [
        "t",
        "u",
        "yaw_rate",
        "yaw_rate_ref",
        "ay",
        "slip_rl",
        "steer_motor_current",
        "brake_current_rl",
    ];
    let mut tr = Trace::new(names.iter().map(|s| s.to_string()).collect(), 1001);
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        let on = if t >= 2.0 { 1.0 } else { 0.0 };
        let ay = if k % 2 == 0 { 1.0 } else { 3.0 };
        tr.push_row(&[
            t,
            20.0 - 0.1 * t,
            0.4 * on,
            0.5 * on,
            ay * G * on,
            -0.03 * (t * 3.0).sin(),
            -2.0 * t,
            0.5,
        ]);
    }
    tr
}

fn value(set: &MetricSet, name: &str, tr: &Trace) -> f64 {
    match set.evaluate(name, tr).unwrap() {
        MetricValue::Value(v) => v,
        na => panic!("{name}: {na:?}"),
    }
}

#[test]
fn drive_metrics_on_a_steady_turn() {
    let set = catalogue(DEFAULT_STEADY_FROM);
    let tr = turn();
    assert!((value(&set, "yaw_ratio", &tr) - 0.8).abs() < 1e-12);
    assert!((value(&set, "final_speed", &tr) - 19.0).abs() < 1e-12);
    // Rows t = 5.00 .. 10.00: 501 rows alternating 1 g (even k) and 3 g.
    let mean = (251.0 * 1.0 + 250.0 * 3.0) / 501.0;
    assert!((value(&set, "ay_mean_g", &tr) - mean).abs() < 1e-12);
    assert!((value(&set, "ay_min_g", &tr) - 1.0).abs() < 1e-12);
    assert!((value(&set, "ay_max_g", &tr) - 3.0).abs() < 1e-12);
    assert!((value(&set, "max_abs_slip_rl", &tr) - 0.03).abs() < 1e-6);
    assert!((value(&set, "peak_steer_current", &tr) - 20.0).abs() < 1e-12);
    assert_eq!(value(&set, "peak_brake_current_rl", &tr), 0.5);
}

#[test]
fn not_applicable_never_nan() {
    let set = catalogue(DEFAULT_STEADY_FROM);
    // Straight run: the reference is zero.
    let mut tr = Trace::new(
        vec!["t".into(), "yaw_rate".into(), "yaw_rate_ref".into()],
        3,
    );
    for k in 0..=700 {
        tr.push_row(&[k as f64 * 0.01, 0.0, 0.0]);
    }
    let v = set.evaluate("yaw_ratio", &tr).unwrap();
    let MetricValue::NotApplicable { reason } = &v else {
        panic!("{v:?}")
    };
    assert!(reason.contains("straight"), "{reason}");
    // Sine steer: the reference oscillates, its mean is small but not zero.
    let mut tr = Trace::new(
        vec!["t".into(), "yaw_rate".into(), "yaw_rate_ref".into()],
        3,
    );
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        let r = 0.3 * (2.0 * std::f64::consts::PI * 0.5 * t).sin() + 0.01;
        tr.push_row(&[t, 0.6 * r, r]);
    }
    let v = set.evaluate("yaw_ratio", &tr).unwrap();
    assert!(
        matches!(&v, MetricValue::NotApplicable { reason } if reason.contains("not steady")),
        "{v:?}"
    );
    // Missing columns, empty windows and non-finite data.
    for info in set.list() {
        let v = set.evaluate(&info.name, &tr).unwrap();
        if let MetricValue::Value(x) = v {
            assert!(x.is_finite(), "{}", info.name);
        }
    }
    let v = set.evaluate("final_speed", &tr).unwrap();
    assert!(
        matches!(&v, MetricValue::NotApplicable { reason } if reason.contains("`u`")),
        "{v:?}"
    );
    let short = catalogue(20.0);
    let v = short.evaluate("ay_mean_g", &turn()).unwrap();
    assert!(
        matches!(&v, MetricValue::NotApplicable { reason } if reason.contains("t >= 20")),
        "{v:?}"
    );
    let mut bad = Trace::new(vec!["t".into(), "u".into()], 1);
    bad.push_row(&[0.0, f64::NAN]);
    let v = set.evaluate("final_speed", &bad).unwrap();
    assert!(
        matches!(&v, MetricValue::NotApplicable { reason } if reason.contains("not finite")),
        "{v:?}"
    );
    assert_eq!(v.display(2), "n/a");
    assert_eq!(v.value(), None);
}

#[test]
fn set_names_are_unique_and_documented() {
    let set = catalogue(DEFAULT_STEADY_FROM);
    let list = set.list();
    assert!(list.len() >= 19);
    for (i, m) in list.iter().enumerate() {
        assert!(!m.unit.is_empty() && m.description.len() > 10, "{m:?}");
        assert!(list[..i].iter().all(|o| o.name != m.name), "{}", m.name);
    }
    let e = set.evaluate("yaw_ration", &turn()).unwrap_err();
    assert!(
        matches!(&e, MetricError::Unknown { available, .. } if available.contains("yaw_ratio"))
    );
    let mut s = MetricSet::new();
    s.insert(Final::new("a", "u", "m/s", "speed")).unwrap();
    assert_eq!(
        s.insert(Final::new("a", "v", "m/s", "speed")).unwrap_err(),
        MetricError::Duplicate { name: "a".into() }
    );
    assert_eq!(s.evaluate_all(&turn()).len(), 1);
}
