//! Low speed: a braked stop from 20 m/s comes to rest and stays there.
//!
//! At low speed the tyre's slip regularisation (`tyre.regularisation_speed`,
//! 4 m/s) and the brake's regularised Coulomb law (`brake.stick_speed`,
//! 3 rad/s) make both laws viscous, so the last metre per second of a stop
//! is an exponential approach to rest. This checks that the approach ends:
//! the car is below 1 cm/s within a second and a half of the constant-
//! deceleration stopping time, and afterwards neither rolls on nor creeps
//! (measurements and what is still wrong at rest: `docs/vehicle-model.md`,
//! "What we measured about the low-speed behaviour").

use bondsim_drive::closed_loop::{simulation, standard_output};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::road::Road;
use bondsim_drive::vehicle_plant::VehiclePlant;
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

#[test]
fn a_braked_stop_from_20_m_per_s_ends_at_rest_without_creep() {
    let params = VehicleParams::default();
    let amps = 3.0;
    // Brake force at the road: 2 mu_pad rd Tb / gb per ampere, over Rw.
    let b = &params.brake;
    let torque =
        2.0 * b.pad_friction * b.pad_radius * b.motor_torque_constant / b.ball_screw_gain * amps;
    let total_mass = params.body.mass + 4.0 * params.wheel.unsprung_mass;
    let decel = 4.0 * torque / params.wheel.radius / total_mass;
    let car = VehiclePlant::new(Vehicle::new(params).unwrap());
    let x0 = car.initial_state(20.0);
    let geometry = car.geometry();
    let config = SimConfig {
        duration: 20.0,
        output: standard_output(0.01, &[]),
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
        SteerProfile::none(),
    )
    .unwrap();
    let tr = sim.run(|_| {}).unwrap();
    let t = tr.column("t").unwrap();
    let u = tr.column("u").unwrap();
    let x = tr.column("x").unwrap();
    let t_stop = 20.0 / decel;
    let rest = t
        .iter()
        .zip(&u)
        .find(|(_, u)| u.abs() < 0.01)
        .map(|(t, _)| *t)
        .expect("the car comes to rest");
    eprintln!(
        "constant-deceleration stop {t_stop:.2} s ({decel:.2} m/s^2); below 1 cm/s at {rest:.2} s"
    );
    assert!(
        rest > t_stop - 0.2,
        "stopped at {rest} s, faster than {t_stop} s"
    );
    assert!(
        rest < t_stop + 1.5,
        "still moving at {rest} s (stop {t_stop} s)"
    );
    // From 2 s after coming to rest: no rolling on, no creep.
    let after: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= rest + 2.0).collect();
    let worst = after.iter().map(|&k| u[k].abs()).fold(0.0, f64::max);
    let drift = x[*after.last().unwrap()] - x[after[0]];
    eprintln!("after rest: largest |u| {worst:.2e} m/s, drift {drift:.2e} m");
    // A pitch rebound decaying through the viscous laws: a few mm/s at
    // most, gone by the end, and no net travel.
    assert!(worst < 2e-3, "|u| {worst} m/s after rest");
    assert!(u[u.len() - 1].abs() < 1e-4, "u(20 s) {}", u[u.len() - 1]);
    assert!(drift.abs() < 1e-3, "drift {drift} m after rest");
    // Distance: about U^2 / (2 a) plus the regularised tail.
    let distance = x[x.len() - 1];
    assert!(
        (distance / (400.0 / (2.0 * decel)) - 1.0).abs() < 0.1,
        "{distance} m"
    );
}
