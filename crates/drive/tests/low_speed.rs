//! Low speed, through the closed loop the scenario runner uses: a braked
//! stop from 20 m/s comes to rest and stays there, and a car standing with
//! its brakes held does not move when the driver steers.
//!
//! The brakes' stiction law (`brake.stick_speed`, docs/vehicle-model.md,
//! "Brake") holds a braked wheel at omega = 0 exactly, so after the stop
//! the wheels stand still and the car does not creep; what the cg's speed u
//! still shows is the body rocking in pitch on its lightly damped
//! suspension (h q, decaying), not travel. Checked with the default tyre
//! and with the relaxation-length tyre.

use bondsim_drive::closed_loop::{simulation, standard_output};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::road::Road;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::VehiclePlant;
use bondsim_drive::vehicle_plant::simulation_from_scenario;
use bondsim_sim::controller::{CmdId, Commands, Controller, Measurements};
use bondsim_sim::error::SetupError;
use bondsim_sim::runner::{SensorSuite, SimConfig};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;

/// The same brake current on all four wheels from t = 0.
struct HoldBrakes {
    amps: f64,
    ids: Vec<CmdId>,
}

impl Controller for HoldBrakes {
    fn period(&self) -> f64 {
        1e-3
    }
    fn bind(&mut self, _meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        for c in ["fl", "fr", "rl", "rr"] {
            self.ids.push(cmd.claim(&format!("brake_current_{c}"))?);
        }
        Ok(())
    }
    fn update(&mut self, _t: f64, _meas: &Measurements, cmd: &mut Commands) {
        for &i in &self.ids {
            cmd.set(i, self.amps);
        }
    }
    fn name(&self) -> &str {
        "hold brakes"
    }
}

/// The run of `params` from `speed` with `amps` on every brake from t = 0
/// and the driver's hand-wheel angle `steer`: (t, u, x, the largest
/// |wheel speed| of the four) at 10 ms.
fn braked_run(
    params: VehicleParams,
    speed: f64,
    amps: f64,
    steer: SteerProfile,
    duration: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let car = VehiclePlant::new(Vehicle::new(params).unwrap());
    let x0 = car.initial_state(speed);
    let geometry = car.geometry();
    let wheels: Vec<String> = ["fl", "fr", "rl", "rr"]
        .iter()
        .map(|c| format!("wheel_speed_{c}"))
        .collect();
    let config = SimConfig {
        duration,
        output: standard_output(0.01, &wheels),
        ..Default::default()
    };
    let controllers: Vec<Box<dyn Controller>> = vec![Box::new(HoldBrakes { amps, ids: vec![] })];
    let mut sim = simulation(
        car,
        x0,
        config,
        geometry,
        controllers,
        SensorSuite::new(),
        Road::smooth(),
        steer,
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let spin: Vec<Vec<f64>> = wheels.iter().map(|w| tr.column(w).unwrap()).collect();
    let largest = (0..spin[0].len())
        .map(|k| spin.iter().map(|s| s[k].abs()).fold(0.0, f64::max))
        .collect();
    (
        tr.column("t").unwrap(),
        tr.column("u").unwrap(),
        tr.column("x").unwrap(),
        largest,
    )
}

fn tyres() -> [(VehicleParams, &'static str); 2] {
    let mut relaxed = VehicleParams::default();
    relaxed.tyre.relaxation = true;
    [
        (VehicleParams::default(), "default tyre"),
        (relaxed, "relaxation tyre"),
    ]
}

/// A braked stop from 20 m/s (3 A on every brake, 0.27 g) to rest, then
/// held, 25 s in all. Stated tolerances: below 1 cm/s within 2.5 s of the
/// constant-deceleration stopping time; from 1 s after that every wheel at
/// |omega| < 1e-6 rad/s; over the last 10 s the cg moves less than 0.5 mm
/// (no creep) and |u| stays below 2 mm/s, below 0.1 mm/s at the end (the
/// pitch rocking dying out).
#[test]
fn a_braked_stop_from_20_m_per_s_ends_at_rest_and_holds() {
    let amps = 3.0;
    for (params, label) in tyres() {
        let b = &params.brake;
        let torque = 2.0 * b.pad_friction * b.pad_radius * b.motor_torque_constant
            / b.ball_screw_gain
            * amps;
        // The body's longitudinal inertia is the sprung mass m (the model's
        // unsprung masses move only vertically relative to it), plus the
        // four wheels' spin inertia seen at the road, Jw / Rw^2 each.
        let r = params.wheel.radius;
        let inertia = params.body.mass + 4.0 * params.wheel.spin_inertia / (r * r);
        let decel = 4.0 * torque / r / inertia;
        let t_stop = 20.0 / decel;
        let duration = 25.0;
        let (t, u, x, spin) = braked_run(params, 20.0, amps, SteerProfile::none(), duration);
        let rest = t
            .iter()
            .zip(&u)
            .find(|(_, u)| u.abs() < 0.01)
            .map(|(t, _)| *t)
            .expect("the car comes to rest");
        let held: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= rest + 1.0).collect();
        let wheel = held.iter().map(|&k| spin[k]).fold(0.0, f64::max);
        let last: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= duration - 10.0).collect();
        let worst = last.iter().map(|&k| u[k].abs()).fold(0.0, f64::max);
        let drift = x[*last.last().unwrap()] - x[last[0]];
        let end = u[u.len() - 1];
        let distance = x[x.len() - 1];
        eprintln!(
            "{label}: constant-deceleration stop {t_stop:.2} s ({decel:.2} m/s^2, {:.2} m); \
             below 1 cm/s at {rest:.2} s after {distance:.3} m; wheels |omega| <= {wheel:.1e} rad/s \
             from {:.2} s; last 10 s: |u| <= {worst:.2e} m/s, cg moved {drift:.2e} m; u({duration} s) = {end:.1e} m/s",
            400.0 / (2.0 * decel),
            rest + 1.0
        );
        assert!(
            rest > t_stop - 0.2,
            "{label}: stopped at {rest} s, faster than {t_stop} s"
        );
        assert!(
            rest < t_stop + 2.5,
            "{label}: still moving at {rest} s (stop {t_stop} s)"
        );
        assert!(wheel < 1e-6, "{label}: a held wheel turns at {wheel} rad/s");
        assert!(worst < 2e-3, "{label}: |u| {worst} m/s in the last 10 s");
        assert!(drift.abs() < 5e-4, "{label}: the car crept {drift} m");
        assert!(end.abs() < 1e-4, "{label}: u({duration} s) = {end}");
        // Distance: U^2 / (2 a), to the body's pitch and load transfer.
        assert!(
            (distance / (400.0 / (2.0 * decel)) - 1.0).abs() < 0.03,
            "{label}: {distance} m"
        );
    }
}

