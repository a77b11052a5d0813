//! The brakes' stiction (`fragments::laws::BrakeFrictionLaw`): a braked
//! wheel loaded below the brake's capacity stays still, above it slips with
//! the kinetic Coulomb torque, and the law keeps RK4 at 1 ms stable.
//! Measurements are in `docs/vehicle-model.md`, "Brake".

mod common;

use bondsim_vehicle::params::VehicleParams;
use bondsim_vehicle::{Corner, Vehicle};
use nalgebra::DMatrix;

fn car() -> Vehicle {
    Vehicle::new(VehicleParams::default()).unwrap()
}

/// Inputs: `amps` on every brake and `torque(t)` as every wheel's drive
/// torque.
fn inputs(car: &Vehicle, amps: f64, torque: impl Fn(f64) -> f64) -> impl FnMut(f64) -> Vec<f64> {
    let n = car.model().inputs().len();
    let idx: Vec<(usize, usize)> = Corner::ALL
        .iter()
        .map(|c| {
            (
                car.input_index(&format!("brake_current_{}", c.tag()))
                    .unwrap(),
                car.input_index(&format!("drive_torque_{}", c.tag()))
                    .unwrap(),
            )
        })
        .collect();
    move |t| {
        let mut u = vec![0.0; n];
        for &(b, d) in &idx {
            u[b] = amps;
            u[d] = torque(t);
        }
        u
    }
}

fn spin_indices(car: &Vehicle) -> Vec<usize> {
    Corner::ALL
        .iter()
        .map(|c| {
            car.state_index(&format!("wheel_{}.spin_inertia.p", c.tag()))
                .unwrap()
        })
        .collect()
}

/// The case: 100 N m of drive torque on each wheel of a car at rest
/// with 3 A on every brake (capacity 346 N m). The former regularised law
/// T_c tanh(omega / omega_stick) needed omega = omega_stick atanh(T / T_c) =
/// 0.89 rad/s to carry the torque; the stiction law holds the wheel still.
#[test]
fn a_braked_wheel_below_capacity_stays_still() {
    let car = car();
    let p = car.params().clone();
    let capacity = p.brake_torque_per_amp() * 3.0;
    let old_creep = p.brake.stick_speed * (100.0 / capacity).atanh();
    let spins = spin_indices(&car);
    let ix = car.state_index("trajectory.x").unwrap();
    let jw = p.wheel.spin_inertia;
    let mut x = car.static_state(0.0);
    let mut ev = car.evaluator();
    let mut worst: f64 = 0.0;
    let mut turned = [0.0f64; 4];
    common::rk4(
        &mut ev,
        &mut x,
        0.0,
        1e-3,
        10_000,
        inputs(&car, 3.0, |_| 100.0),
        |t, xs| {
            for (k, &s) in spins.iter().enumerate() {
                turned[k] += xs[s] / jw * 1e-3;
                if t >= 1.0 {
                    worst = worst.max((xs[s] / jw).abs());
                }
            }
            true
        },
    );
    eprintln!(
        "capacity {capacity:.1} N m, load 100 N m: largest |omega| after 1 s {worst:.2e} rad/s \
         (the tanh law: {old_creep:.3} rad/s); wheels turned {turned:.2?} rad in 10 s; car moved {:.2e} m",
        x[ix]
    );
    assert!(worst < 1e-6, "{worst} rad/s");
    assert!(turned.iter().all(|a| a.abs() < 1e-3), "{turned:?}");
    assert!(x[ix].abs() < 1e-4, "the car moved {} m", x[ix]);
}

/// A drive torque rising at 100 N m/s against 3 A of brake: each wheel
/// stays still until the torque reaches the capacity T_c = 346.3 N m, then
/// breaks away.
#[test]
fn a_braked_wheel_breaks_away_at_the_capacity() {
    let car = car();
    let p = car.params().clone();
    let capacity = p.brake_torque_per_amp() * 3.0;
    let spins = spin_indices(&car);
    let jw = p.wheel.spin_inertia;
    let mut x = car.static_state(0.0);
    let mut ev = car.evaluator();
    let mut breakaway = None;
    common::rk4(
        &mut ev,
        &mut x,
        0.0,
        1e-3,
        5_000,
        inputs(&car, 3.0, |t| 100.0 * t),
        |t, xs| {
            if breakaway.is_none() && xs[spins[0]] / jw > 1e-3 {
                breakaway = Some(t);
            }
            true
        },
    );
    let t_b = breakaway.expect("the wheel breaks away");
    eprintln!(
        "break-away at {t_b:.3} s, drive torque {:.1} N m against the capacity {capacity:.1} N m",
        100.0 * t_b
    );
    assert!(
        (100.0 * t_b - capacity).abs() < 0.01 * capacity,
        "broke away at {} N m",
        100.0 * t_b
    );
}

