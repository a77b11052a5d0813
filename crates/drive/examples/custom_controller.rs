//! Writing your own controller.
//!
//! A controller implements [`Controller`]: it names the measurements it
//! reads and claims the commands it writes once, in `bind`, and then works
//! with cheap handles in `update`. Here: a yaw-rate *damper* that feeds the
//! yaw rate error back to the steering motor with a proportional gain only,
//! run alongside the built-in skyhook suspension on the bond-graph vehicle.
//!
//! Run with `cargo run -p bondsim-drive --example custom_controller`.

use bondsim_drive::closed_loop::{simulation, standard_output};
use bondsim_drive::controller::{NeutralSteer, Skyhook, SkyhookParams};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::road::{RandomRoadParams, Road};
use bondsim_drive::vehicle_plant::VehiclePlant;
use bondsim_sim::controller::{CmdId, Commands, Controller, MeasId, Measurements};
use bondsim_sim::error::SetupError;
use bondsim_sim::runner::{SensorSuite, SimConfig};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;

/// `steer_motor_current = k (r_des - r)`, limited to +-`limit`.
struct YawP {
    gain: f64,
    limit: f64,
    reference: NeutralSteer,
    /// Handles, filled in by `bind`.
    slots: Option<(MeasId, MeasId, MeasId, CmdId)>,
}

impl Controller for YawP {
    fn period(&self) -> f64 {
        0.005 // 200 Hz; must be a multiple of the simulation tick
    }

    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        self.slots = Some((
            meas.id("yaw_rate")?,
            meas.id("u")?,
            meas.id("driver_delta")?, // supplied by the runner
            cmd.claim("steer_motor_current")?,
        ));
        Ok(())
    }

    fn update(&mut self, _t: f64, meas: &Measurements, cmd: &mut Commands) {
        let Some((r, u, delta, out)) = self.slots else {
            return;
        };
        let r_des = self.reference.yaw_rate(meas.get(u), meas.get(delta));
        let current = (self.gain * (r_des - meas.get(r))).clamp(-self.limit, self.limit);
        cmd.set(out, current); // held until the next update
    }

    fn name(&self) -> &str {
        "yaw P"
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = VehiclePlant::new(Vehicle::new(VehicleParams::default())?);
    let x0 = car.initial_state(12.5);
    let geometry = car.geometry();
    let config = SimConfig {
        duration: 6.0,
        output: standard_output(0.01, &[]),
        ..Default::default()
    };
    let reference = NeutralSteer::new(geometry.wheelbase())?;
    let controllers: Vec<Box<dyn Controller>> = vec![
        Box::new(Skyhook::new(SkyhookParams::default())?),
        Box::new(YawP {
            gain: 300.0,
            limit: 20.0,
            reference,
            slots: None,
        }),
    ];
    let road = Road::random(
        &RandomRoadParams {
            seed: 1,
            ..Default::default()
        },
        -3.0,
        120.0,
    )?;
    let driver = SteerProfile::ramp(45f64.to_radians(), 0.5, 1.0)?;
    let mut sim = simulation(
        car,
        x0,
        config,
        geometry,
        controllers,
        SensorSuite::new(),
        road,
        driver,
    )?;
    let trace = sim.run(|_| {})?;

    let r = trace.column("yaw_rate").unwrap_or_default();
    let r_des = trace.column("yaw_rate_ref").unwrap_or_default();
    let i = trace.column("steer_motor_current").unwrap_or_default();
    let last = trace.len() - 1;
    println!(
        "at t = 6 s: yaw rate {:.4} rad/s, neutral-steer reference {:.4} rad/s, \
         steering current {:.2} A",
        r[last], r_des[last], i[last]
    );
    println!("(a P-only law leaves a steady error; the built-in SteerYaw adds the integral)");
    Ok(())
}
