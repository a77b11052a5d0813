//! Tests of the reference equations themselves: names, static equilibrium,
//! energy and power balance, the linear bicycle model, braking to rest.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::names::*;
use super::*;
use crate::params::{AttitudeCoupling, TyreModelKind};

const NS: usize = ReferenceModel::N_STATES;
const NU: usize = ReferenceModel::N_INPUTS;

fn model(options: ReferenceOptions) -> ReferenceModel {
    ReferenceModel::with_options(&VehicleParams::default(), options).unwrap()
}

fn idx(name: &str) -> usize {
    ReferenceModel::state_index(name).unwrap_or_else(|| panic!("no state {name}"))
}

fn input(name: &str) -> usize {
    ReferenceModel::input_index(name).unwrap_or_else(|| panic!("no input {name}"))
}

/// The reference model with inputs `u`, as an ODE system.
struct Reference<'a> {
    model: &'a ReferenceModel,
    u: &'a [f64; NU],
}

impl bondsim_ode::OdeSystem for Reference<'_> {
    fn dim(&self) -> usize {
        NS
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        self.model.derivatives(x, self.u, dx);
    }
}

/// One classical fourth-order Runge-Kutta step of length `h` (bondsim-ode's
/// `Rk4`).
fn rk4_step(model: &ReferenceModel, x: &mut [f64; NS], u: &[f64; NU], h: f64) {
    use bondsim_ode::Integrator;
    let mut integ = bondsim_ode::Rk4::new(NS, h).expect("a positive step");
    // A non-finite result is left in `x` for the caller's checks.
    let _finite = integ
        .integrate(&mut Reference { model, u }, 0.0, h, x)
        .is_ok();
}

fn to_array(x: Vec<f64>) -> [f64; NS] {
    x.try_into().unwrap()
}

fn random_state(rng: &mut ChaCha8Rng, p: &VehicleParams) -> [f64; NS] {
    let mut x = [0.0; NS];
    let m = p.body.mass;
    x[idx("body.mass_x.p")] = m * rng.random_range(-30.0..30.0);
    x[idx("body.mass_y.p")] = m * rng.random_range(-3.0..3.0);
    x[idx("body.mass_z.p")] = m * rng.random_range(-0.5..0.5);
    x[idx("body.roll_inertia.p")] = p.body.roll_inertia * rng.random_range(-0.5..0.5);
    x[idx("body.pitch_inertia.p")] = p.body.pitch_inertia * rng.random_range(-0.5..0.5);
    x[idx("body.yaw_inertia.p")] = p.body.yaw_inertia * rng.random_range(-1.0..1.0);
    for c in ["fl", "fr", "rl", "rr"] {
        x[idx(&format!("corner_{c}.spring.q"))] = rng.random_range(0.0..0.4);
        x[idx(&format!("corner_{c}.unsprung_mass.p"))] =
            p.wheel.unsprung_mass * rng.random_range(-1.0..1.0);
        x[idx(&format!("corner_{c}.tyre_spring.q"))] = rng.random_range(-0.02..0.06);
        x[idx(&format!("wheel_{c}.spin_inertia.p"))] =
            p.wheel.spin_inertia * rng.random_range(-100.0..100.0);
    }
    x[idx("steering.motor_inertia.p")] = p.steering.motor_inertia * rng.random_range(-50.0..50.0);
    x[idx("steering.delta")] = rng.random_range(-0.3..0.3);
    x[idx("steering.motor_angle")] = rng.random_range(-2.0..2.0);
    x[idx("trajectory.psi")] = rng.random_range(-3.2..3.2);
    x[idx("trajectory.x")] = rng.random_range(-100.0..100.0);
    x[idx("trajectory.y")] = rng.random_range(-100.0..100.0);
    x
}

fn random_inputs(rng: &mut ChaCha8Rng) -> [f64; NU] {
    let mut u = [0.0; NU];
    for c in ["fl", "fr", "rl", "rr"] {
        u[input(&format!("road_velocity_{c}"))] = rng.random_range(-1.0..1.0);
        u[input(&format!("brake_current_{c}"))] = rng.random_range(-5.0..20.0);
        u[input(&format!("suspension_force_{c}"))] = rng.random_range(-2000.0..2000.0);
        u[input(&format!("drive_torque_{c}"))] = rng.random_range(-500.0..500.0);
    }
    u[input("handwheel_rate")] = rng.random_range(-3.0..3.0);
    u[input("steer_motor_current")] = rng.random_range(-10.0..10.0);
    u
}

