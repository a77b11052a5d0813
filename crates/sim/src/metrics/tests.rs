//! Metrics on synthetic signals with known answers.

use super::drive::{DEFAULT_STEADY_FROM, G, catalogue};
use super::generic::{Final, MaxAbs, RatioOfMeans, Stat, WindowStat};
use super::signal::{first_crossing, linear_fit, mean_from, peak_abs, step_response, value_at};
use super::{MetricError, MetricSet, MetricValue};
use crate::trace::Trace;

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

#[test]
fn generic_metrics() {
    let tr = turn();
    let m = MaxAbs::new("m", "steer_motor_current", 0.5, "A", "half the peak");
    assert!((super::Metric::evaluate(&m, &tr).value().unwrap() - 10.0).abs() < 1e-12);
    let w = WindowStat::new("w", "u", Stat::Min, 9.0, 1.0, "m/s", "min speed late");
    assert!((super::Metric::evaluate(&w, &tr).value().unwrap() - 19.0).abs() < 1e-12);
    let r = RatioOfMeans::new("r", "u", "u", 0.0, 0.0, 1.0, "-", "u/u");
    assert_eq!(super::Metric::evaluate(&r, &tr).value(), Some(1.0));
}

#[test]
fn signal_functions() {
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = t.iter().map(|t| 3.0 * t - 1.0).collect();
    assert!((value_at(&t, &y, 0.505).unwrap() - 0.515).abs() < 1e-12);
    assert_eq!(value_at(&t, &y, -0.1), None);
    assert_eq!(value_at(&t, &y[..3], 0.0), None);
    assert!((first_crossing(&t, &y, 0.5, 0.0).unwrap() - 0.5).abs() < 1e-12);
    // From 0.7 s the signal is above 0.5 and rising: it never comes back down.
    assert_eq!(first_crossing(&t, &y, 0.5, 0.7), None);
    let down: Vec<f64> = y.iter().map(|v| -v).collect();
    assert!((first_crossing(&t, &down, -1.0, 0.1).unwrap() - 2.0 / 3.0).abs() < 1e-12);
    let (a, b) = linear_fit(&t, &y).unwrap();
    assert!((a + 1.0).abs() < 1e-12 && (b - 3.0).abs() < 1e-12);
    assert_eq!(linear_fit(&[1.0, 1.0], &[0.0, 2.0]), None);
    assert_eq!(peak_abs(&[1.0, -4.0, 3.0]), Some((1, -4.0)));
    assert_eq!(peak_abs(&[1.0, f64::NAN]), None);
    assert_eq!(mean_from(&t, &y, 2.0), None);
    // Second-order step response with known overshoot and peak time:
    // wn = 10 rad/s, zeta = 0.5: overshoot exp(-pi zeta / sqrt(1 - zeta^2))
    // = 16.3 %, peak at pi / (wn sqrt(1 - zeta^2)) = 0.3628 s.
    let (wn, z) = (10.0f64, 0.5f64);
    let wd = wn * (1.0 - z * z).sqrt();
    let t: Vec<f64> = (0..=5000).map(|k| k as f64 * 0.001).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            let tau = (t - 1.0).max(0.0);
            2.0 * (1.0
                - (-z * wn * tau).exp()
                    * ((wd * tau).cos() + z / (1.0 - z * z).sqrt() * (wd * tau).sin()))
        })
        .collect();
    let s = step_response(&t, &y, 1.0, 1.0).unwrap();
    assert!((s.steady_state - 2.0).abs() < 1e-6);
    let os = (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
    assert!((s.overshoot - os).abs() < 1e-4, "{}", s.overshoot);
    assert!(
        (s.peak_time - std::f64::consts::PI / wd).abs() < 1.5e-3,
        "{}",
        s.peak_time
    );
    assert!(s.response_time_90 > 0.1 && s.response_time_90 < s.peak_time);
    // 90 % reached: 1 - e^(-z wn t)(cos + ...) = 0.9, solved numerically.
    let f = |tau: f64| {
        1.0 - (-z * wn * tau).exp()
            * ((wd * tau).cos() + z / (1.0 - z * z).sqrt() * (wd * tau).sin())
            - 0.9
    };
    let (mut lo, mut hi) = (0.0, 0.3628);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    assert!(
        (s.response_time_90 - lo).abs() < 1e-3,
        "{} vs {lo}",
        s.response_time_90
    );
    assert_eq!(step_response(&t, &vec![0.0; t.len()], 1.0, 1.0), None);
}
