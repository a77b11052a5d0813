//! What every procedure shares: the vehicle under test, the control
//! variants, the runs and their errors.

use std::sync::Arc;

use bondsim_drive::closed_loop::{DriverFeed, simulation_with_driver};
use bondsim_drive::controller::{
    BrakeYaw, BrakeYawParams, NeutralSteer, ReferenceSpeed, SteerYaw, SteerYawParams,
};
use bondsim_drive::driver::SteerProfile;
use bondsim_drive::path::Path;
use bondsim_drive::path_follower::{PathFollower, PathFollowerParams};
use bondsim_drive::road::Road;
use bondsim_drive::speed::{Longitudinal, LongitudinalParams};
use bondsim_drive::vehicle_plant::VehiclePlant;
use bondsim_sim::controller::{Controller, Passive};
use bondsim_sim::runner::{OutputSpec, SensorSuite, SimConfig};
use bondsim_sim::trace::Trace;
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use serde::Serialize;
use thiserror::Error;

/// Why a procedure could not run (a procedure that ran but whose car could
/// not do what the test asks, e.g. reach its speed, reports that in its
/// [`crate::Report`] instead).
#[derive(Debug, Error)]
pub enum SafetyError {
    /// No procedure of that name.
    #[error("unknown test procedure `{name}`; known procedures: {known}")]
    UnknownProcedure {
        /// The name asked for.
        name: String,
        /// The known names.
        known: String,
    },
    /// No control variant of that name.
    #[error("unknown control `{name}`; expected one of: none, steer, brake")]
    UnknownControl {
        /// The name asked for.
        name: String,
    },
    /// The vehicle parameters are invalid.
    #[error("vehicle: {0}")]
    Vehicle(String),
    /// A setting of the procedure is out of range.
    #[error("{procedure}: `{key}`: expected {expected}, found {found}")]
    Setting {
        /// The procedure.
        procedure: &'static str,
        /// The setting.
        key: String,
        /// What is valid.
        expected: String,
        /// The value.
        found: String,
    },
    /// A run could not be set up or failed.
    #[error("{run}: {message}")]
    Run {
        /// Which run.
        run: String,
        /// What happened.
        message: String,
    },
}

/// A control variant: the car as built, or with one of the paper's yaw
/// controllers (section 4; their settings are [`TestSetup::steer`] and
/// [`TestSetup::brake`], by default `bondsim_drive::controller`'s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// No yaw controller (passive suspension, no actuator).
    None,
    /// PI yaw-rate control by the additive-steering motor.
    Steer,
    /// PI yaw-rate control by differential braking with slip limit.
    Brake,
}

impl Control {
    /// All three, in report order.
    pub const ALL: [Control; 3] = [Control::None, Control::Steer, Control::Brake];

    /// `none`, `steer` or `brake`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Steer => "steer",
            Self::Brake => "brake",
        }
    }

    /// A label for tables and legends.
    pub fn label(self) -> &'static str {
        match self {
            Self::None => "uncontrolled",
            Self::Steer => "steering control",
            Self::Brake => "brake control",
        }
    }

    /// The variant called `name`.
    pub fn from_name(name: &str) -> Result<Self, SafetyError> {
        match name.to_ascii_lowercase().as_str() {
            "none" | "uncontrolled" => Ok(Self::None),
            "steer" => Ok(Self::Steer),
            "brake" => Ok(Self::Brake),
            _ => Err(SafetyError::UnknownControl {
                name: name.to_string(),
            }),
        }
    }
}

/// The vehicle under test and the variants to run.
#[derive(Debug, Clone)]
pub struct TestSetup {
    /// The vehicle's parameters (default: Table 1).
    pub params: VehicleParams,
    /// The control variants, in report order (default: all three).
    pub controls: Vec<Control>,
    /// How the vehicle is named in reports (default `Table 1 (vehicle/default.toml)`).
    pub vehicle_label: String,
    /// Worker threads for the runs (default: the machine's cores). Results
    /// do not depend on it.
    pub threads: usize,
    /// Settings of the steering-control variant's PI (a test file's
    /// `[control.steer]`; default `bondsim_drive`'s, the gains of the
    /// demo scenario `scenarios/steer_control.toml`).
    pub steer: SteerYawParams,
    /// Settings of the brake-control variant's PI (a test file's
    /// `[control.brake]`; default `bondsim_drive`'s).
    pub brake: BrakeYawParams,
}

impl Default for TestSetup {
    fn default() -> Self {
        Self::new(VehicleParams::default(), Control::ALL.to_vec())
    }
}