/// The gradient of H written from its definition (co-energy variables).
fn energy_gradient(model: &ReferenceModel, x: &[f64; NS]) -> [f64; NS] {
    let p = model.params();
    let mut g = [0.0; NS];
    g[PX] = x[PX] / p.body.mass;
    g[PY] = x[PY] / p.body.mass;
    g[PZ] = x[PZ] / p.body.mass;
    g[HX] = x[HX] / p.body.roll_inertia;
    g[HY] = x[HY] / p.body.pitch_inertia;
    g[HZ] = x[HZ] / p.body.yaw_inertia;
    for i in 0..4 {
        let b = corner(i);
        g[b + SPRING] = p.suspension.stiffness * x[b + SPRING];
        g[b + UNSPRUNG] = x[b + UNSPRUNG] / p.wheel.unsprung_mass;
        g[b + TYRE] = p.wheel.tyre_stiffness * x[b + TYRE].max(0.0);
        g[WHEEL + i] = x[WHEEL + i] / p.wheel.spin_inertia;
    }
    g[MOTOR_P] = x[MOTOR_P] / p.steering.motor_inertia;
    g[MOTOR_ANGLE] = p.steering.hold_stiffness * x[MOTOR_ANGLE];
    g
}

/// dH/dt = grad H . f, and the sum of the magnitudes of its terms (the
/// scale to compare it with).
fn energy_rate(model: &ReferenceModel, x: &[f64; NS], dx: &[f64; NS]) -> (f64, f64) {
    let g = energy_gradient(model, x);
    let rate = g.iter().zip(dx).map(|(a, b)| a * b).sum();
    let scale = g.iter().zip(dx).map(|(a, b)| (a * b).abs()).sum();
    (rate, scale)
}

#[test]
fn names_follow_the_document() {
    assert_eq!(ReferenceModel::N_STATES, 31);
    assert_eq!(ReferenceModel::state_names().len(), 31);
    assert_eq!(ReferenceModel::input_names().len(), 18);
    assert_eq!(N_ENERGY_STATES + N_AUX_STATES, 31);
    let mut all: Vec<&str> = STATE_NAMES
        .iter()
        .chain(INPUT_NAMES.iter())
        .copied()
        .collect();
    all.sort_unstable();
    all.dedup();
    assert_eq!(all.len(), 31 + 18, "names are unique");
    assert_eq!(STATE_NAMES[0], "body.mass_x.p");
    assert_eq!(STATE_NAMES[6], "corner_fl.spring.q");
    assert_eq!(STATE_NAMES[7], "corner_fl.unsprung_mass.p");
    assert_eq!(STATE_NAMES[8], "corner_fl.tyre_spring.q");
    assert_eq!(STATE_NAMES[17], "corner_rr.tyre_spring.q");
    assert_eq!(STATE_NAMES[18], "steering.motor_inertia.p");
    assert_eq!(STATE_NAMES[19], "wheel_fl.spin_inertia.p");
    assert_eq!(STATE_NAMES[22], "wheel_rr.spin_inertia.p");
    assert_eq!(
        &STATE_NAMES[23..],
        &[
            "steering.delta",
            "steering.motor_angle",
            "trajectory.psi",
            "trajectory.x",
            "trajectory.y",
            "attitude.roll",
            "attitude.pitch",
            "steering.handwheel_angle"
        ]
    );
    // Energy states are `.p` or `.q`; auxiliary ones are not.
    assert!(
        STATE_NAMES[..23]
            .iter()
            .all(|n| n.ends_with(".p") || n.ends_with(".q"))
    );
    assert!(
        STATE_NAMES[23..]
            .iter()
            .all(|n| !n.ends_with(".p") && !n.ends_with(".q"))
    );
    assert_eq!(INPUT_NAMES[4], "handwheel_rate");
    assert_eq!(INPUT_NAMES[5], "steer_motor_current");
    assert_eq!(INPUT_NAMES[17], "drive_torque_rr");
    // The internal index constants agree with the names.
    assert_eq!(idx("corner_rl.unsprung_mass.p"), corner(2) + UNSPRUNG);
    assert_eq!(idx("wheel_rl.spin_inertia.p"), WHEEL + 2);
    assert_eq!(input("brake_current_fr"), BRAKE + 1);
    assert_eq!(input("suspension_force_rr"), SUSPENSION + 3);
    assert_eq!(input("drive_torque_fl"), DRIVE);
    assert_eq!(input("road_velocity_rl"), ROAD + 2);
    assert!(ReferenceModel::state_index("body.mass").is_none());
}

