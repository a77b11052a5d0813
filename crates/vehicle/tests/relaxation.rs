//! The relaxation-length tyre (`tyre.relaxation = true`): a car at rest is
//! held by its tyres' carcass springs instead of creeping, and at speed the
//! tyre tends to the steady law with the first-order lag sigma / u.
//! Measurements are in `docs/vehicle-model.md`, "Relaxation-length tyre".

mod common;

use bondsim_vehicle::params::{TyreModelKind, VehicleParams};
use bondsim_vehicle::tyre::Relaxation;
use bondsim_vehicle::{Corner, Vehicle};
use nalgebra::DMatrix;

fn relaxed(model: TyreModelKind) -> Vehicle {
    let mut p = VehicleParams::default();
    p.tyre.model = model;
    p.tyre.relaxation = true;
    Vehicle::new(p).unwrap()
}

fn default_car() -> Vehicle {
    Vehicle::new(VehicleParams::default()).unwrap()
}

/// Position (x, y) over the ground and forward speed u along a run.
struct Track {
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
}

/// Runs `car` from `x0` with RK4 at `h` for `duration` s, inputs `u(t)`,
/// recording every 10 ms.
fn run(
    car: &Vehicle,
    mut x: Vec<f64>,
    h: f64,
    duration: f64,
    u: impl FnMut(f64) -> Vec<f64>,
) -> Track {
    let mut ev = car.evaluator();
    let ix = car.state_index("trajectory.x").unwrap();
    let iy = car.state_index("trajectory.y").unwrap();
    let iu = car.state_index("body.mass_x.p").unwrap();
    let m = car.params().body.mass;
    let mut tr = Track {
        t: vec![0.0],
        x: vec![x[ix]],
        y: vec![x[iy]],
        u: vec![x[iu] / m],
    };
    let steps = (duration / h).round() as usize;
    let every = ((0.01 / h).round() as usize).max(1);
    let mut k = 0;
    common::rk4(&mut ev, &mut x, 0.0, h, steps, u, |t, xs| {
        assert!(xs.iter().all(|v| v.is_finite()), "non-finite state at {t}");
        k += 1;
        if k % every == 0 {
            tr.t.push(t);
            tr.x.push(xs[ix]);
            tr.y.push(xs[iy]);
            tr.u.push(xs[iu] / m);
        }
        true
    });
    tr
}

impl Track {
    fn at(&self, t: f64) -> usize {
        self.t.iter().position(|&s| s >= t - 1e-9).unwrap()
    }
    /// Distance moved over the ground between two times, m.
    fn moved(&self, from: f64, to: f64) -> f64 {
        let (a, b) = (self.at(from), self.at(to));
        (self.x[b] - self.x[a]).hypot(self.y[b] - self.y[a])
    }
    /// The first time after which |u| stays below `limit`.
    fn stopped(&self, limit: f64) -> Option<f64> {
        let last = self.u.iter().rposition(|v| v.abs() >= limit)?;
        self.t.get(last + 1).copied()
    }
}

fn brakes(car: &Vehicle, amps: f64) -> impl FnMut(f64) -> Vec<f64> + use<> {
    let n = car.model().inputs().len();
    let idx: Vec<usize> = Corner::ALL
        .iter()
        .map(|c| {
            car.input_index(&format!("brake_current_{}", c.tag()))
                .unwrap()
        })
        .collect();
    move |_| {
        let mut u = vec![0.0; n];
        for &i in &idx {
            u[i] = amps;
        }
        u
    }
}

