//! Physical checks of the assembled (bond-graph-derived) vehicle model.

mod common;

use bondsim_vehicle::params::VehicleParams;
use bondsim_vehicle::{Corner, FragmentOptions, Vehicle};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn car() -> Vehicle {
    Vehicle::new(VehicleParams::default()).unwrap()
}

fn zero_inputs(car: &Vehicle) -> Vec<f64> {
    vec![0.0; car.model().inputs().len()]
}

#[test]
fn static_equilibrium_at_rest_and_cruising() {
    let car = car();
    let p = car.params().clone();
    let l = p.wheelbase();
    let g = p.environment.gravity;
    let front = p.body.mass * g * p.body.cg_to_rear_axle / (2.0 * l) + p.wheel.unsprung_mass * g;
    let rear = p.body.mass * g * p.body.cg_to_front_axle / (2.0 * l) + p.wheel.unsprung_mass * g;
    for speed in [0.0, 20.0] {
        let x = car.static_state(speed);
        let u = zero_inputs(&car);
        let mut ev = car.evaluator();
        let mut dx = vec![0.0; x.len()];
        ev.derivatives(0.0, &x, &u, &mut dx);
        for (k, s) in car.model().states().iter().enumerate() {
            if s.name == "trajectory.x" {
                assert!((dx[k] - speed).abs() < 1e-9);
                continue;
            }
            assert!(dx[k].abs() < 1e-9, "{} moves: {}", s.name, dx[k]);
        }
        let mut y = vec![0.0; car.model().outputs().len()];
        ev.outputs(0.0, &x, &u, &mut y);
        let az = y[car.output_index("az").unwrap()];
        assert!(az.abs() < 1e-9, "vertical cg acceleration at rest {az}");
        for c in Corner::ALL {
            let n = y[car
                .output_index(&format!("normal_force_{}", c.tag()))
                .unwrap()];
            let expected = if c.is_front() { front } else { rear };
            assert!(
                (n - expected).abs() < 1e-9 * expected,
                "{c:?}: {n} vs {expected}"
            );
        }
        // And it stays there for 2 s of simulation.
        let mut xs = x.clone();
        common::rk4(
            &mut ev,
            &mut xs,
            0.0,
            1e-3,
            2000,
            |_| u.clone(),
            |_, _| true,
        );
        let ix = car.state_index("trajectory.x").unwrap();
        for k in 0..xs.len() {
            if k == ix {
                continue;
            }
            assert!(
                (xs[k] - x[k]).abs() < 1e-9 * x[k].abs().max(1.0),
                "{}: {} -> {}",
                car.model().states()[k].name,
                x[k],
                xs[k]
            );
        }
    }
}

#[test]
fn energy_is_conserved_without_dissipation_and_sources() {
    // The hold loop of the steering motor is a source (a servo), so it goes
    // too.
    let mut params = VehicleParams::default();
    params.steering.hold_stiffness = 0.0;
    let car = Vehicle::with_options(params, FragmentOptions::conservative()).unwrap();
    let p = car.params().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = car.static_state(0.0);
    // Random initial momenta of every inertia; springs at rest length.
    for (k, s) in car.model().states().iter().enumerate() {
        let r: f64 = rng.random_range(-1.0..1.0);
        x[k] = match s.name.as_str() {
            "body.mass_x.p" => p.body.mass * (15.0 + 5.0 * r),
            n if n.starts_with("body.mass") => p.body.mass * 0.5 * r,
            "body.roll_inertia.p" => p.body.roll_inertia * 0.5 * r,
            "body.pitch_inertia.p" => p.body.pitch_inertia * 0.5 * r,
            "body.yaw_inertia.p" => p.body.yaw_inertia * 0.3 * r,
            n if n.ends_with("unsprung_mass.p") => p.wheel.unsprung_mass * 0.3 * r,
            n if n.ends_with("spin_inertia.p") => p.wheel.spin_inertia * 40.0 * (1.0 + 0.2 * r),
            "steering.motor_inertia.p" => p.steering.motor_inertia * 5.0 * r,
            // Tyres compressed a little so they stay in contact.
            n if n.ends_with("tyre_spring.q") => 0.01,
            _ => 0.0,
        };
    }
    let u = zero_inputs(&car);
    let h0 = car.model().energy(&x);
    let mut ev = car.evaluator();
    let mut worst: f64 = 0.0;
    common::rk4(
        &mut ev,
        &mut x,
        0.0,
        1e-4,
        100_000,
        |_| u.clone(),
        |_, xs| {
            let h = car.model().energy(xs);
            worst = worst.max(((h - h0) / h0).abs());
            true
        },
    );
    eprintln!("largest relative energy change over 10 s: {worst:e}");
    assert!(worst < 1e-6, "relative energy drift {worst:e} over 10 s");
    // The power balance is exact at every state, too.
    let pb = ev.power_balance(0.0, &x, &u);
    assert!(pb.stored_rate.abs() < 1e-9 * h0, "{}", pb.stored_rate);
}

