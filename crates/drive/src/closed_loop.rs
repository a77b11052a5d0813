//! The vehicle loop: the generic [`Simulation`] with a driver and a road.
//!
//! Two [`Feed`]s make a drive out of the generic loop:
//!
//! * [`DriverFeed`] drives the plant input `handwheel_rate` \[rad/s\] from a
//!   [`SteerProfile`] (exact at every stage time; its breakpoints stop the
//!   integration) and offers the signals `handwheel_angle` \[rad\],
//!   `handwheel_rate` \[rad/s\], `driver_delta` \[rad\] (road-wheel command,
//!   steering ratio times hand-wheel angle) and `yaw_rate_ref` \[rad/s\]
//!   (the neutral-steer yaw rate `U driver_delta / L`, with `U` the true
//!   forward speed `u`, or the speed the yaw controller's reference is held
//!   at: [`DriverFeed::with_reference_speed`]).
//! * [`RoadFeed`] drives `road_velocity_<i>` \[m/s, up\] under each wheel:
//!   the car's distance along the road advances at the forward speed `u`
//!   sampled at the tick, front wheels at `s + a`, rear wheels at `s - b`,
//!   left wheels on the left track.
//!
//! The vehicle's dimensions come from its own parameters
//! ([`crate::vehicle_plant::VehiclePlant::geometry`]); nothing keeps a copy.

use std::cell::Cell;

use bondsim_sim::controller::Controller;
use bondsim_sim::error::{ParamError, SetupError};
use bondsim_sim::feed::{Feed, PlantSignals};
use bondsim_sim::plant::{Plant, SignalKind, index_of};
use bondsim_sim::runner::{OutputSpec, SensorSuite, SimConfig, SimError, Simulation};

use crate::controller::NeutralSteer;
use crate::driver::SteerProfile;
use crate::geometry::VehicleGeometry;
use crate::path_follower::PathFollower;
use crate::road::Road;
use crate::scenario::ScenarioParts;
use crate::speed::Longitudinal;

/// The columns every vehicle trace has, in this order (unless replaced
/// with [`OutputSpec::columns`]).
pub const STANDARD_COLUMNS: &[&str] = &[
    "t",
    "u",
    "v",
    "yaw_rate",
    "yaw_rate_ref",
    "ay",
    "ax",
    "delta",
    "driver_delta",
    "handwheel_angle",
    "steer_motor_current",
    "brake_current_fl",
    "brake_current_fr",
    "brake_current_rl",
    "brake_current_rr",
    "slip_fl",
    "slip_fr",
    "slip_rl",
    "slip_rr",
    "normal_force_fl",
    "normal_force_fr",
    "normal_force_rl",
    "normal_force_rr",
    "x",
    "y",
    "psi",
];

/// [`STANDARD_COLUMNS`] at `interval` \[s\], followed by `extra` columns
/// that are not already present.
///
/// ```
/// let spec = bondsim_drive::closed_loop::standard_output(0.01, &["az".to_string()]);
/// assert_eq!(spec.columns[0], "t");
/// assert_eq!(spec.columns.last().unwrap(), "az");
/// ```
pub fn standard_output(interval: f64, extra: &[String]) -> OutputSpec {
    let mut columns: Vec<String> = STANDARD_COLUMNS.iter().map(|s| s.to_string()).collect();
    for e in extra {
        if !columns.contains(e) {
            columns.push(e.clone());
        }
    }
    OutputSpec { interval, columns }
}

/// The driver as a [`Feed`]: drives `handwheel_rate`, offers
/// `handwheel_angle`, `handwheel_rate`, `driver_delta` and `yaw_rate_ref`.
///
/// Besides the open-loop [`SteerProfile`] the driver may steer in closed
/// loop ([`DriverFeed::with_path_follower`]: the law's hand-wheel rate is
/// computed from the true outputs at each tick, held until the next, and
/// added to the profile's) and work the pedals
/// ([`DriverFeed::with_speed`]: drives `drive_torque_<i>`). The hand-wheel
/// angle it offers is the profile's plus the exact integral of the held
/// closed-loop rate, so `driver_delta` and `yaw_rate_ref` (the paper's
/// controllers' reference) follow what the driver actually steers.
#[derive(Debug, Clone)]
pub struct DriverFeed {
    profile: SteerProfile,
    ratio: f64,
    reference: NeutralSteer,
    rate_in: usize,
    speed_out: usize,
    follower: Option<PathFollower>,
    speed: Option<Longitudinal>,
    /// Closed-loop hand-wheel rate held over the tick \[rad/s\].
    held_rate: f64,
    /// Integral of `held_rate` up to the last tick \[rad\].
    offset: f64,
}