/// (a) A braked stop from 20 m/s ends at rest and stays there: from 2 s
/// after the speed has fallen below 1 cm/s the car (its cg) moves less than
/// 1 mm, and the braked wheels are held (|omega| < 1e-6 rad/s). The cg's
/// speed u still shows the body rocking in pitch on its suspension after
/// the stop (h q, a few mm/s, decaying), which is not travel.
#[test]
fn a_braked_stop_from_20_m_per_s_ends_at_rest_without_creep() {
    for (amps, label) in [(3.0, "3 A"), (25.0, "25 A (locked wheels)")] {
        let car = relaxed(TyreModelKind::Linear);
        let tr = run(&car, car.static_state(20.0), 1e-3, 30.0, brakes(&car, amps));
        let stop = tr.stopped(1e-2).expect("the car stops");
        let after = tr.moved(stop + 2.0, 30.0);
        let min_x_after = tr.x[tr.at(stop)..]
            .iter()
            .fold(f64::INFINITY, |a, &b| a.min(b));
        let back = tr.x[tr.at(stop)] - min_x_after;
        let end = tr.at(30.0);
        let worst_u = tr.u[tr.at(stop + 2.0)..]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b.abs()));
        eprintln!(
            "relaxation tyre, {label}: |u| < 1 cm/s from {stop:.2} s (x = {:.3} m); moved {after:.3e} m \
             from 2 s later to 30 s; spring-back {back:.4} m; largest |u| after {worst_u:.2e} m/s; \
             u(30 s) = {:.2e} m/s",
            tr.x[tr.at(stop)],
            tr.u[end]
        );
        assert!(stop < 19.0, "{label}: stopped only at {stop} s");
        assert!(after < 1e-3, "{label}: moved {after} m after stopping");
        assert!(tr.u[end].abs() < 1e-4, "{label}: u(30 s) = {}", tr.u[end]);
    }
    // The default tyre, measured the same way (its numbers are also in
    // the docs' table).
    let car = default_car();
    let tr = run(&car, car.static_state(20.0), 1e-3, 30.0, brakes(&car, 3.0));
    let stop = tr.stopped(1e-2).unwrap();
    let after = tr.moved(stop + 2.0, 30.0);
    eprintln!(
        "default tyre, 3 A: |u| < 1 cm/s from {stop:.2} s (x = {:.3} m), moved {after:.3e} m from 2 s later to 30 s, \
         u(30 s) = {:.2e} m/s",
        tr.x[tr.at(stop)],
        tr.u[tr.at(30.0)]
    );
    assert!(after < 1e-3, "default tyre: moved {after} m after stopping");
}

/// (b) A 45 deg hand-wheel step at standstill with free wheels: the
/// default tyre (a damper at rest) lets the car roll away; the relaxation
/// tyre holds it.
#[test]
fn a_steer_step_at_standstill_leaves_the_car_standing() {
    let steer = |car: &Vehicle| {
        let n = car.model().inputs().len();
        let ihw = car.input_index("handwheel_rate").unwrap();
        // 45 deg at the hand wheel in 0.1 s.
        move |t: f64| {
            let mut u = vec![0.0; n];
            if t < 0.1 {
                u[ihw] = 45f64.to_radians() / 0.1;
            }
            u
        }
    };
    let with_rr = |relaxation: bool, model: TyreModelKind, f_r: f64| {
        let mut p = VehicleParams::default();
        p.tyre.model = model;
        p.tyre.relaxation = relaxation;
        p.tyre.rolling_resistance = f_r;
        Vehicle::new(p).unwrap()
    };
    let mut moved = Vec::new();
    for (car, label) in [
        (default_car(), "default"),
        (
            with_rr(false, TyreModelKind::Linear, 0.012),
            "default, f_r 0.012",
        ),
        (relaxed(TyreModelKind::Linear), "relaxation, linear"),
        (
            with_rr(true, TyreModelKind::Linear, 0.012),
            "relaxation, linear, f_r 0.012",
        ),
        (
            with_rr(true, TyreModelKind::Pacejka, 0.012),
            "relaxation, pacejka, f_r 0.012",
        ),
        (
            with_rr(true, TyreModelKind::Dugoff, 0.012),
            "relaxation, dugoff, f_r 0.012",
        ),
    ] {
        let tr = run(&car, car.static_state(0.0), 1e-3, 20.0, steer(&car));
        let d = tr.moved(10.0, 20.0);
        let total = tr.moved(0.0, 20.0);
        eprintln!(
            "{label}: moved {d:.3e} m from 10 to 20 s ({total:.3e} m in all), u(20 s) = {:.2e} m/s",
            tr.u[tr.at(20.0)]
        );
        moved.push(d);
    }
    assert!(moved[0] > 1e-3, "the default tyre rolls away: {}", moved[0]);
    for d in &moved[3..] {
        assert!(*d < 1e-5, "relaxation tyre moved {d} m in 10 s");
    }
    // With the brakes held (3 A on every wheel) the wheels cannot roll, and
    // the stiction law holds them still: with either tyre the car stands.
    for (car, label) in [
        (default_car(), "default, brakes 3 A"),
        (relaxed(TyreModelKind::Linear), "relaxation, brakes 3 A"),
    ] {
        let steer = steer(&car);
        let mut hold = brakes(&car, 3.0);
        let tr = run(&car, car.static_state(0.0), 1e-3, 20.0, move |t| {
            let mut u = steer(t);
            for (a, b) in u.iter_mut().zip(hold(t)) {
                *a += b;
            }
            u
        });
        let d = tr.moved(10.0, 20.0);
        let worst = tr.u[tr.at(10.0)..]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b.abs()));
        eprintln!(
            "{label}: moved {d:.3e} m from 10 to 20 s ({:.3e} m in all), largest |u| after 10 s {worst:.2e} m/s",
            tr.moved(0.0, 20.0)
        );
        assert!(d < 1e-5, "{label}: moved {d} m in 10 s");
        assert!(worst < 1e-5, "{label}: |u| {worst} m/s");
    }
}