/// Numerical Jacobian of f about the static state at rest.
fn jacobian(car: &Vehicle, x0: &[f64]) -> DMatrix<f64> {
    let n = car.model().energy_state_count();
    let u = zero_inputs(car);
    let mut ev = car.evaluator();
    let mut a = DMatrix::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; x0.len()], vec![0.0; x0.len()]);
    for j in 0..n {
        let h = 1e-6 * x0[j].abs().max(1e-3);
        let mut xp = x0.to_vec();
        let mut xm = x0.to_vec();
        xp[j] += h;
        xm[j] -= h;
        ev.derivatives(0.0, &xp, &u, &mut fp);
        ev.derivatives(0.0, &xm, &u, &mut fm);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    a
}

#[test]
fn heave_and_wheel_hop_modes_match_the_quarter_car() {
    // Linearised about straight driving at the demo speed, and at rest.
    for speed in [12.5, 0.0] {
        modes_at(speed);
    }
}

fn modes_at(speed: f64) {
    let car = car();
    let p = car.params().clone();
    let x0 = car.static_state(speed);
    let a = jacobian(&car, &x0);
    let eig = a.complex_eigenvalues();
    let mut freqs: Vec<f64> = eig
        .iter()
        .filter(|l| l.im > 1e-6)
        .map(|l| l.norm() / (2.0 * std::f64::consts::PI))
        .collect();
    freqs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    // Quarter-car estimates.
    let l = p.wheelbase();
    let k_eff = p.suspension.stiffness * p.wheel.tyre_stiffness
        / (p.suspension.stiffness + p.wheel.tyre_stiffness);
    let m_front = p.body.mass * p.body.cg_to_rear_axle / (2.0 * l);
    let m_rear = p.body.mass * p.body.cg_to_front_axle / (2.0 * l);
    let f_front = (k_eff / m_front).sqrt() / (2.0 * std::f64::consts::PI);
    let f_rear = (k_eff / m_rear).sqrt() / (2.0 * std::f64::consts::PI);
    let f_hop = ((p.suspension.stiffness + p.wheel.tyre_stiffness) / p.wheel.unsprung_mass).sqrt()
        / (2.0 * std::f64::consts::PI);
    eprintln!(
        "modal frequencies (Hz): {freqs:?}; quarter car {f_front:.3}/{f_rear:.3} and {f_hop:.3}"
    );
    // Body modes (heave, pitch, roll) between 0.8 and 1.6 Hz; one near the
    // front and one near the rear quarter-car frequency.
    let body: Vec<f64> = freqs
        .iter()
        .copied()
        .filter(|f| *f > 0.5 && *f < 3.0)
        .collect();
    assert!(body.len() >= 2, "{freqs:?}");
    assert!(
        body.iter().any(|f| (f - f_front).abs() < 0.1),
        "{body:?} vs {f_front}"
    );
    assert!(body.iter().all(|f| *f > 0.8 && *f < 1.7), "{body:?}");
    // Four wheel-hop modes near 10.4 Hz.
    let hop: Vec<f64> = freqs
        .iter()
        .copied()
        .filter(|f| *f > 8.0 && *f < 13.0)
        .collect();
    assert_eq!(hop.len(), 4, "{freqs:?}");
    for f in hop {
        assert!((f - f_hop).abs() < 0.3, "{f} vs {f_hop}");
    }
    assert!((f_hop - 10.4).abs() < 0.1);
}

