//! The paper's yaw controllers inside the vehicle FMU, off by default.
//!
//! The FMU parameter `control.yaw` (an enumeration: 1 none, 2 steer, 3
//! brake) switches on one of the built-in yaw controllers of
//! `bondsim_drive::controller` with the settings a scenario's `[control]`
//! section has by default: [`SteerYaw`] (PI on the yaw-rate error through
//! `steer_motor_current`) or [`BrakeYaw`] (PI through the four
//! `brake_current_<i>`, with the slip limiter), both tracking the
//! neutral-steer reference `r_des = u delta / L` at the measured speed,
//! ticked every `period` (1 ms) with a zero-order hold in between.
//!
//! Inside `fmi2DoStep` the instance ticks the controller exactly as
//! `bondsim run`'s runner does at `t = 0, P, 2P, ...` (from the
//! experiment's start time): the outputs at the
//! tick (with the commands held from the last tick) are its measurements,
//! together with `t`, `handwheel_angle` (the FMU's state
//! `steering.handwheel_angle`, the integral of the importer's
//! `handwheel_rate`), `handwheel_rate`, `driver_delta` (steering ratio
//! times the hand-wheel angle) and `yaw_rate_ref`; its commands replace
//! the inputs it claims until the next tick. So a co-simulation with
//! `control.yaw = steer` reproduces `bondsim run` of the same manoeuvre
//! with `[control] yaw = "steer"` (test_vehicle_fmu.py asks for 1e-6).
//!
//! The inputs a controller claims are driven by it: values the importer
//! sets for them are accepted and ignored, and reading them gives the
//! controller's command. Model Exchange has no built-in controllers (they
//! are discrete and would need time events at every tick); setting
//! `control.yaw` there is an error at `fmi2ExitInitializationMode`.

use bondsim_drive::controller::{BrakeYaw, BrakeYawParams, NeutralSteer, SteerYaw, SteerYawParams};
use bondsim_sim::controller::{Commands, Controller, MeasId, Measurements};
use bondsim_vehicle::Vehicle;

/// Which built-in yaw controller runs (`control.yaw`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YawControl {
    /// No controller: the importer drives every input (the default).
    #[default]
    None = 1,
    /// [`SteerYaw`]: PI through `steer_motor_current`.
    Steer = 2,
    /// [`BrakeYaw`]: PI through `brake_current_<i>`, slip-limited.
    Brake = 3,
}

impl YawControl {
    /// From the enumeration value.
    pub fn from_value(v: i32) -> Option<Self> {
        match v {
            1 => Some(Self::None),
            2 => Some(Self::Steer),
            3 => Some(Self::Brake),
            _ => None,
        }
    }

    /// The scenario's name of the mode (`none`, `steer`, `brake`).
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Steer => "steer",
            Self::Brake => "brake",
        }
    }
}

/// The measurements besides the plant outputs, in the runner's order of
/// the driver's signals.
const EXTRA: [&str; 5] = [
    "t",
    "handwheel_angle",
    "handwheel_rate",
    "driver_delta",
    "yaw_rate_ref",
];

/// A built-in controller bound to the vehicle's signals.
pub struct BuiltIn {
    controller: Box<dyn Controller>,
    meas: Measurements,
    cmd: Commands,
    /// Measurement handles of the outputs, then of [`EXTRA`].
    outputs: Vec<MeasId>,
    extra: [MeasId; 5],
    /// Plant inputs the controller drives.
    claimed: Vec<usize>,
    period: f64,
    /// The first tick's time (the experiment's start) \[s\].
    start: f64,
    /// Index of the next tick, at `start + next * period`.
    next: u64,
    handwheel_state: usize,
    handwheel_rate_input: usize,
    speed_output: usize,
    steering_ratio: f64,
    reference: NeutralSteer,
}

impl std::fmt::Debug for BuiltIn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuiltIn")
            .field("controller", &self.controller.name())
            .field("claimed", &self.claimed)
            .field("period", &self.period)
            .field("next", &self.next)
            .finish()
    }
}