#[test]
fn invalid_parameters_are_rejected() {
    let mut p = VehicleParams::default();
    p.wheel.radius = 0.0;
    let err = ReferenceModel::new(&p).unwrap_err();
    assert_eq!(err.key(), Some("wheel.radius"));
}

#[test]
fn static_state_is_an_equilibrium() {
    for kind in [
        TyreModelKind::Linear,
        TyreModelKind::LinearUncapped,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ] {
        let mut p = VehicleParams::default();
        p.tyre.model = kind;
        let model = ReferenceModel::new(&p).unwrap();
        for speed in [0.0, 20.0] {
            let x = to_array(model.static_state(speed));
            let mut dx = [f64::NAN; NS];
            model.derivatives(&x, &[0.0; NU], &mut dx);
            for (j, name) in STATE_NAMES.iter().enumerate() {
                let expected = if *name == "trajectory.x" { speed } else { 0.0 };
                assert!(
                    (dx[j] - expected).abs() < 1e-9,
                    "{kind:?} speed {speed}: d({name})/dt = {}",
                    dx[j]
                );
            }
        }
    }
}

#[test]
fn static_state_values() {
    let model = model(ReferenceOptions::FULL);
    let p = model.params();
    let x = model.static_state(20.0);
    assert_eq!(x.len(), NS);
    assert_eq!(x[idx("body.mass_x.p")], 1513.0 * 20.0);
    assert_eq!(x[idx("wheel_rr.spin_inertia.p")], 1.95 * 20.0 / 0.32);
    let front_spring = 1513.0 * 9.81 * 1.68 / (2.0 * 2.85) / 14_900.0;
    assert!((x[idx("corner_fr.spring.q")] - front_spring).abs() < 1e-12);
    let rear_tyre = (1513.0 * 9.81 * 1.17 / (2.0 * 2.85) + 38.42 * 9.81) / 150_000.0;
    assert!((x[idx("corner_rl.tyre_spring.q")] - rear_tyre).abs() < 1e-12);
    assert_eq!(
        model.nominal_loads(),
        [
            p.nominal_load_front(),
            p.nominal_load_front(),
            p.nominal_load_rear(),
            p.nominal_load_rear()
        ]
    );
}

#[test]
fn energy_matches_its_gradient() {
    let model = model(ReferenceOptions::FULL);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let x = random_state(&mut rng, model.params());
        let g = energy_gradient(&model, &x);
        for j in 0..NS {
            let h = 1e-6 * x[j].abs().max(1e-3);
            let mut plus = x;
            let mut minus = x;
            plus[j] += h;
            minus[j] -= h;
            let numeric = (model.energy(&plus) - model.energy(&minus)) / (2.0 * h);
            let tol = 1e-5 * g[j].abs().max(1.0) + 1e-7 * model.energy(&x) / x[j].abs().max(1e-3);
            assert!(
                (numeric - g[j]).abs() <= tol,
                "{}: {numeric} vs {}",
                STATE_NAMES[j],
                g[j]
            );
        }
    }
}

#[test]
fn energy_of_the_static_state() {
    let model = model(ReferenceOptions::FULL);
    let p = model.params();
    let speed = 15.0;
    let x = model.static_state(speed);
    let kinetic = 0.5 * p.body.mass * speed * speed
        + 4.0 * 0.5 * p.wheel.spin_inertia * (speed / p.wheel.radius).powi(2);
    let springs = p.suspension.stiffness
        * (p.static_spring_compression_front().powi(2)
            + p.static_spring_compression_rear().powi(2));
    let tyres = p.wheel.tyre_stiffness
        * (p.static_tyre_compression_front().powi(2) + p.static_tyre_compression_rear().powi(2));
    let expected = kinetic + springs + tyres;
    assert!((model.energy(&x) - expected).abs() < 1e-9 * expected);
}