/// The signals [`DriverFeed`] offers, in order.
const DRIVER_SIGNALS: [&str; 4] = [
    "handwheel_angle",
    "handwheel_rate",
    "driver_delta",
    "yaw_rate_ref",
];

impl DriverFeed {
    /// A driver following `profile` with the vehicle's dimensions.
    pub fn new(profile: SteerProfile, geometry: &VehicleGeometry) -> Result<Self, ParamError> {
        geometry.validate()?;
        Ok(Self {
            profile,
            ratio: geometry.steering_ratio,
            reference: NeutralSteer::new(geometry.wheelbase())?,
            rate_in: 0,
            speed_out: 0,
            follower: None,
            speed: None,
            held_rate: 0.0,
            offset: 0.0,
        })
    }

    /// Adds closed-loop steering along a path.
    #[must_use]
    pub fn with_path_follower(mut self, follower: PathFollower) -> Self {
        self.follower = Some(follower);
        self
    }

    /// Adds the speed hold / throttle release / brake pedal.
    #[must_use]
    pub fn with_speed(mut self, speed: Longitudinal) -> Self {
        self.speed = Some(speed);
        self
    }

    /// The same driver with `yaw_rate_ref` at a held speed \[m/s, finite,
    /// >= 0\], or at the true forward speed `u` for `None` (the default).
    pub fn with_reference_speed(self, speed: Option<f64>) -> Result<Self, ParamError> {
        Ok(Self {
            reference: self.reference.with_speed(speed)?,
            ..self
        })
    }

    /// The hand-wheel profile.
    pub fn profile(&self) -> &SteerProfile {
        &self.profile
    }

    /// The path follower, if any.
    pub fn path_follower(&self) -> Option<&PathFollower> {
        self.follower.as_ref()
    }
}

impl Feed for DriverFeed {
    fn name(&self) -> &str {
        "driver"
    }

    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<Vec<usize>, SetupError> {
        self.rate_in = index_of(plant.inputs, "handwheel_rate", SignalKind::Input, "driver")?;
        self.speed_out = index_of(plant.outputs, "u", SignalKind::Output, "driver")?;
        let mut claimed = vec![self.rate_in];
        if let Some(f) = self.follower.as_mut() {
            f.bind(plant.outputs)?;
        }
        if let Some(s) = self.speed.as_mut() {
            claimed.extend(s.bind(plant.inputs, plant.outputs)?);
        }
        Ok(claimed)
    }

    #[inline]
    fn write_inputs(&self, t: f64, piece: f64, u: &mut [f64]) {
        let rate = self.profile.rate_in_piece(t, piece);
        u[self.rate_in] = if self.follower.is_some() {
            rate + self.held_rate
        } else {
            rate
        };
        if let Some(s) = &self.speed {
            s.write_inputs(u);
        }
    }

    fn observe(&mut self, t: f64, y: &[f64]) {
        if let Some(f) = self.follower.as_mut() {
            let theta = self.profile.angle(t) + self.offset;
            self.held_rate = f.update(t, y, theta);
        }
        if let Some(s) = self.speed.as_mut() {
            s.update(t, y);
        }
    }

    fn advance(&mut self, t0: f64, t1: f64) {
        if self.follower.is_some() {
            self.offset += self.held_rate * (t1 - t0);
        }
    }

    fn reset(&mut self) {
        self.held_rate = 0.0;
        self.offset = 0.0;
        if let Some(f) = self.follower.as_mut() {
            f.reset();
        }
        if let Some(s) = self.speed.as_mut() {
            s.reset();
        }
    }

    fn breakpoints(&self) -> &[f64] {
        self.profile.breakpoints()
    }

    fn varies_on(&self, ta: f64, tb: f64) -> bool {
        self.profile.rate_varies_on(ta, tb)
    }

    fn hidden_within(&self, ta: f64, tb: f64) -> bool {
        self.profile.transition_within(ta, tb)
    }

    fn constant_on(&self, ta: f64, tb: f64) -> bool {
        // The follower's correction and the pedals are held over the tick.
        self.profile.rate_constant_on(ta, tb)
    }