impl BuiltIn {
    /// The controller of `mode` for `vehicle`, first ticked at `start`
    /// \[s\]; `None` for [`YawControl::None`]. Errors are messages (a
    /// vehicle whose signals the controllers do not find: a bug).
    pub fn new(mode: YawControl, vehicle: &Vehicle, start: f64) -> Result<Option<Self>, String> {
        let p = vehicle.params();
        let reference = NeutralSteer::new(p.wheelbase()).map_err(|e| e.to_string())?;
        let mut controller: Box<dyn Controller> = match mode {
            YawControl::None => return Ok(None),
            YawControl::Steer => Box::new(
                SteerYaw::new(SteerYawParams::default(), reference).map_err(|e| e.to_string())?,
            ),
            YawControl::Brake => Box::new(
                BrakeYaw::new(BrakeYawParams::default(), reference).map_err(|e| e.to_string())?,
            ),
        };
        let m = vehicle.model();
        let mut names: Vec<String> = m.outputs().iter().map(|s| s.name.clone()).collect();
        names.extend(EXTRA.iter().map(|s| s.to_string()));
        let meas = Measurements::new(names);
        let inputs: Vec<String> = m.inputs().iter().map(|s| s.name.clone()).collect();
        let mut cmd = Commands::new(inputs.clone());
        cmd.set_claimant(controller.name());
        controller
            .bind(&meas, &mut cmd)
            .map_err(|e| e.to_string())?;
        // Which inputs it claimed: a second claimant is refused exactly
        // those (this set of commands is private, the probe's own claims
        // do no harm).
        let mut probe = cmd.clone();
        probe.set_claimant("probe");
        let claimed: Vec<usize> = inputs
            .iter()
            .enumerate()
            .filter(|(_, n)| probe.claim(n).is_err())
            .map(|(i, _)| i)
            .collect();
        let id = |name: &str| meas.id(name).map_err(|e| e.to_string());
        let outputs = m
            .outputs()
            .iter()
            .map(|s| id(&s.name))
            .collect::<Result<Vec<_>, _>>()?;
        let extra = [
            id(EXTRA[0])?,
            id(EXTRA[1])?,
            id(EXTRA[2])?,
            id(EXTRA[3])?,
            id(EXTRA[4])?,
        ];
        let missing = |what: &str| format!("the vehicle has no {what}");
        Ok(Some(Self {
            period: controller.period(),
            controller,
            outputs,
            extra,
            claimed,
            start,
            next: 0,
            handwheel_state: m
                .state_index("steering.handwheel_angle")
                .ok_or_else(|| missing("state steering.handwheel_angle"))?,
            handwheel_rate_input: m
                .input_index("handwheel_rate")
                .ok_or_else(|| missing("input handwheel_rate"))?,
            speed_output: m.output_index("u").ok_or_else(|| missing("output u"))?,
            steering_ratio: p.steering.gear_ratio,
            reference,
            meas,
            cmd,
        }))
    }

    /// The plant inputs the controller drives.
    pub fn claimed(&self) -> &[usize] {
        &self.claimed
    }

    /// Whether the controller drives plant input `i`.
    pub fn drives(&self, i: usize) -> bool {
        self.claimed.contains(&i)
    }

    /// The controller's period \[s\].
    pub fn period_s(&self) -> f64 {
        self.period
    }

    /// The time of the next tick \[s\].
    pub fn next_tick(&self) -> f64 {
        self.start + self.next as f64 * self.period
    }

    /// One tick at `t` with the outputs `y` at (t, x, u): measurements,
    /// the controller's update, its commands written into `u`.
    pub fn tick(&mut self, t: f64, x: &[f64], u: &mut [f64], y: &[f64]) {
        for (id, &v) in self.outputs.iter().zip(y) {
            self.meas.set(*id, v);
        }
        let angle = x[self.handwheel_state];
        let delta = self.steering_ratio * angle;
        let values = [
            t,
            angle,
            u[self.handwheel_rate_input],
            delta,
            self.reference.yaw_rate(y[self.speed_output], delta),
        ];
        for (id, v) in self.extra.iter().zip(values) {
            self.meas.set(*id, v);
        }
        self.controller.update(t, &self.meas, &mut self.cmd);
        for &i in &self.claimed {
            u[i] = self.cmd.values()[i];
        }
        self.next += 1;
    }
}