#[test]
fn conservative_variant_has_zero_energy_rate() {
    let model = model(ReferenceOptions::CONSERVATIVE);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..1000 {
        let x = random_state(&mut rng, model.params());
        let mut dx = [0.0; NS];
        model.derivatives(&x, &[0.0; NU], &mut dx);
        let (rate, scale) = energy_rate(&model, &x, &dx);
        assert!(rate.abs() <= 1e-12 * scale, "dH/dt = {rate}, scale {scale}");
    }
}

/// With every effect on and random inputs, dH/dt equals the power of the
/// sources minus the power dissipated, each term written from the document:
/// the bond graph is power-consistent.
#[test]
fn full_model_balances_power() {
    for kind in [
        TyreModelKind::Linear,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ] {
        let mut p = VehicleParams::default();
        p.tyre.model = kind;
        p.tyre.dugoff.friction_reduction = 0.01;
        let model = ReferenceModel::new(&p).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..500 {
            let x = random_state(&mut rng, &p);
            let u = random_inputs(&mut rng);
            let mut dx = [0.0; NS];
            model.derivatives(&x, &u, &mut dx);
            let (rate, scale) = energy_rate(&model, &x, &dx);

            let m = p.body.mass;
            let (vu, vv, vw) = (x[PX] / m, x[PY] / m, x[PZ] / m);
            let roll = x[HX] / p.body.roll_inertia;
            let pitch = x[HY] / p.body.pitch_inertia;
            let yaw = x[HZ] / p.body.yaw_inertia;
            let omega_m = x[MOTOR_P] / p.steering.motor_inertia;
            let g = p.steering.gear_ratio;
            let steer_rate = g * (u[HANDWHEEL] + p.steer_motor_ratio() * omega_m);
            let h = p.body.cg_height;
            let mut sources = 0.0;
            let mut dissipated = 0.0;
            let mut brake_supplied = 0.0;
            let mut front_lat = 0.0;
            let xs = [
                p.body.cg_to_front_axle,
                p.body.cg_to_front_axle,
                -p.body.cg_to_rear_axle,
                -p.body.cg_to_rear_axle,
            ];
            let half = p.body.track / 2.0;
            let ys = [half, -half, half, -half];
            let n0 = model.nominal_loads();
            for i in 0..4 {
                let b = corner(i);
                let delta = if i < 2 { x[DELTA] } else { 0.0 };
                let v_x = vu - h * pitch - ys[i] * yaw;
                let v_y = vv + h * roll + xs[i] * yaw;
                let v_z = vw + ys[i] * roll - xs[i] * pitch;
                let trail = if i < 2 { p.steering.caster_trail } else { 0.0 };
                let v_l = delta.cos() * v_x + delta.sin() * v_y;
                let v_t = -delta.sin() * v_x + delta.cos() * v_y - trail * steer_rate;
                let omega = x[WHEEL + i] / p.wheel.spin_inertia;
                let w_u = x[b + UNSPRUNG] / p.wheel.unsprung_mass;
                let normal = p.wheel.tyre_stiffness * x[b + TYRE].max(0.0);
                let tyre_input = TyreInput {
                    slip_velocity: p.wheel.radius * omega - v_l,
                    long_velocity: v_l,
                    lat_velocity: v_t,
                    normal_force: normal,
                    nominal_load: n0[i],
                };
                let f = model.tyre().forces(&tyre_input);
                if i < 2 {
                    front_lat += f.lat;
                }
                // The brake's absorbed torque (stiction law): it holds the
                // other torques on the wheel up to its capacity.
                let capacity = p.brake_torque_per_amp() * u[BRAKE + i].max(0.0);
                let wheel_torque = u[DRIVE + i] - p.wheel.radius * f.long;
                let ws = p.brake.stick_speed;
                let brake = if capacity > 0.0 {
                    let ratio = omega / ws;
                    (wheel_torque + capacity * ratio).clamp(
                        capacity * (ratio - 1.0).clamp(-1.0, 1.0),
                        capacity * (ratio + 1.0).clamp(-1.0, 1.0),
                    )
                } else {
                    0.0
                };
                // Sliding (|omega| >= 2 omega_stick) it is Coulomb friction;
                // from omega_stick on it dissipates; below, it may push along
                // the spin (a continuous stateless law that holds a load at
                // rest must), by at most T_c (1 - |omega| / omega_stick).
                if omega.abs() >= 2.0 * ws {
                    assert_eq!(brake, capacity * omega.signum());
                }
                let supplied = (-brake * omega).max(0.0);
                assert!(
                    supplied <= capacity * omega.abs() * (1.0 - omega.abs() / ws).max(0.0) + 1e-9,
                    "brake supplies {supplied} W at omega {omega}"
                );
                brake_supplied += supplied;
                sources +=
                    normal * u[ROAD + i] + u[SUSPENSION + i] * (v_z - w_u) + u[DRIVE + i] * omega
                        - p.wheel.unsprung_mass * p.environment.gravity * w_u;
                dissipated += p.suspension.damping * (w_u - v_z).powi(2)
                    + brake * omega
                    + f.dissipated_power(&tyre_input);
            }
            let aligning = -p.steering.caster_trail * front_lat;
            sources += p.steering.motor_torque_constant * u[STEER_CURRENT] * omega_m
                - g * aligning * u[HANDWHEEL]
                - m * p.environment.gravity * vw;
            dissipated += p.steering.hold_damping * omega_m * omega_m;
            let balance = rate - (sources - dissipated);
            assert!(
                balance.abs() <= 1e-10 * (scale + sources.abs() + dissipated.abs()),
                "{kind:?}: dH/dt = {rate}, sources {sources}, dissipated {dissipated}"
            );
            assert!(dissipated + brake_supplied >= 0.0);
        }
    }
}