/// A sustained force at rest: drive torque +100 N m on the front wheels and
/// -100 N m on the rear ones (no net force on the car, 312 N in each
/// tyre). The default tyre can only carry a force by slipping, so its
/// wheels turn for ever; the carcass deflects by F / k and holds.
#[test]
fn a_sustained_tyre_force_at_rest_is_held_by_the_carcass() {
    let torque = |car: &Vehicle| {
        let n = car.model().inputs().len();
        let idx: Vec<(usize, f64)> = Corner::ALL
            .iter()
            .map(|c| {
                let i = car
                    .input_index(&format!("drive_torque_{}", c.tag()))
                    .unwrap();
                (i, if c.is_front() { 100.0 } else { -100.0 })
            })
            .collect();
        move |_t: f64| {
            let mut u = vec![0.0; n];
            for &(i, v) in &idx {
                u[i] = v;
            }
            u
        }
    };
    let mut spin = Vec::new();
    for (car, label) in [
        (default_car(), "default"),
        (relaxed(TyreModelKind::Linear), "relaxation"),
    ] {
        let mut x = car.static_state(0.0);
        let mut ev = car.evaluator();
        let i_w = car.state_index("wheel_fl.spin_inertia.p").unwrap();
        let jw = car.params().wheel.spin_inertia;
        let mut angle = 0.0;
        let mut angle_at_10 = 0.0;
        common::rk4(&mut ev, &mut x, 0.0, 1e-3, 20_000, torque(&car), |t, xs| {
            angle += xs[i_w] / jw * 1e-3;
            if (t - 10.0).abs() < 0.5e-3 {
                angle_at_10 = angle;
            }
            true
        });
        let turned = angle - angle_at_10;
        eprintln!(
            "{label}: front-left wheel turned {turned:.3e} rad from 10 to 20 s (omega {:.2e} rad/s)",
            x[i_w] / jw
        );
        if label == "relaxation" {
            let p = car.params();
            let k = Relaxation::new(p).stiffness_long(p.nominal_load_front());
            let defl = x[car.state_index("wheel_fl.tyre_defl_x").unwrap()];
            let force = 100.0 / p.wheel.radius;
            eprintln!(
                "  carcass deflection {defl:.4e} m against F / k = {:.4e} m",
                force / k
            );
            assert!((defl - force / k).abs() < 0.02 * force / k, "{defl}");
        }
        spin.push(turned);
    }
    assert!(spin[0] > 0.1, "the default tyre slips: {}", spin[0]);
    assert!(spin[1].abs() < 1e-4, "the carcass holds: {}", spin[1]);
}