/// The trace columns every procedure records.
pub const COLUMNS: &[&str] = &[
    "t",
    "u",
    "v",
    "x",
    "y",
    "psi",
    "yaw_rate",
    "yaw_rate_ref",
    "ay",
    "ax",
    "sideslip",
    "roll",
    "delta",
    "handwheel_angle",
    "steer_motor_current",
    "brake_current_fl",
    "brake_current_fr",
    "brake_current_rl",
    "brake_current_rr",
];

/// One run of a procedure: how long, from what speed, which inputs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// A name for messages, e.g. `SWD 1.5 A left`.
    pub name: String,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Initial forward speed \[m/s\], straight ahead at static equilibrium.
    pub speed: f64,
    /// Open-loop hand-wheel profile.
    pub steer: SteerProfile,
    /// Speed hold / throttle release / brake pedal; `None` = coast.
    pub pedals: Option<LongitudinalParams>,
    /// Closed-loop steering along a path.
    pub path: Option<(Arc<Path>, PathFollowerParams)>,
    /// Trace output interval \[s\]; default 0.005.
    pub interval: f64,
}

impl RunSpec {
    /// A coasting open-loop run.
    pub fn open_loop(
        name: impl Into<String>,
        duration: f64,
        speed: f64,
        steer: SteerProfile,
    ) -> Self {
        Self {
            name: name.into(),
            duration,
            speed,
            steer,
            pedals: None,
            path: None,
            interval: 0.005,
        }
    }
}

impl TestSetup {
    /// `params` with the variants `controls` (an empty list means all).
    pub fn new(params: VehicleParams, controls: Vec<Control>) -> Self {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self {
            params,
            controls: if controls.is_empty() {
                Control::ALL.to_vec()
            } else {
                controls
            },
            vehicle_label: "Table 1 (vehicle/default.toml)".into(),
            threads,
            steer: SteerYawParams::default(),
            brake: BrakeYawParams::default(),
        }
    }

