//! Convergence-order, stiffness and interval tests of the three methods.

use super::*;

/// y' = -(y - sin t) + cos t, y(0) = 1; solution y = sin t + exp(-t).
/// Non-autonomous, so the Rosenbrock time-derivative term is exercised.
struct Forced {
    max_t: f64,
}

impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.max_t = self.max_t.max(t);
        dx[0] = -(x[0] - t.sin()) + t.cos();
    }
}

fn exact(t: f64) -> f64 {
    t.sin() + (-t).exp()
}

/// Robertson's chemical kinetics, the classic stiff test.
struct Robertson;

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        dy[2] = 3e7 * y[1] * y[1];
    }
}

/// Stiff linear system with eigenvalues -1 and -1e5.
struct StiffLinear;

impl OdeSystem for StiffLinear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0];
        dx[1] = -1e5 * (x[1] - x[0]);
    }
}

const T_END: f64 = 4.0;

fn order(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn rk4_order_is_four() {
    let mut errs = Vec::new();
    for n in [10, 20, 40, 80] {
        let mut rk = Rk4::new(1, T_END / n as f64).unwrap();
        let mut x = [1.0];
        rk.integrate(&mut Forced { max_t: 0.0 }, 0.0, T_END, &mut x)
            .unwrap();
        assert_eq!(rk.stats().accepted, n as u64);
        errs.push((x[0] - exact(T_END)).abs());
    }
    for p in order(&errs) {
        assert!((p - 4.0).abs() < 0.2, "rk4 order {p}, errors {errs:?}");
    }
}

#[test]
fn dopri5_order_is_five() {
    // Over a longer span the asymptotic regime is reached at step sizes
    // whose errors stay well above rounding.
    let t_end = 10.0;
    let mut errs = Vec::new();
    for n in [64, 128, 256] {
        let mut dp = Dopri5::new(1, &IntegratorSettings::default()).unwrap();
        let h = t_end / n as f64;
        let mut x = [1.0];
        let mut sys = Forced { max_t: 0.0 };
        for k in 0..n {
            dp.single_step(&mut sys, k as f64 * h, h, &mut x).unwrap();
        }
        errs.push((x[0] - exact(t_end)).abs());
    }
    for p in order(&errs) {
        assert!((p - 5.0).abs() < 0.4, "dopri5 order {p}, errors {errs:?}");
    }
}

#[test]
fn ros34pw2_order_is_three() {
    let mut errs = Vec::new();
    for n in [10, 20, 40, 80] {
        let mut ros = Ros34pw2::new(1, &IntegratorSettings::default()).unwrap();
        let h = T_END / n as f64;
        let mut x = [1.0];
        let mut sys = Forced { max_t: 0.0 };
        for k in 0..n {
            ros.single_step(&mut sys, k as f64 * h, h, &mut x).unwrap();
        }
        errs.push((x[0] - exact(T_END)).abs());
    }
    for p in order(&errs) {
        assert!(
            (p - 3.0).abs() < 0.25,
            "ros34pw2 order {p}, errors {errs:?}"
        );
    }
}

#[test]
fn adaptive_methods_meet_tolerance_and_tighten_with_it() {
    for kind in [IntegratorKind::Dopri5, IntegratorKind::Implicit] {
        let mut last = f64::INFINITY;
        for tol in [1e-4, 1e-6, 1e-8] {
            let s = IntegratorSettings {
                kind,
                rtol: tol,
                atol: tol,
                ..Default::default()
            };
            let mut integ = AnyIntegrator::new(&s, 1).unwrap();
            let mut x = [1.0];
            integ
                .integrate(&mut Forced { max_t: 0.0 }, 0.0, T_END, &mut x)
                .unwrap();
            let e = (x[0] - exact(T_END)).abs();
            assert!(e < 50.0 * tol, "{kind:?} tol {tol}: error {e}");
            assert!(e < last, "{kind:?}: error did not shrink with tol");
            last = e;
        }
    }
}

#[test]
fn never_evaluates_past_t1_and_lands_on_it() {
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::Dopri5,
        IntegratorKind::Implicit,
    ] {
        let s = IntegratorSettings {
            kind,
            step: 0.3,
            ..Default::default()
        };
        let mut integ = AnyIntegrator::new(&s, 1).unwrap();
        let mut x = [1.0];
        let mut t = 0.0;
        // Pieces of awkward lengths, as between controller ticks and
        // driver breakpoints.
        for t1 in [0.1, 0.1000001, 0.77, 1.0, 2.5, 2.5, std::f64::consts::PI] {
            let mut sys = Forced {
                max_t: f64::NEG_INFINITY,
            };
            integ.integrate(&mut sys, t, t1, &mut x).unwrap();
            if t1 > t {
                assert!(
                    sys.max_t <= t1,
                    "{kind:?} evaluated f at {} > {t1}",
                    sys.max_t
                );
            }
            t = t1;
        }
        let e = (x[0] - exact(std::f64::consts::PI)).abs();
        assert!(e < 1e-3, "{kind:?}: error {e}");
    }
}