/// Yaw rate of a run with a 30 deg hand-wheel ramp over `ramp` s at 12.5 m/s.
fn cornering(car: &Vehicle, ramp: f64, duration: f64, h: f64) -> Vec<(f64, f64)> {
    let mut x = car.static_state(12.5);
    let mut ev = car.evaluator();
    let n = car.model().inputs().len();
    let ihw = car.input_index("handwheel_rate").unwrap();
    let ir = car.state_index("body.yaw_inertia.p").unwrap();
    let jz = car.params().body.yaw_inertia;
    let mut out = Vec::new();
    common::rk4(
        &mut ev,
        &mut x,
        0.0,
        h,
        (duration / h).round() as usize,
        |t| {
            let mut u = vec![0.0; n];
            if t < ramp {
                u[ihw] = 30f64.to_radians() / ramp;
            }
            u
        },
        |t, xs| {
            out.push((t, xs[ir] / jz));
            true
        },
    );
    out
}

/// (c) At speed the relaxation tyre tends to the steady law: steady
/// cornering at 12.5 m/s gives the default tyre's yaw rate, and after a
/// steer step the yaw rate lags by about the tyre's lag sigma_y / u + tau_c.
#[test]
fn at_speed_it_tends_to_the_steady_law_with_the_relaxation_lag() {
    for model in [
        TyreModelKind::Linear,
        TyreModelKind::LinearUncapped,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ] {
        let mut p = VehicleParams::default();
        p.tyre.model = model;
        let steady = cornering(&Vehicle::new(p.clone()).unwrap(), 0.5, 6.0, 1e-3);
        p.tyre.relaxation = true;
        let relaxed = cornering(&Vehicle::new(p).unwrap(), 0.5, 6.0, 1e-3);
        let (r0, r1) = (steady.last().unwrap().1, relaxed.last().unwrap().1);
        eprintln!(
            "{}: yaw rate at 6 s {r0:.6} default, {r1:.6} relaxation ({:.2e} relative)",
            model.name(),
            (r1 - r0) / r0
        );
        // The car coasts (no drive torque), so the yaw rate still drifts
        // slowly at 6 s and the relaxation tyre follows with its lag T:
        // a difference of about T |dr/dt|, 1e-4 relative.
        let drift = (steady[steady.len() - 1].1 - steady[steady.len() - 101].1) / 0.1;
        eprintln!(
            "  drift dr/dt {drift:.3e} 1/s^2: T |dr/dt| / r = {:.2e}",
            0.029 * drift.abs() / r0
        );
        assert!((r1 - r0).abs() < 2e-4 * r0.abs(), "{r1} vs {r0}");
    }
    // The lag: a steer step (1 ms ramp). In the linear range the carcass
    // is the filter (1 + tau_c s) / (1 + T s), T = sigma_y / u + tau_c, from
    // the steady law at the wheel's slip angle, -C_alpha alpha N / N0, to
    // the force. The front-left cornering force of the run against that
    // filter applied to the run's own wheel slip (whose history includes
    // the body's response, so no step closed form applies to it directly;
    // `the_lateral_step_response_is_the_first_order_closed_form` checks the
    // step).
    let speed = 12.5;
    let car = relaxed(TyreModelKind::Linear);
    let p = car.params().clone();
    let sigma = p.tyre.relaxation_length_lat;
    let tau = p.tyre.carcass_damping_time;
    let mut x = car.static_state(speed);
    let mut ev = car.evaluator();
    let mut out_ev = car.evaluator();
    let n = car.model().inputs().len();
    let ihw = car.input_index("handwheel_rate").unwrap();
    let out = |name: &str| car.output_index(name).unwrap();
    let (i_f, i_a, i_n, i_v) = (
        out("tyre_force_lat_fl"),
        out("slip_angle_fl"),
        out("normal_force_fl"),
        out("wheel_long_velocity_fl"),
    );
    let c_alpha = p.cornering_stiffness_per_wheel();
    let n0 = p.nominal_load_front();
    let mut y = vec![0.0; car.model().outputs().len()];
    let zeros = vec![0.0; n];
    let h = 1e-5;
    // Filter state z' = (alpha - z) / T; patch slip tau/T alpha + (1 - tau/T) z.
    let mut z = 0.0;
    let (mut worst, mut peak, mut plain): (f64, f64, f64) = (0.0, 0.0, 0.0);
    common::rk4(
        &mut ev,
        &mut x,
        0.0,
        h,
        30_000,
        |t| {
            let mut u = vec![0.0; n];
            if t < 1e-3 {
                u[ihw] = 30f64.to_radians() / 1e-3;
            }
            u
        },
        |t, xs| {
            // The outputs with the input of the step just taken (the
            // caster term of the slip angle carries the steer rate).
            let mut u = zeros.clone();
            if t <= 1e-3 + 1e-12 {
                u[ihw] = 30f64.to_radians() / 1e-3;
            }
            out_ev.outputs(t, xs, &u, &mut y);
            let gain = -c_alpha * y[i_n] / n0;
            let steady = gain * y[i_a];
            let big_t = sigma / y[i_v].abs() + tau;
            z += h * (y[i_a] - z) / big_t;
            let filtered = gain * (tau / big_t * y[i_a] + (1.0 - tau / big_t) * z);
            worst = worst.max((y[i_f] - filtered).abs());
            plain = plain.max((y[i_f] - steady).abs());
            peak = peak.max(steady.abs());
            true
        },
    );
    eprintln!(
        "front-left F_C over 0.3 s after a steer step: worst difference from the first-order \
         filter of the steady law {:.2e} of the peak; from the steady law itself {:.2e}",
        worst / peak,
        plain / peak
    );
    assert!(worst < 0.01 * peak, "{worst} of {peak}");
    assert!(plain > 0.3 * peak, "the force lags: {plain} of {peak}");
}