#[test]
fn derivatives_are_finite_at_standstill_and_locked_wheels() {
    for kind in [
        TyreModelKind::Linear,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ] {
        let mut p = VehicleParams::default();
        p.tyre.model = kind;
        let model = ReferenceModel::new(&p).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for trial in 0..200 {
            let mut x = random_state(&mut rng, &p);
            if trial % 2 == 0 {
                // At rest, wheels locked or spinning in place.
                for j in [PX, PY, PZ, HX, HY, HZ] {
                    x[j] = 0.0;
                }
            }
            if trial % 3 == 0 {
                for i in 0..4 {
                    x[WHEEL + i] = 0.0;
                }
            }
            let u = random_inputs(&mut rng);
            let mut dx = [0.0; NS];
            model.derivatives(&x, &u, &mut dx);
            assert!(dx.iter().all(|v| v.is_finite()), "{kind:?} {x:?} -> {dx:?}");
        }
    }
}

/// Over 1 s of RK4 (0.1 ms steps) the conservative variant keeps its
/// energy to 1e-6 relative, starting from a perturbed static state with
/// the tyres on the ground (they push off, since gravity is off).
#[test]
fn conservative_run_keeps_its_energy() {
    let model = model(ReferenceOptions::CONSERVATIVE);
    let p = model.params().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut x = to_array(model.static_state(0.0));
    let disturbance = random_state(&mut rng, &p);
    for j in [PX, PY, PZ, HX, HY, HZ, MOTOR_P] {
        x[j] = 0.05 * disturbance[j];
    }
    for i in 0..4 {
        x[WHEEL + i] = 0.05 * disturbance[WHEEL + i];
        x[corner(i) + UNSPRUNG] = 0.1 * disturbance[corner(i) + UNSPRUNG];
    }
    x[MOTOR_ANGLE] = 0.3;
    let u = [0.0; NU];
    let start = model.energy(&x);
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        rk4_step(&model, &mut x, &u, h);
        worst = worst.max((model.energy(&x) - start).abs() / start);
    }
    assert!(worst < 1e-6, "relative energy drift {worst}");
}

