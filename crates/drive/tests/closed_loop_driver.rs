//! The closed-loop driver on the vehicle: the path follower stays on a
//! straight (on a rough road) and on a gentle curve; the speed hold holds
//! and releases; the brake pedal stops the car.

use std::sync::Arc;

use bondsim_drive::closed_loop::{DriverFeed, simulation_with_driver, standard_output};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::path::Path;
use bondsim_drive::path_follower::{PathFollower, PathFollowerParams};
use bondsim_drive::road::{RandomRoadParams, Road};
use bondsim_drive::speed::{Longitudinal, LongitudinalParams};
use bondsim_drive::vehicle_plant::VehiclePlant;
use bondsim_sim::runner::{SensorSuite, SimConfig};
use bondsim_sim::trace::Trace;
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;

fn drive(
    path: Option<Path>,
    speed: LongitudinalParams,
    road: Road,
    duration: f64,
    v0: f64,
) -> Trace {
    let plant = VehiclePlant::new(Vehicle::new(VehicleParams::default()).unwrap());
    let g = plant.geometry();
    let mut driver = DriverFeed::new(SteerProfile::none(), &g)
        .unwrap()
        .with_speed(Longitudinal::new(speed).unwrap());
    if let Some(path) = path {
        let params = PathFollowerParams {
            understeer_gradient: plant.understeer_gradient(),
            ..Default::default()
        };
        let f = PathFollower::new(
            params,
            Arc::new(path),
            g.front_axle,
            g.wheelbase(),
            g.steering_ratio,
        )
        .unwrap();
        driver = driver.with_path_follower(f);
    }
    let config = SimConfig {
        duration,
        output: standard_output(
            0.01,
            &[
                "sideslip".into(),
                "steering_wheel_angle".into(),
                "drive_torque_fl".into(),
                "drive_torque_rr".into(),
            ],
        ),
        ..Default::default()
    };
    let x0 = plant.initial_state(v0);
    let mut sim = simulation_with_driver(
        plant,
        x0,
        config,
        g,
        vec![],
        SensorSuite::new(),
        road,
        driver,
    )
    .unwrap();
    sim.run(|_| {}).unwrap()
}

/// Largest distance of the front axle's centre from `path` over the run.
fn max_error(tr: &Trace, path: &Path, from: f64) -> f64 {
    let a = VehicleParams::default().body.cg_to_front_axle;
    let (t, x, y, psi) = (
        tr.column("t").unwrap(),
        tr.column("x").unwrap(),
        tr.column("y").unwrap(),
        tr.column("psi").unwrap(),
    );
    (0..t.len())
        .filter(|&i| t[i] >= from)
        .map(|i| {
            path.project(x[i] + a * psi[i].cos(), y[i] + a * psi[i].sin(), None)
                .lateral
                .abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn follows_a_straight_on_a_rough_road() {
    let path = Path::straight(1000.0).unwrap();
    let road = Road::random(&RandomRoadParams::default(), -3.0, 400.0).unwrap();
    let tr = drive(
        Some(path.clone()),
        LongitudinalParams::hold(20.0),
        road,
        12.0,
        20.0,
    );
    let e = max_error(&tr, &path, 0.0);
    eprintln!("straight, rough road: max error {e:.4} m");
    assert!(e < 0.05, "{e}");
    // It steered (the road pushed it about), so the test is not trivial.
    let sw = tr.column("handwheel_angle").unwrap();
    assert!(sw.iter().any(|a| a.abs() > 1e-4), "no steering at all");
    // And the speed was held.
    let u = tr.column("u").unwrap();
    assert!((u[u.len() - 1] - 20.0).abs() < 0.1, "{}", u[u.len() - 1]);
}

#[test]
fn follows_a_gentle_curve() {
    // R = 400 m at 20 m/s: a_y = 1 m/s^2, entered from a straight (the
    // curvature steps at the entry; the largest error is there).
    let path = Path::circle(400.0, true, 20.0, 1.0).unwrap();
    let tr = drive(
        Some(path.clone()),
        LongitudinalParams::hold(20.0),
        Road::smooth(),
        12.0,
        20.0,
    );
    let e = max_error(&tr, &path, 0.0);
    eprintln!("curve R 400 m: max error {e:.4} m");
    assert!(e < 0.05, "{e}");
    let ay = tr.column("ay").unwrap();
    assert!((ay[ay.len() - 1] - 1.0).abs() < 0.1, "{}", ay[ay.len() - 1]);
    // The driver's angle is the hand-wheel angle the vehicle integrates.
    let a = tr.column("handwheel_angle").unwrap();
    let b = tr.column("steering_wheel_angle").unwrap();
    let worst = a
        .iter()
        .zip(&b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn speed_hold_release_and_brake() {
    // Accelerate from 15 to 20 m/s, release at 8 s, coast.
    let p = LongitudinalParams {
        release_time: Some(8.0),
        ..LongitudinalParams::hold(20.0)
    };
    let tr = drive(None, p, Road::smooth(), 10.0, 15.0);
    let (t, u) = (tr.column("t").unwrap(), tr.column("u").unwrap());
    let at = |s: f64| u[t.iter().position(|v| *v >= s).unwrap()];
    eprintln!("u(6) {} u(8) {} u(10) {}", at(6.0), at(8.0), at(10.0));
    assert!((at(7.9) - 20.0).abs() < 0.2);
    // Released: no drive torque from 8 s on; driving before.
    let (fl, rr) = (
        tr.column("drive_torque_fl").unwrap(),
        tr.column("drive_torque_rr").unwrap(),
    );
    for i in 0..t.len() {
        if t[i] >= 8.0 {
            assert_eq!((fl[i], rr[i]), (0.0, 0.0), "t {}", t[i]);
        }
    }
    assert!(fl[100] > 0.0 && rr[100] > 0.0);
    assert!(at(10.0) < at(8.0));
    // Brake pedal: 1000 N m in all from 1 s (0.2 g: tyres far from the limit). Body and wheel spins
    // decelerate together: T / r = (m + 4 J / r^2) a, then the car stops
    // and stays stopped.
    let p = LongitudinalParams {
        brake_torque: 1000.0,
        brake_from: 1.0,
        ..Default::default()
    };
    let tr = drive(None, p, Road::smooth(), 14.0, 20.0);
    let u = tr.column("u").unwrap();
    let ax = tr.column("ax").unwrap();
    let t = tr.column("t").unwrap();
    let k = t.iter().position(|v| *v >= 4.0).unwrap();
    let par = VehicleParams::default();
    let r = par.wheel.radius;
    let expected = -1000.0 / r / (par.body.mass + 4.0 * par.wheel.spin_inertia / (r * r));
    eprintln!(
        "braking ax {} expected {expected}, final u {}",
        ax[k],
        u[u.len() - 1]
    );
    assert!((ax[k] - expected).abs() < 0.05 * expected.abs());
    assert!(u[u.len() - 1].abs() < 0.05, "{}", u[u.len() - 1]);
}