/// A 45 deg hand-wheel step (0.1 s ramp) at standstill with 3 A on every
/// brake: the held wheels cannot roll, so the car stands (with the brakes
/// off and no rolling resistance the same step leaves the car rolling at
/// 1.0e-4 m/s for ever, a free-rolling car's neutral equilibrium:
/// `crates/vehicle/tests/relaxation.rs`).
#[test]
fn a_steer_step_at_standstill_with_the_brakes_held_does_not_move_the_car() {
    for (params, label) in tyres() {
        let steer = SteerProfile::ramp(45f64.to_radians(), 0.0, 0.1).unwrap();
        let (t, u, x, spin) = braked_run(params, 0.0, 3.0, steer, 20.0);
        let after: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 10.0).collect();
        let worst = after.iter().map(|&k| u[k].abs()).fold(0.0, f64::max);
        let wheel = after.iter().map(|&k| spin[k]).fold(0.0, f64::max);
        let drift = x[*after.last().unwrap()] - x[after[0]];
        eprintln!(
            "{label}, steer step at rest, brakes held: from 10 s |u| <= {worst:.1e} m/s, \
             |omega| <= {wheel:.1e} rad/s, cg moved {drift:.1e} m ({:.1e} m in all)",
            x[x.len() - 1]
        );
        assert!(worst < 1e-5, "{label}: |u| {worst} m/s");
        assert!(wheel < 1e-6, "{label}: |omega| {wheel} rad/s");
        assert!(drift.abs() < 1e-5, "{label}: moved {drift} m");
    }
}