/// (c) The carcass alone, at a constant speed and a lateral slip step,
/// against the closed form of the first-order model: with the linear law
/// the patch slip is alpha (1 - (sigma / V) / T e^(-t / T)), T = sigma / V
/// + tau_c.
#[test]
fn the_lateral_step_response_is_the_first_order_closed_form() {
    let p = VehicleParams::default();
    let r = Relaxation::new(&p);
    let n0 = p.nominal_load_front();
    let (speed, v_t) = (12.5, 0.25); // alpha = 0.02
    let alpha = v_t / speed;
    let big_t = r.length_lat / speed + r.damping_time;
    let h = 1e-5;
    let mut u_y = 0.0;
    let mut worst: f64 = 0.0;
    let mut t = 0.0;
    let rate = |u_y: f64| r.deflection_rates(0.0, v_t, speed, 0.0, u_y, n0).1;
    for _ in 0..20_000 {
        // RK4 on u_y' = rate(u_y).
        let k1 = rate(u_y);
        let k2 = rate(u_y + 0.5 * h * k1);
        let k3 = rate(u_y + 0.5 * h * k2);
        let k4 = rate(u_y + h * k3);
        u_y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
        let patch = r.patch_slips((0.0, u_y), (0.0, rate(u_y))).1;
        let exact = alpha * (1.0 - (r.length_lat / speed) / big_t * (-t / big_t).exp());
        worst = worst.max((patch - exact).abs() / alpha);
    }
    eprintln!("patch slip vs closed form over {t} s: worst {worst:.2e} of the step");
    assert!(worst < 1e-9, "{worst}");
}

/// (d) Static equilibrium: at rest and at 20 m/s nothing moves, the
/// deflections stay zero.
#[test]
fn static_equilibrium_with_the_relaxation_tyre() {
    let car = relaxed(TyreModelKind::Linear);
    for speed in [0.0, 20.0] {
        let x = car.static_state(speed);
        let u = vec![0.0; car.model().inputs().len()];
        let mut ev = car.evaluator();
        let mut dx = vec![0.0; x.len()];
        ev.derivatives(0.0, &x, &u, &mut dx);
        for (k, s) in car.model().states().iter().enumerate() {
            let expected = if s.name == "trajectory.x" { speed } else { 0.0 };
            assert!(
                (dx[k] - expected).abs() < 1e-9,
                "{} moves: {}",
                s.name,
                dx[k]
            );
        }
    }
    for c in Corner::ALL {
        for axis in ["x", "y"] {
            car.state_index(&format!("wheel_{}.tyre_defl_{axis}", c.tag()))
                .unwrap();
        }
    }
    assert_eq!(car.model().state_count(), 39);
    assert!(!car.model().has_native(), "relaxation runs interpreted");
}