    fn write_mean_inputs(&self, ta: f64, tb: f64, u: &mut [f64]) {
        // The profile's part exactly; the follower's correction and the
        // speed hold are held over the tick anyway.
        let rate = self.profile.mean_rate(ta, tb);
        u[self.rate_in] = if self.follower.is_some() {
            rate + self.held_rate
        } else {
            rate
        };
        if let Some(s) = &self.speed {
            s.write_inputs(u);
        }
    }

    fn signals(&self) -> Vec<String> {
        DRIVER_SIGNALS.iter().map(|s| s.to_string()).collect()
    }

    fn signal_units(&self) -> Vec<String> {
        ["rad", "rad/s", "rad", "rad/s"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    fn write_signals(&self, t: f64, y: &[f64], out: &mut [f64]) {
        let (mut angle, mut rate) = self.profile.eval(t, t);
        if self.follower.is_some() {
            angle += self.offset;
            rate += self.held_rate;
        }
        let delta = self.ratio * angle;
        out[0] = angle;
        out[1] = rate;
        out[2] = delta;
        out[3] = self.reference.yaw_rate(y[self.speed_out], delta);
    }
}

/// The road as a [`Feed`]: drives `road_velocity_<i>` under each wheel.
///
/// The distance `s` of the centre of gravity along the road advances at
/// the forward speed `u` sampled at each tick (the outputs at `t = 0` are
/// evaluated with the road at rest, before the speed is known).
#[derive(Debug, Clone)]
pub struct RoadFeed {
    road: Road,
    /// Plant input per corner fl, fr, rl, rr; the left wheels (fl, rl) run
    /// on the left track.
    inputs: [usize; 4],
    /// Offsets of the front and rear axles from the cg along the road
    /// \[m\]: `a`, `-b`.
    front: f64,
    rear: f64,
    speed_out: usize,
    /// Distance of the cg along the road at the last tick \[m\].
    s: f64,
    /// Forward speed sampled at the last tick \[m/s\].
    speed: f64,
    /// The last tick \[s\].
    t_tick: f64,
    /// The cg distance of the last evaluation and the slopes under the
    /// four wheels there: RK4's two midpoint stages share their time, and
    /// a tick's outputs are taken where the last stage ended, so about a
    /// third of the evaluations repeat the one before.
    last: Cell<(f64, [f64; 4])>,
}

/// No evaluation yet.
const NO_SLOPES: (f64, [f64; 4]) = (f64::NAN, [f64::NAN; 4]);

impl RoadFeed {
    /// The road `road` under a vehicle with dimensions `geometry`.
    pub fn new(road: Road, geometry: &VehicleGeometry) -> Result<Self, ParamError> {
        geometry.validate()?;
        Ok(Self {
            road,
            inputs: [0; 4],
            front: geometry.front_axle,
            rear: -geometry.rear_axle,
            speed_out: 0,
            s: 0.0,
            speed: 0.0,
            t_tick: 0.0,
            last: Cell::new(NO_SLOPES),
        })
    }

    /// The road.
    pub fn road(&self) -> &Road {
        &self.road
    }
}

impl Feed for RoadFeed {
    fn name(&self) -> &str {
        "road"
    }

    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<Vec<usize>, SetupError> {
        let mut claimed = Vec::with_capacity(4);
        for (j, corner) in self.inputs.iter_mut().zip(crate::CORNERS) {
            let name = format!("road_velocity_{corner}");
            *j = index_of(plant.inputs, &name, SignalKind::Input, "road")?;
            claimed.push(*j);
        }
        self.speed_out = index_of(plant.outputs, "u", SignalKind::Output, "road")?;
        Ok(claimed)
    }

    #[inline]
    fn write_inputs(&self, t: f64, _piece: f64, u: &mut [f64]) {
        let s = self.s + self.speed * (t - self.t_tick);
        let (s_last, mut slopes) = self.last.get();
        if s.to_bits() != s_last.to_bits() {
            // An axle's two wheels share the distance, so the table index.
            let [fl, fr] = self.road.slopes(s + self.front);
            let [rl, rr] = self.road.slopes(s + self.rear);
            slopes = [fl, fr, rl, rr];
            self.last.set((s, slopes));
        }
        // The same product as `Road::velocity`.
        for (&j, slope) in self.inputs.iter().zip(slopes) {
            u[j] = self.speed * slope;
        }
    }

    fn observe(&mut self, _t: f64, y: &[f64]) {
        self.speed = y[self.speed_out];
    }

    fn advance(&mut self, t0: f64, t1: f64) {
        self.s += self.speed * (t1 - t0);
        self.t_tick = t1;
    }

    fn reset(&mut self) {
        self.s = 0.0;
        self.speed = 0.0;
        self.t_tick = 0.0;
        self.last.set(NO_SLOPES);
    }
}

/// The vehicle loop: `plant` from `x0` with the driver and the road as
/// feeds (in that order), the controllers and sensors, under `config`.
///
/// ```
/// use bondsim_sim::controller::Controller;
/// use bondsim_sim::runner::{SensorSuite, SimConfig};
/// use bondsim_drive::closed_loop::{simulation, standard_output};
/// use bondsim_drive::controller::{Skyhook, SkyhookParams};
/// use bondsim_drive::driver::SteerProfile;
/// use bondsim_drive::road::{RandomRoadParams, Road};
/// use bondsim_drive::test_plant::TestCar;
///
/// let car = TestCar::default();
/// let x0 = car.initial_state(12.5);
/// let config = SimConfig {
///     duration: 1.0,
///     output: standard_output(0.01, &[]),
///     ..Default::default()
/// };
/// let controllers: Vec<Box<dyn Controller>> =
///     vec![Box::new(Skyhook::new(SkyhookParams::default()).unwrap())];
/// let road = Road::random(&RandomRoadParams::default(), -3.0, 30.0).unwrap();
/// let driver = SteerProfile::ramp(45f64.to_radians(), 0.1, 0.5).unwrap();
/// let geometry = car.geometry();
/// let mut sim = simulation(car, x0, config, geometry, controllers, SensorSuite::new(), road, driver)
///     .unwrap();
/// let trace = sim.run(|_| {}).unwrap();
/// assert_eq!(trace.len(), 101);
/// assert!(trace.column("yaw_rate").unwrap()[100] > 0.05);
/// ```
#[allow(clippy::too_many_arguments)]
pub fn simulation<P: Plant>(
    plant: P,
    x0: Vec<f64>,
    config: SimConfig,
    geometry: VehicleGeometry,
    controllers: Vec<Box<dyn Controller>>,
    sensors: SensorSuite,
    road: Road,
    driver: SteerProfile,
) -> Result<Simulation<P>, SimError> {
    let feeds: Vec<Box<dyn Feed>> = vec![
        Box::new(DriverFeed::new(driver, &geometry)?),
        Box::new(RoadFeed::new(road, &geometry)?),
    ];
    Simulation::new(plant, x0, config, controllers, sensors, feeds)
}

/// [`simulation`] with a driver built beforehand (closed-loop steering,
/// speed hold): `driver` and a road feed under `geometry`.
#[allow(clippy::too_many_arguments)]
pub fn simulation_with_driver<P: Plant>(
    plant: P,
    x0: Vec<f64>,
    config: SimConfig,
    geometry: VehicleGeometry,
    controllers: Vec<Box<dyn Controller>>,
    sensors: SensorSuite,
    road: Road,
    driver: DriverFeed,
) -> Result<Simulation<P>, SimError> {
    let feeds: Vec<Box<dyn Feed>> =
        vec![Box::new(driver), Box::new(RoadFeed::new(road, &geometry)?)];
    Simulation::new(plant, x0, config, controllers, sensors, feeds)
}

/// [`simulation`] from the parts built by
/// [`crate::scenario::Scenario::build`]; the driver's `yaw_rate_ref` uses
/// the parts' `reference_speed`.
pub fn from_parts<P: Plant>(
    plant: P,
    x0: Vec<f64>,
    parts: ScenarioParts,
) -> Result<Simulation<P>, SimError> {
    let g = parts.geometry;
    let mut driver =
        DriverFeed::new(parts.driver, &g)?.with_reference_speed(parts.reference_speed)?;
    if let Some(sp) = parts.speed {
        driver = driver.with_speed(Longitudinal::new(sp)?);
    }
    if let Some((path, fp)) = parts.path {
        driver = driver.with_path_follower(PathFollower::new(
            fp,
            path,
            g.front_axle,
            g.wheelbase(),
            g.steering_ratio,
        )?);
    }
    let feeds: Vec<Box<dyn Feed>> = vec![
        Box::new(driver),
        Box::new(RoadFeed::new(parts.road, &parts.geometry)?),
    ];
    Simulation::new(
        plant,
        x0,
        parts.config,
        parts.controllers,
        parts.sensors,
        feeds,
    )
}