#[test]
fn implicit_beats_dopri5_on_robertson() {
    let s = IntegratorSettings {
        rtol: 1e-6,
        atol: 1e-10,
        step: 1e-6,
        max_steps: 10_000_000,
        ..Default::default()
    };
    let mut dp = Dopri5::new(3, &s).unwrap();
    let mut ros = Ros34pw2::new(3, &s).unwrap();
    let mut x_dp = [1.0, 0.0, 0.0];
    let mut x_ros = [1.0, 0.0, 0.0];
    dp.integrate(&mut Robertson, 0.0, 40.0, &mut x_dp).unwrap();
    ros.integrate(&mut Robertson, 0.0, 40.0, &mut x_ros)
        .unwrap();
    // Reference values at t = 40 (Hairer & Wanner).
    let reference = [0.715_827_068_7, 9.185_534_765e-6, 0.284_163_745_7];
    for (x, r) in [x_dp, x_ros].iter().flat_map(|x| x.iter().zip(reference)) {
        assert!((x - r).abs() < 1e-4 * r.abs().max(1e-5), "{x} vs {r}");
    }
    let (n_dp, n_ros) = (dp.stats().accepted, ros.stats().accepted);
    assert!(
        n_dp > 50 * n_ros,
        "dopri5 {n_dp} steps vs implicit {n_ros} steps"
    );
}

#[test]
fn implicit_beats_dopri5_on_stiff_linear() {
    let s = IntegratorSettings {
        rtol: 1e-6,
        atol: 1e-9,
        max_steps: 10_000_000,
        ..Default::default()
    };
    let mut dp = Dopri5::new(2, &s).unwrap();
    let mut ros = Ros34pw2::new(2, &s).unwrap();
    let mut a = [1.0, 0.0];
    let mut b = [1.0, 0.0];
    dp.integrate(&mut StiffLinear, 0.0, 10.0, &mut a).unwrap();
    ros.integrate(&mut StiffLinear, 0.0, 10.0, &mut b).unwrap();
    let e = (-10.0f64).exp();
    assert!((a[0] - e).abs() < 1e-7, "dopri5 {} vs {e}", a[0]);
    assert!((b[0] - e).abs() < 1e-7, "ros34pw2 {} vs {e}", b[0]);
    assert!(dp.stats().accepted > 100 * ros.stats().accepted);
}

#[test]
fn bad_arguments_are_typed_errors() {
    assert!(matches!(Rk4::new(1, 0.0), Err(IntegratorError::Setting(_))));
    assert!(matches!(
        Rk4::new(1, f64::NAN),
        Err(IntegratorError::Setting(_))
    ));
    let bad = IntegratorSettings {
        rtol: -1.0,
        ..Default::default()
    };
    assert!(Dopri5::new(1, &bad).is_err());
    assert!(Ros34pw2::new(1, &bad).is_err());
    let mut rk = Rk4::new(2, 0.1).unwrap();
    let mut x = [1.0];
    assert!(matches!(
        rk.integrate(&mut Forced { max_t: 0.0 }, 0.0, 1.0, &mut x),
        Err(IntegratorError::DimensionMismatch { .. })
    ));
    let mut rk = Rk4::new(1, 0.1).unwrap();
    assert!(matches!(
        rk.integrate(&mut Forced { max_t: 0.0 }, 1.0, 0.0, &mut x),
        Err(IntegratorError::InvalidInterval { .. })
    ));
}

#[test]
fn max_steps_is_reported() {
    let s = IntegratorSettings {
        max_steps: 10,
        ..Default::default()
    };
    let mut dp = Dopri5::new(2, &s).unwrap();
    let mut x = [1.0, 0.0];
    let r = dp.integrate(&mut StiffLinear, 0.0, 10.0, &mut x);
    assert!(
        matches!(r, Err(IntegratorError::MaxStepsExceeded { .. })),
        "{r:?}"
    );
}

/// f(x) = NaN after t = 0.5.
struct Blowup;

impl OdeSystem for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = if t > 0.5 { f64::NAN } else { 1.0 };
    }
}

#[test]
fn non_finite_is_reported() {
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::Dopri5,
        IntegratorKind::Implicit,
    ] {
        let s = IntegratorSettings {
            kind,
            ..Default::default()
        };
        let mut integ = AnyIntegrator::new(&s, 1).unwrap();
        let mut x = [0.0];
        let r = integ.integrate(&mut Blowup, 0.0, 1.0, &mut x);
        assert!(r.is_err(), "{kind:?}: {r:?}");
    }
}

#[test]
fn dense_lu_matches_nalgebra() {
    let n = 6;
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 0.5 } else { 0.0 };
        }
    }
    let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
    let expected = m
        .clone()
        .lu()
        .solve(&nalgebra::DVector::from_vec(b.clone()))
        .unwrap();
    let mut lu = DenseLu::new(n);
    for i in 0..n {
        for j in 0..n {
            lu.matrix_mut()[(i, j)] = m[(i, j)];
        }
    }
    assert!(lu.factorize());
    let mut x = b;
    lu.solve_in_place(&mut x);
    for i in 0..n {
        assert!((x[i] - expected[i]).abs() < 1e-10);
    }
    let mut sing = DenseLu::new(2);
    sing.matrix_mut().fill(1.0);
    assert!(!sing.factorize());
}