#[test]
fn steady_cornering_matches_the_linear_bicycle_model() {
    let car = car();
    let p = car.params().clone();
    let u_speed = 12.5;
    let mut x = car.static_state(u_speed);
    let mut ev = car.evaluator();
    let ihw = car.input_index("handwheel_rate").unwrap();
    // Hand wheel to 30 deg over 0.5 s, then held.
    let hw_rate = 30f64.to_radians() / 0.5;
    let n_in = car.model().inputs().len();
    let input = move |t: f64| {
        let mut u = vec![0.0; n_in];
        if t < 0.5 {
            u[ihw] = hw_rate;
        }
        u
    };
    assert!(common::rk4(
        &mut ev,
        &mut x,
        0.0,
        1e-3,
        6000,
        input,
        |_, _| true
    ));
    let mut y = vec![0.0; car.model().outputs().len()];
    ev.outputs(6.0, &x, &vec![0.0; n_in], &mut y);
    let r = y[car.output_index("yaw_rate").unwrap()];
    let delta = y[car.output_index("delta").unwrap()];
    let speed = y[car.output_index("u").unwrap()];
    let l = p.wheelbase();
    let c_axle = p.tyre.cornering_stiffness_per_axle;
    let k = p.body.mass / l * (p.body.cg_to_rear_axle / c_axle - p.body.cg_to_front_axle / c_axle);
    let r_bicycle = speed * delta / (l + k * speed * speed);
    let neutral = speed * delta / l;
    eprintln!("r = {r}, bicycle {r_bicycle}, neutral {neutral}, delta {delta}, U {speed}");
    assert!(k > 0.0, "Table 1 is understeer");
    assert!(r < neutral);
    assert!(
        (r - r_bicycle).abs() < 0.03 * r_bicycle,
        "{r} vs {r_bicycle}"
    );
    // The attitude outputs. Hand-wheel angle: the integral of the rate.
    let out = |n: &str| y[car.output_index(n).unwrap()];
    assert!((out("steering_wheel_angle") - 30f64.to_radians()).abs() < 1e-9);
    assert!((out("sideslip") - out("v").atan2(out("u"))).abs() < 1e-15);
    // Roll in a left turn: left side up (positive), by the quasi-static
    // balance m ay h = 4 k_e (t/2)^2 phi, k_e = springs and tyres in series.
    let k_e = p.suspension.stiffness * p.wheel.tyre_stiffness
        / (p.suspension.stiffness + p.wheel.tyre_stiffness);
    let half = 0.5 * p.body.track;
    let phi = p.body.mass * out("ay") * p.body.cg_height / (4.0 * k_e * half * half);
    eprintln!("roll {} vs quasi-static {phi}", out("roll"));
    assert!(phi > 0.0 && (out("roll") - phi).abs() < 0.05 * phi);
}