/// The same stop from a scenario file, as `bondsim run` makes it: the pedal
/// through the electric brakes (`driver.speed.brake_current = 3`), with the
/// default and the relaxation tyre (`[vehicle.tyre] relaxation = true`).
/// Stated tolerances as in `a_braked_stop_from_20_m_per_s_ends_at_rest_and_holds`;
/// the torque pedal (`brake_torque`, a tanh of the sampled wheel speed on
/// the drive torque) is measured beside it: it has no torque at rest, so it
/// cannot hold.
#[test]
fn a_scenario_braked_to_rest_by_the_pedal_through_the_brakes_holds() {
    let base = "[sim]\nduration = 25.0\n[initial]\nspeed = 20.0\n[road]\nkind = \"smooth\"\n\
                [output]\ncolumns = [\"wheel_speed_fl\", \"wheel_speed_fr\", \"wheel_speed_rl\", \"wheel_speed_rr\"]\n";
    for (extra, label) in [
        (
            "[driver.speed]\nbrake_current = 3.0\n",
            "pedal 3 A, default tyre",
        ),
        (
            "[driver.speed]\nbrake_current = 3.0\n[vehicle.tyre]\nrelaxation = true\n",
            "pedal 3 A, relaxation tyre",
        ),
        (
            "[driver.speed]\nbrake_torque = 1385.0\nbrake_front_share = 0.5\n",
            "torque pedal 1385 N m (the same 346 N m per wheel), default tyre",
        ),
    ] {
        let sc = Scenario::parse_str(&format!("{base}{extra}"), "stop.toml").unwrap();
        let tr = simulation_from_scenario(&sc).unwrap().run(|_| {}).unwrap();
        let t = tr.column("t").unwrap();
        let u = tr.column("u").unwrap();
        let x = tr.column("x").unwrap();
        let spin: Vec<Vec<f64>> = ["fl", "fr", "rl", "rr"]
            .iter()
            .map(|c| tr.column(&format!("wheel_speed_{c}")).unwrap())
            .collect();
        let rest = t
            .iter()
            .zip(&u)
            .find(|(_, u)| u.abs() < 0.01)
            .map(|(t, _)| *t)
            .expect("the car comes to rest");
        let held: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= rest + 1.0).collect();
        let wheel = held
            .iter()
            .flat_map(|&k| spin.iter().map(move |s| s[k].abs()))
            .fold(0.0, f64::max);
        let last: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 15.0).collect();
        let worst = last.iter().map(|&k| u[k].abs()).fold(0.0, f64::max);
        let drift = x[*last.last().unwrap()] - x[last[0]];
        eprintln!(
            "{label}: below 1 cm/s at {rest:.2} s after {:.3} m; wheels |omega| <= {wheel:.1e} rad/s \
             from {:.2} s; last 10 s: |u| <= {worst:.2e} m/s, cg moved {drift:.2e} m",
            x[x.len() - 1],
            rest + 1.0
        );
        if label.starts_with("pedal") {
            assert!(rest < 10.0, "{label}: rest at {rest} s");
            assert!(wheel < 1e-6, "{label}: a held wheel turns at {wheel} rad/s");
            assert!(worst < 2e-3, "{label}: |u| {worst} m/s in the last 10 s");
            assert!(drift.abs() < 5e-4, "{label}: the car crept {drift} m");
        }
    }
    // With the brake yaw controller the pedal through the brakes is an
    // error naming the key.
    let err = Scenario::parse_str(
        &format!("{base}[driver.speed]\nbrake_current = 3.0\n[control]\nyaw = \"brake\"\n"),
        "stop.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("driver.speed.brake_current"), "{err}");
}

/// `driver.speed.brake_current` must be a finite current >= 0: a negative,
/// NaN or infinite value is an error naming the key and its line.
#[test]
fn a_bad_pedal_current_is_an_error_naming_the_key() {
    for bad in ["-1.0", "nan", "inf"] {
        let text = format!(
            "[sim]\nduration = 1.0\n[initial]\nspeed = 5.0\n[driver.speed]\nbrake_current = {bad}\n"
        );
        let err = match Scenario::parse_str(&text, "pedal.toml") {
            Ok(sc) => simulation_from_scenario(&sc)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default(),
            Err(e) => e.to_string(),
        };
        eprintln!("brake_current = {bad}: {err}");
        assert!(err.contains("brake_current"), "{bad}: {err}");
        assert!(err.contains("pedal.toml"), "{bad}: {err}");
    }
}
