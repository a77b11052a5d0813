//! Metrics on synthetic signals with known answers.

use super::generic::{MaxAbs, RatioOfMeans, Stat, WindowStat};
use super::signal::{first_crossing, linear_fit, mean_from, peak_abs, step_response, value_at};
use crate::trace::Trace;

/// 0..10 s at 0.01 s: `a = 20 - 0.1 t`, `b = -2 t`.
fn ramps() -> Trace {
    let names = ["t", "a", "b"];
    let mut tr = Trace::new(names.iter().map(|s| s.to_string()).collect(), 1001);
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        tr.push_row(&[t, 20.0 - 0.1 * t, -2.0 * t]);
    }
    tr
}

#[test]
fn generic_metrics() {
    let tr = ramps();
    let m = MaxAbs::new("m", "b", 0.5, "A", "half the peak");
    assert!((super::Metric::evaluate(&m, &tr).value().unwrap() - 10.0).abs() < 1e-12);
    let w = WindowStat::new("w", "a", Stat::Min, 9.0, 1.0, "m/s", "min speed late");
    assert!((super::Metric::evaluate(&w, &tr).value().unwrap() - 19.0).abs() < 1e-12);
    let r = RatioOfMeans::new("r", "a", "a", 0.0, 0.0, 1.0, "-", "a/a");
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