#[test]
fn hard_stop_with_locked_wheels_ends_at_rest() {
    let car = car();
    let mut x = car.static_state(20.0);
    let mut ev = car.evaluator();
    let n_in = car.model().inputs().len();
    let brakes: Vec<usize> = Corner::ALL
        .iter()
        .map(|c| {
            car.input_index(&format!("brake_current_{}", c.tag()))
                .unwrap()
        })
        .collect();
    let iu = car.state_index("body.mass_x.p").unwrap();
    let spins: Vec<usize> = Corner::ALL
        .iter()
        .map(|c| {
            car.state_index(&format!("wheel_{}.spin_inertia.p", c.tag()))
                .unwrap()
        })
        .collect();
    let m = car.params().body.mass;
    let mut min_u = f64::INFINITY;
    let mut min_spin = f64::INFINITY;
    let mut locked_at_speed = false;
    let ix = car.state_index("trajectory.x").unwrap();
    let mut max_x = f64::NEG_INFINITY;
    let mut out_ev = car.evaluator();
    let zeros = vec![0.0; n_in];
    let mut y_run = vec![0.0; car.model().outputs().len()];
    let contact: Vec<usize> = Corner::ALL
        .iter()
        .map(|c| {
            car.output_index(&format!("wheel_long_velocity_{}", c.tag()))
                .unwrap()
        })
        .collect();
    // Distance each contact point has moved, and its running maximum.
    let mut contact_travel = [0.0f64; 4];
    let mut contact_max = [0.0f64; 4];
    let mut min_contact = 0.0f64;
    let ok = common::rk4(
        &mut ev,
        &mut x,
        0.0,
        1e-3,
        8000,
        |_| {
            let mut u = vec![0.0; n_in];
            for &b in &brakes {
                u[b] = 25.0;
            }
            u
        },
        |t, xs| {
            assert!(xs.iter().all(|v| v.is_finite()), "non-finite state");
            let speed = xs[iu] / m;
            min_u = min_u.min(speed);
            for &s in &spins {
                min_spin = min_spin.min(xs[s]);
            }
            let travel = xs[ix];
            max_x = max_x.max(travel);
            // The cg may sway back by h times the pitch rebound after the
            // stop: with the wheels held by the brakes' stiction (not
            // creeping through a regularised law) the whole rebound reaches
            // the body, 0.21 m measured (0.13 m with the former tanh law).
            assert!(
                travel > max_x - 0.3,
                "backed up to {travel} m from {max_x} m at {t} s"
            );
            out_ev.outputs(t, xs, &zeros, &mut y_run);
            for (j, &k) in contact.iter().enumerate() {
                contact_travel[j] += y_run[k] * 1e-3;
                contact_max[j] = contact_max[j].max(contact_travel[j]);
                min_contact = min_contact.min(contact_travel[j] - contact_max[j]);
            }
            // Locked: the rolling speed under a tenth of the travel speed.
            if speed > 10.0 && spins.iter().all(|&s| xs[s] / 1.95 * 0.32 < 0.1 * speed) {
                locked_at_speed = true;
            }
            true
        },
    );
    assert!(ok);
    assert!(locked_at_speed, "the wheels lock");
    // At rest: the contact points stand still; the body may still rock a
    // little in pitch on its lightly damped suspension (the cg sways by h q).
    let mut y = vec![0.0; car.model().outputs().len()];
    ev.outputs(8.0, &x, &vec![0.0; n_in], &mut y);
    for c in Corner::ALL {
        let v = y[car
            .output_index(&format!("wheel_long_velocity_{}", c.tag()))
            .unwrap()];
        assert!(v.abs() < 0.01, "{c:?} contact still moving at {v} m/s");
    }
    let speed = x[iu] / m;
    assert!(
        speed.abs() < 0.05,
        "cg still moving at {speed} m/s after 8 s"
    );
    // The cg itself sways with the pitch rebound after the stop (h q, about
    // 0.5 m/s at 1 g); that is motion of the body on its suspension, not of
    // the car over the road.
    eprintln!("lowest cg speed {min_u} m/s, largest contact slide back {min_contact} m");
    // The regularised slip law is a damper at standstill, so the pitch rebound
    // lets the contact points creep back a few centimetres (3.0 cm measured
    // with Table 1 and the brakes' stiction; 6.1 cm with the former tanh
    // brake law); they never drive backwards.
    assert!(
        min_contact > -0.1,
        "a contact point slid back {min_contact} m"
    );
    // The wheels end at rest too: the brakes' stiction holds them.
    for &sp in &spins {
        assert!(
            (x[sp] / 1.95).abs() < 1e-6,
            "a wheel still spins at {} rad/s",
            x[sp] / 1.95
        );
    }
    eprintln!("lowest wheel momentum {min_spin} kg m^2/s");
}

#[test]
fn tape_is_compact() {
    let car = car();
    let s = car.model().tape_summary();
    eprintln!("{s}\n{}", car.model().tape_listing());
    assert!(car.model().op_count() < 150, "{s}");
}

/// The steering motor's hold loop is what keeps the driver's steer angle:
/// without it the aligning moment back-drives the motor through the
/// differential and the road wheels return towards straight ahead.
#[test]
fn hold_loop_keeps_the_drivers_steer_angle() {
    let settle = |k_hold: f64| {
        let mut p = VehicleParams::default();
        p.steering.hold_stiffness = k_hold;
        let car = Vehicle::new(p.clone()).unwrap();
        let mut x = car.static_state(12.5);
        let mut ev = car.evaluator();
        let ihw = car.input_index("handwheel_rate").unwrap();
        let n_in = car.model().inputs().len();
        let hw = 30f64.to_radians();
        common::rk4(
            &mut ev,
            &mut x,
            0.0,
            1e-3,
            8000,
            |t| {
                let mut u = vec![0.0; n_in];
                if t < 0.5 {
                    u[ihw] = hw / 0.5;
                }
                u
            },
            |_, _| true,
        );
        x[car.state_index("steering.delta").unwrap()] / (p.steering.gear_ratio * hw)
    };
    let held = settle(VehicleParams::default().steering.hold_stiffness);
    let free = settle(0.0);
    eprintln!("steer angle / driver command after 8 s: held {held:.3}, free motor {free:.3}");
    assert!((held - 1.0).abs() < 0.02, "{held}");
    assert!(free < 0.9, "{free}");
}