#[test]
fn reset_repeats_bit_for_bit() {
    let s = IntegratorSettings {
        kind: IntegratorKind::Dopri5,
        ..Default::default()
    };
    let mut integ = AnyIntegrator::new(&s, 1).unwrap();
    let run = |integ: &mut AnyIntegrator| {
        let mut x = [1.0];
        integ
            .integrate(&mut Forced { max_t: 0.0 }, 0.0, 3.0, &mut x)
            .unwrap();
        x[0]
    };
    let a = run(&mut integ);
    integ.reset();
    let b = run(&mut integ);
    assert_eq!(a.to_bits(), b.to_bits());
}

/// x'' = -x as a first-order system; exact x = cos t, v = -sin t.
struct Oscillator;

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -x[0];
    }
}

fn settings(kind: IntegratorKind) -> IntegratorSettings {
    IntegratorSettings {
        kind,
        step: 1e-2,
        rtol: 1e-9,
        atol: 1e-12,
        ..Default::default()
    }
}

#[test]
fn stepping_repeats_integrate_bit_for_bit() {
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::Dopri5,
        IntegratorKind::Implicit,
    ] {
        let s = settings(kind);
        let mut whole = AnyIntegrator::new(&s, 2).unwrap();
        let mut x = [1.0, 0.0];
        whole.integrate(&mut Oscillator, 0.0, 3.0, &mut x).unwrap();
        let mut solver = Solver::new(&s, 0.0, &[1.0, 0.0]).unwrap();
        let mut n = 0;
        while solver.t() < 3.0 {
            solver.step(&mut Oscillator, 3.0).unwrap();
            n += 1;
        }
        assert_eq!(solver.t(), 3.0, "{kind:?}");
        if kind != IntegratorKind::Rk4 {
            // RK4's integrate splits [0, 3] into equal steps; the solver
            // takes full steps. The adaptive ones follow one controller.
            assert_eq!(solver.state(), x, "{kind:?}");
            assert_eq!(solver.stats(), whole.stats(), "{kind:?}");
        }
        assert!((solver.state()[0] - 3f64.cos()).abs() < 1e-6, "{kind:?}");
        assert_eq!(n as u64, solver.stats().accepted, "{kind:?}");
        assert_eq!(solver.dense_evaluations(), n as u64 + 1);
    }
}

#[test]
fn dense_output_is_accurate_within_each_step() {
    for (kind, tol) in [
        (IntegratorKind::Rk4, 1e-8),
        (IntegratorKind::Dopri5, 1e-6),
        (IntegratorKind::Implicit, 1e-5),
    ] {
        let mut solver = Solver::new(&settings(kind), 0.0, &[1.0, 0.0]).unwrap();
        let mut out = [0.0; 2];
        let mut worst = 0.0f64;
        while solver.t() < 2.0 {
            solver.step(&mut Oscillator, 2.0).unwrap();
            let (a, b) = solver.last_step();
            for q in [0.0, 0.25, 0.5, 0.75, 1.0] {
                let t = a + q * (b - a);
                solver.interpolate(t, &mut out).unwrap();
                worst = worst
                    .max((out[0] - t.cos()).abs())
                    .max((out[1] + t.sin()).abs());
            }
            // The ends are the step's own states.
            solver.interpolate(b, &mut out).unwrap();
            assert_eq!(out, solver.state());
        }
        assert!(worst < tol, "{kind:?}: {worst}");
        let (a, b) = solver.last_step();
        assert!(matches!(
            solver.interpolate(b + 1.0, &mut out),
            Err(IntegratorError::OutsideStep { .. })
        ));
        assert!(solver.interpolate(a - 1.0, &mut out).is_err());
        assert!(solver.interpolate(a, &mut [0.0; 3]).is_err());
    }
}

#[test]
fn solver_restarts_after_set_state_and_checks_sizes() {
    let s = settings(IntegratorKind::Dopri5);
    let mut solver = Solver::new(&s, 0.0, &[1.0, 0.0]).unwrap();
    solver.step(&mut Oscillator, 1.0).unwrap();
    solver.set_state(5.0, &[0.0, 1.0]).unwrap();
    assert_eq!(solver.last_step(), (5.0, 5.0));
    while solver.t() < 6.0 {
        solver.step(&mut Oscillator, 6.0).unwrap();
    }
    // x = sin(t - 5).
    assert!((solver.state()[0] - 1f64.sin()).abs() < 1e-7);
    assert!(solver.set_state(0.0, &[1.0]).is_err());
    assert!(solver.step(&mut Decay1, 7.0).is_err());
    assert_eq!(solver.step(&mut Oscillator, 0.0).unwrap(), 6.0);
    assert!(Solver::new(&s, f64::NAN, &[1.0, 0.0]).is_err());
}

/// One state; only its dimension matters.
struct Decay1;

impl OdeSystem for Decay1 {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0];
    }
}