    /// One paragraph per yaw-controlled variant of the setup: the
    /// controller's settings, so a report says which gains it judged
    /// (`bondsim test` writes them into `report.md` and `report.json`):
    /// "default settings" or "settings given" (a test file's
    /// `[control.steer]`, a sweep's `control.steer.*` axes).
    pub fn controller_notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        let origin = |default: bool| {
            if default {
                "default settings"
            } else {
                "settings given"
            }
        };
        if self.controls.contains(&Control::Steer) {
            let p = &self.steer;
            let from = origin(*p == SteerYawParams::default());
            out.push(format!(
                "Steering control ({from}): kp = {} A/(rad/s), ki = {} A/rad, current_limit = {} A, period = {} s, reference_speed = {}.",
                p.kp, p.ki, p.current_limit, p.period, p.reference_speed
            ));
        }
        if self.controls.contains(&Control::Brake) {
            let p = &self.brake;
            let from = origin(*p == BrakeYawParams::default());
            out.push(format!(
                "Brake control ({from}): kp = {} A/(rad/s), ki = {} A/rad, current_limit = {} A, slip_limit = {}, slip_action = {}, deadband = {} rad/s, period = {} s, reference_speed = {}.",
                p.kp,
                p.ki,
                p.current_limit,
                p.slip_limit,
                format!("{:?}", p.slip_action).to_lowercase(),
                p.deadband,
                p.period,
                p.reference_speed
            ));
        }
        out
    }

    /// The plant for the parameters.
    pub fn plant(&self) -> Result<VehiclePlant, SafetyError> {
        Vehicle::new(self.params.clone())
            .map(VehiclePlant::new)
            .map_err(|e| SafetyError::Vehicle(e.to_string()))
    }

    /// The linear bicycle model's understeer gradient \[rad per m/s^2 at
    /// the road wheels\].
    pub fn understeer_gradient(&self) -> f64 {
        let p = &self.params;
        let c = p.tyre.cornering_stiffness_per_axle;
        p.body.mass / p.wheelbase() * (p.body.cg_to_rear_axle / c - p.body.cg_to_front_axle / c)
    }

    /// Path-follower settings with the feed-forward of this vehicle.
    pub fn follower_params(&self) -> PathFollowerParams {
        PathFollowerParams {
            understeer_gradient: self.understeer_gradient(),
            ..Default::default()
        }
    }

    /// Runs `spec` with `control` on a smooth road; the trace has
    /// [`COLUMNS`].
    pub fn run(&self, control: Control, spec: &RunSpec) -> Result<Trace, SafetyError> {
        let err = |m: String| SafetyError::Run {
            run: format!("{} ({})", spec.name, control.label()),
            message: m,
        };
        let plant = self.plant()?;
        let g = plant.geometry();
        let mut driver = DriverFeed::new(spec.steer.clone(), &g).map_err(|e| err(e.to_string()))?;
        if let Some(p) = &spec.pedals {
            driver =
                driver.with_speed(Longitudinal::new(p.clone()).map_err(|e| err(e.to_string()))?);
        }
        if let Some((path, fp)) = &spec.path {
            let f = PathFollower::new(
                *fp,
                path.clone(),
                g.front_axle,
                g.wheelbase(),
                g.steering_ratio,
            )
            .map_err(|e| err(e.to_string()))?;
            driver = driver.with_path_follower(f);
        }
        // A reference speed of "initial" is the run's initial speed.
        let reference = |speed: ReferenceSpeed| {
            NeutralSteer::new(g.wheelbase())
                .and_then(|r| r.with_speed(speed.resolve(spec.speed)))
                .map_err(|e| err(e.to_string()))
        };
        let mut controllers: Vec<Box<dyn Controller>> =
            vec![Box::new(Passive::new("passive suspension"))];
        match control {
            Control::None => {}
            Control::Steer => controllers.push(Box::new(
                SteerYaw::new(self.steer, reference(self.steer.reference_speed)?)
                    .map_err(|e| err(e.to_string()))?,
            )),
            Control::Brake => controllers.push(Box::new(
                BrakeYaw::new(self.brake, reference(self.brake.reference_speed)?)
                    .map_err(|e| err(e.to_string()))?,
            )),
        }
        let config = SimConfig {
            duration: spec.duration,
            output: OutputSpec {
                interval: spec.interval,
                columns: COLUMNS.iter().map(|s| s.to_string()).collect(),
            },
            ..Default::default()
        };
        let x0 = plant.initial_state(spec.speed);
        let mut sim = simulation_with_driver(
            plant,
            x0,
            config,
            g,
            controllers,
            SensorSuite::new(),
            Road::smooth(),
            driver,
        )
        .map_err(|e| err(e.to_string()))?;
        sim.run(|_| {}).map_err(|e| err(e.to_string()))
    }

    /// Runs every job, spread over [`TestSetup::threads`] threads; the
    /// results come back in the order of `jobs` and do not depend on the
    /// thread count.
    pub fn run_all(&self, jobs: &[(Control, RunSpec)]) -> Vec<Result<Trace, SafetyError>> {
        let n = self.threads.clamp(1, jobs.len().max(1));
        if n == 1 {
            return jobs.iter().map(|(c, s)| self.run(*c, s)).collect();
        }
        let next = std::sync::atomic::AtomicUsize::new(0);
        let mut out: Vec<Option<Result<Trace, SafetyError>>> =
            (0..jobs.len()).map(|_| None).collect();
        let results = std::sync::Mutex::new(&mut out);
        std::thread::scope(|scope| {
            for _ in 0..n {
                scope.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= jobs.len() {
                            break;
                        }
                        let r = self.run(jobs[k].0, &jobs[k].1);
                        if let Ok(mut g) = results.lock() {
                            g[k] = Some(r);
                        }
                    }
                });
            }
        });
        out.into_iter()
            .enumerate()
            .map(|(k, r)| {
                r.unwrap_or_else(|| {
                    Err(SafetyError::Run {
                        run: jobs[k].1.name.clone(),
                        message: "the run's thread stopped unexpectedly".into(),
                    })
                })
            })
            .collect()
    }
}

/// Column `name` of `trace` (every procedure's trace has [`COLUMNS`]).
pub(crate) fn col(trace: &Trace, name: &str) -> Vec<f64> {
    trace.column(name).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_notes_name_the_gains_of_the_variants_run() {
        let mut setup = TestSetup::new(VehicleParams::default(), vec![Control::None]);
        assert!(setup.controller_notes().is_empty());
        setup.controls = Control::ALL.to_vec();
        setup.steer.ki = 300.0;
        let notes = setup.controller_notes();
        assert_eq!(notes.len(), 2);
        assert!(
            notes[0].starts_with("Steering control (settings given): kp = 100 A/(rad/s), ki = 300 A/rad, current_limit = 20 A"),
            "{}",
            notes[0]
        );
        assert!(
            notes[1].starts_with(
                "Brake control (default settings): kp = 300 A/(rad/s), ki = 3000 A/rad"
            ),
            "{}",
            notes[1]
        );
        assert!(notes[1].contains("slip_action = release"), "{}", notes[1]);
    }
}