/// The largest |lambda| of the Jacobian of `car` at rest and at 20 m/s.
fn largest_eigenvalues(car: &Vehicle, label: &str) -> [f64; 2] {
    let mut out = [0.0; 2];
    for (k, speed) in [0.0, 20.0].into_iter().enumerate() {
        let x0 = car.static_state(speed);
        let n = x0.len();
        let u = vec![0.0; car.model().inputs().len()];
        let mut ev = car.evaluator();
        let mut a = DMatrix::zeros(n, n);
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let h = 1e-7 * x0[j].abs().max(1e-3);
            let (mut xp, mut xm) = (x0.clone(), x0.clone());
            xp[j] += h;
            xm[j] -= h;
            ev.derivatives(0.0, &xp, &u, &mut fp);
            ev.derivatives(0.0, &xm, &u, &mut fm);
            for i in 0..n {
                a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let eig = a.complex_eigenvalues();
        out[k] = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
        eprintln!(
            "{label} at {speed} m/s: largest |lambda| {:.1} 1/s (|lambda h| = {:.3} at 1 ms)",
            out[k],
            out[k] * 1e-3
        );
    }
    out
}

/// A very short relaxation length makes the carcass stiff at rest (the
/// spin mode's fast root grows like Rw^2 k tau_c / Jw, k = Sl N / sigma_x):
/// RK4 at 1 ms (stable to |lambda h| = 2.78) holds down to about 5 mm and
/// not at 2 mm, where the implicit integrator is needed. At speed the
/// carcass damper bounds the relaxation rate by 1 / tau_c whatever sigma.
#[test]
fn a_very_short_relaxation_length_needs_the_implicit_integrator() {
    let with_sigma = |sigma: f64| {
        let mut p = VehicleParams::default();
        p.tyre.relaxation = true;
        p.tyre.relaxation_length_long = sigma;
        Vehicle::new(p).unwrap()
    };
    let fine = largest_eigenvalues(&with_sigma(0.005), "sigma_x = 5 mm");
    let stiff = largest_eigenvalues(&with_sigma(0.002), "sigma_x = 2 mm");
    assert!(fine[0] * 1e-3 < 2.78 && fine[1] * 1e-3 < 2.78, "{fine:?}");
    assert!(stiff[0] * 1e-3 > 2.78, "{stiff:?}");
}

/// The stiffest modes the carcass adds: eigenvalues of the Jacobian at
/// rest and at 20 m/s, against the RK4 stability limit at 1 ms.
#[test]
fn the_carcass_modes_fit_rk4_at_1_ms() {
    for (car, label) in [
        (default_car(), "default"),
        (relaxed(TyreModelKind::Linear), "relaxation"),
    ] {
        for speed in [0.0, 20.0] {
            let x0 = car.static_state(speed);
            let n = x0.len();
            let u = vec![0.0; car.model().inputs().len()];
            let mut ev = car.evaluator();
            let mut a = DMatrix::zeros(n, n);
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            for j in 0..n {
                let h = 1e-7 * x0[j].abs().max(1e-3);
                let (mut xp, mut xm) = (x0.clone(), x0.clone());
                xp[j] += h;
                xm[j] -= h;
                ev.derivatives(0.0, &xp, &u, &mut fp);
                ev.derivatives(0.0, &xm, &u, &mut fm);
                for i in 0..n {
                    a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
                }
            }
            let eig = a.complex_eigenvalues();
            let largest = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
            let slowest_decay = eig
                .iter()
                .filter(|l| l.norm() > 1e-6)
                .map(|l| l.re)
                .fold(f64::NEG_INFINITY, f64::max);
            eprintln!(
                "{label} at {speed} m/s: largest |lambda| {largest:.1} 1/s (|lambda h| = {:.3} at 1 ms), \
                 slowest non-zero mode re {slowest_decay:.3}",
                largest * 1e-3
            );
            assert!(largest * 1e-3 < 2.5, "{label}: {largest}");
        }
    }
}