/// Sliding (|omega| >= 2 omega_stick) the brake takes exactly the kinetic
/// torque T_c sign(omega), whatever the other torques: p_w' = T_drive -
/// Rw F_L - T_c sign(omega), at a rolling car (20 m/s) with the wheel
/// turning slower, faster and backwards.
#[test]
fn a_sliding_brake_takes_the_kinetic_coulomb_torque() {
    let car = car();
    let p = car.params().clone();
    let n_in = car.model().inputs().len();
    let n_out = car.model().outputs().len();
    let spin = car.state_index("wheel_fl.spin_inertia.p").unwrap();
    let i_f = car.output_index("tyre_force_long_fl").unwrap();
    let jw = p.wheel.spin_inertia;
    let mut ev = car.evaluator();
    for (amps, omega, drive) in [
        (3.0, 40.0, 0.0),
        (3.0, 6.5, -2000.0),
        (10.0, 70.0, 500.0),
        (1.0, -20.0, 800.0),
        (30.0, 10.0, 0.0),
    ] {
        let mut x = car.static_state(20.0);
        x[spin] = jw * omega;
        let mut u = vec![0.0; n_in];
        for c in Corner::ALL {
            u[car
                .input_index(&format!("brake_current_{}", c.tag()))
                .unwrap()] = amps;
        }
        u[car.input_index("drive_torque_fl").unwrap()] = drive;
        let mut dx = vec![0.0; x.len()];
        let mut y = vec![0.0; n_out];
        ev.derivatives(0.0, &x, &u, &mut dx);
        ev.outputs(0.0, &x, &u, &mut y);
        let capacity = p.brake_torque_per_amp() * amps;
        let expected = drive - p.wheel.radius * y[i_f] - capacity * omega.signum();
        assert!(
            (dx[spin] - expected).abs() < 1e-9 * capacity,
            "{amps} A, omega {omega}, drive {drive}: p' = {} against {expected}",
            dx[spin]
        );
    }
}

/// The largest |lambda| of the Jacobian at `x0` with inputs `u`.
fn largest_eigenvalue(car: &Vehicle, x0: &[f64], u: &[f64]) -> f64 {
    let n = x0.len();
    let mut ev = car.evaluator();
    let mut a = DMatrix::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-7 * x0[j].abs().max(1e-3);
        let (mut xp, mut xm) = (x0.to_vec(), x0.to_vec());
        xp[j] += h;
        xm[j] -= h;
        ev.derivatives(0.0, &xp, u, &mut fp);
        ev.derivatives(0.0, &xm, u, &mut fm);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    // A bounded Schur iteration: nalgebra's `complex_eigenvalues` loops
    // for ever on some of these matrices (the held wheels' rows are exactly
    // decoupled).
    nalgebra::linalg::Schur::try_new(a, 1e-14, 100_000)
        .expect("the Schur iteration converges")
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// The stick band's slope T_c / (omega_stick Jw) is the law's stiffest
/// mode (as for the former tanh law): at rest with the brakes held it stays
/// inside RK4's stability limit |lambda h| < 2.78 at 1 ms up to 40 A; with
/// the default tyre's viscous slope at rest (1073 1/s) it is never added,
/// because a held wheel's momentum obeys p' = -(T_c / omega_stick) omega
/// alone.
#[test]
fn the_stick_band_fits_rk4_at_1_ms() {
    let car = car();
    let p = car.params().clone();
    for amps in [3.0, 30.0, 40.0] {
        let u = inputs(&car, amps, |_| 0.0)(0.0);
        let at_rest = largest_eigenvalue(&car, &car.static_state(0.0), &u);
        let rolling = largest_eigenvalue(&car, &car.static_state(20.0), &u);
        let slope = p.brake_torque_per_amp() * amps / (p.brake.stick_speed * p.wheel.spin_inertia);
        eprintln!(
            "{amps} A: largest |lambda| {at_rest:.1} 1/s at rest (stick slope {slope:.1}), \
             {rolling:.1} 1/s at 20 m/s; |lambda h| at 1 ms {:.3} / {:.3}",
            at_rest * 1e-3,
            rolling * 1e-3
        );
        assert!(at_rest * 1e-3 < 2.78 && rolling * 1e-3 < 2.78);
    }
}