/// With gravity on (and still no dissipation), H plus the work done
/// against gravity is conserved, rolling at 12.5 m/s; the tyres stay on the
/// ground. With the consistent attitude coupling the work is done along the
/// earth vertical, V' = g (p_z - theta p_x + phi p_y); with the paper's,
/// along the body z axis, V' = g p_z.
#[test]
fn run_with_gravity_conserves_energy_plus_potential() {
    for coupling in [AttitudeCoupling::Consistent, AttitudeCoupling::Paper] {
        run_with_gravity(coupling);
    }
}

fn run_with_gravity(coupling: AttitudeCoupling) {
    let options = ReferenceOptions {
        gravity: true,
        ..ReferenceOptions::CONSERVATIVE
    };
    let mut p = VehicleParams::default();
    p.body.attitude_coupling = coupling;
    let model = ReferenceModel::with_options(&p, options).unwrap();
    let consistent = coupling == AttitudeCoupling::Consistent;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut x = to_array(model.static_state(12.5));
    let disturbance = random_state(&mut rng, &p);
    for j in [PY, PZ, HX, HY, HZ, MOTOR_P] {
        x[j] = 0.05 * disturbance[j];
    }
    for i in 0..4 {
        x[WHEEL + i] = 0.05 * disturbance[WHEEL + i];
        x[corner(i) + UNSPRUNG] = 0.05 * disturbance[corner(i) + UNSPRUNG];
    }
    let u = [0.0; NU];
    // Augment the state with the potential energy V, V' = m g w + mu g sum w_u.
    let g = p.environment.gravity;
    let potential_rate = |x: &[f64; NS]| {
        let mut rate = g * x[PZ];
        if consistent {
            rate += g * (-x[PITCH] * x[PX] + x[ROLL] * x[PY]);
        }
        for i in 0..4 {
            rate += g * x[corner(i) + UNSPRUNG];
        }
        rate
    };
    let start = model.energy(&x);
    let mut potential = 0.0;
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        // RK4 on (x, V) together: V depends on x only.
        let x0 = x;
        let mut stages = [0.0; 4];
        let mut xs = x0;
        let mut k = [0.0; NS];
        stages[0] = potential_rate(&xs);
        model.derivatives(&xs, &u, &mut k);
        let k1 = k;
        for j in 0..NS {
            xs[j] = x0[j] + 0.5 * h * k1[j];
        }
        stages[1] = potential_rate(&xs);
        model.derivatives(&xs, &u, &mut k);
        let k2 = k;
        for j in 0..NS {
            xs[j] = x0[j] + 0.5 * h * k2[j];
        }
        stages[2] = potential_rate(&xs);
        model.derivatives(&xs, &u, &mut k);
        let k3 = k;
        for j in 0..NS {
            xs[j] = x0[j] + h * k3[j];
        }
        stages[3] = potential_rate(&xs);
        model.derivatives(&xs, &u, &mut k);
        let k4 = k;
        for j in 0..NS {
            x[j] = x0[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        potential += h / 6.0 * (stages[0] + 2.0 * stages[1] + 2.0 * stages[2] + stages[3]);
        for i in 0..4 {
            assert!(x[corner(i) + TYRE] > 0.0, "tyre left the ground");
        }
        worst = worst.max((model.energy(&x) + potential - start).abs() / start);
    }
    assert!(
        worst < 1e-6,
        "{coupling:?}: relative drift of H + V: {worst}"
    );
}

/// Steady cornering at a small steer angle matches the linear bicycle
/// model, r = U delta / (L + K U^2) with K = m / L (b / Cf - a / Cr).
#[test]
fn steady_cornering_matches_the_bicycle_model() {
    let model = model(ReferenceOptions::FULL);
    let p = model.params().clone();
    let (a, b, l, m) = (
        p.body.cg_to_front_axle,
        p.body.cg_to_rear_axle,
        p.wheelbase(),
        p.body.mass,
    );
    let c_f = 61_754.0;
    let c_r = 61_754.0;
    let k_us = m / l * (b / c_f - a / c_r);
    for speed in [12.5, 20.0] {
        let mut x = to_array(model.static_state(speed));
        let mut u = [0.0; NU];
        let h = 1e-3;
        let ramp = 0.2;
        let target = 0.01;
        for step in 0..10_000 {
            let t = step as f64 * h;
            u[HANDWHEEL] = if t < ramp {
                target / p.steering.gear_ratio / ramp
            } else {
                0.0
            };
            rk4_step(&model, &mut x, &u, h);
        }
        let delta = x[idx("steering.delta")];
        let forward = x[idx("body.mass_x.p")] / m;
        let yaw_rate = x[idx("body.yaw_inertia.p")] / p.body.yaw_inertia;
        let expected = forward * delta / (l + k_us * forward * forward);
        assert!(
            (delta - target).abs() < 0.01 * target,
            "delta {delta}: the hold loop keeps the steer angle"
        );
        assert!(
            (yaw_rate / expected - 1.0).abs() < 0.03,
            "U = {forward}: yaw rate {yaw_rate}, bicycle {expected}"
        );
        // Understeer: below the neutral-steer yaw rate U delta / L.
        assert!(yaw_rate < forward * delta / l);
    }
}

/// Braking with the stiction brakes brings the car to rest
/// without reversing, and it stays at rest. After the stop the body keeps
/// rocking in its lightly damped pitch and heave modes (bs gives a damping
/// ratio near 0.1), which moves the cg back and forth by millimetres.
/// "Without reversing" is judged at the contact points (u - h q, the
/// ground speed of the locked wheels' patches): the cg itself swings fore
/// and aft over them as the body pitches back from its dive, at h q (with
/// the consistent attitude coupling up to 0.15 m/s just after the stop).
#[test]
fn braking_stops_the_car_without_reversal() {
    let model = model(ReferenceOptions::FULL);
    let mass = model.params().body.mass;
    let (h, jp) = (
        model.params().body.cg_height,
        model.params().body.pitch_inertia,
    );
    let mut x = to_array(model.static_state(10.0));
    let mut u = [0.0; NU];
    for i in 0..4 {
        u[BRAKE + i] = 8.0;
    }
    let step_size = 5e-4;
    let mut stopped_at = None;
    let mut slowest: f64 = f64::INFINITY;
    let mut position_at_3s = 0.0;
    for step in 1..=12_000 {
        rk4_step(&model, &mut x, &u, step_size);
        assert!(x.iter().all(|v| v.is_finite()));
        let t = step as f64 * step_size;
        let forward = x[PX] / mass;
        slowest = slowest.min(forward - h * x[HY] / jp);
        if stopped_at.is_none() && forward < 0.05 {
            stopped_at = Some(t);
        }
        if step == 6_000 {
            position_at_3s = x[idx("trajectory.x")];
        }
        if step > 6_000 {
            let drift = x[idx("trajectory.x")] - position_at_3s;
            assert!(drift.abs() < 0.01, "moved {drift} m after stopping");
        }
    }
    let stopped_at = stopped_at.expect("the car never stopped");
    // 8 A x 115 N m/A per wheel at 0.32 m: about 7 m/s^2 from 10 m/s.
    assert!(
        stopped_at > 1.0 && stopped_at < 2.0,
        "stopped at {stopped_at} s"
    );
    assert!(slowest > -0.05, "contact points reversed to {slowest} m/s");
    assert!((x[PX] / mass).abs() < 0.05);
    let travelled = x[idx("trajectory.x")];
    assert!(
        travelled > 5.0 && travelled < 12.0,
        "stopped after {travelled} m"
    );
}

/// Signs: a drive torque accelerates the car forward; a left steer gives a
/// left (positive) yaw rate and a leftward lateral acceleration; a
/// steering-motor current adds steer angle.
#[test]
fn input_signs() {
    let model = model(ReferenceOptions::FULL);
    let mut x = to_array(model.static_state(15.0));
    let mut u = [0.0; NU];
    for i in 0..4 {
        u[DRIVE + i] = 100.0;
    }
    u[STEER_CURRENT] = 0.1;
    for _ in 0..1000 {
        rk4_step(&model, &mut x, &u, 1e-3);
    }
    assert!(x[PX] / 1513.0 > 15.0);
    assert!(x[DELTA] > 0.0);
    assert!(x[HZ] > 0.0);
    assert!(x[idx("trajectory.y")] > 0.0);
    assert!(x[MOTOR_ANGLE] > 0.0);
}
