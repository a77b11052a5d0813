//! PI yaw-rate control through differential braking.

use serde::Deserialize;

use bondsim_sim::controller::{CmdId, Commands, Controller, MeasId, Measurements, Pi};

use super::{NeutralSteer, ReferenceSpeed, default_period};
use crate::CORNERS;
use bondsim_sim::error::{ParamError, SetupError, non_negative, positive};

/// What the slip limiter does to the current of a wheel whose slip
/// magnitude exceeds the limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SlipAction {
    /// Release the brake for that tick (current 0), like an ABS dump
    /// valve; gives the current spikes of the paper's Fig. 13.
    #[default]
    Release,
    /// Scale the current by `slip_limit / |slip|`.
    Scale,
}

/// Settings of [`BrakeYaw`] (scenario table `\[control.brake\]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrakeYawParams {
    /// Proportional gain \[A per rad/s of yaw-rate error\]. Default 300.
    /// Too large: current chatter, the slip limiter acts all the time.
    pub kp: f64,
    /// Integral gain \[A per rad of integrated error\]. Default 3000.
    pub ki: f64,
    /// Largest brake current \[A\]. Default 30. Too large locks the wheel
    /// before the slip limiter can react.
    pub current_limit: f64,
    /// Largest longitudinal slip magnitude of a braked wheel \[-\]. Default
    /// 0.12 (the paper's 12 %). Too large: the braked wheel loses its
    /// lateral grip; too small: little braking force.
    pub slip_limit: f64,
    /// What happens above the slip limit. Default `release`.
    pub slip_action: SlipAction,
    /// Reference yaw rates below this magnitude \[rad/s\] count as driving
    /// straight: no braking, integral cleared. Default 0.01.
    pub deadband: f64,
    /// Update period \[s\]. Default 1e-3.
    pub period: f64,
    /// Speed of the neutral-steer reference `r_des = U delta / L`:
    /// `"measured"` (default: the measured `u` at each tick), `"initial"`
    /// (the scenario's initial speed, held: the paper's reading, under
    /// which the controller loses the car as braking slows it, Figs.
    /// 12-13) or a speed \[m/s, >= 0\], held. See [`ReferenceSpeed`].
    pub reference_speed: ReferenceSpeed,
}

impl Default for BrakeYawParams {
    fn default() -> Self {
        Self {
            kp: 300.0,
            ki: 3000.0,
            current_limit: 30.0,
            slip_limit: 0.12,
            slip_action: SlipAction::Release,
            deadband: 0.01,
            period: default_period(),
            reference_speed: ReferenceSpeed::Measured,
        }
    }
}

impl BrakeYawParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("kp", self.kp)?;
        non_negative("ki", self.ki)?;
        positive("current_limit", self.current_limit)?;
        positive("slip_limit", self.slip_limit)?;
        non_negative("deadband", self.deadband)?;
        positive("period", self.period)?;
        self.reference_speed.validate()?;
        Ok(())
    }
}

/// Corner indices into [`CORNERS`].
const FL: usize = 0;
const FR: usize = 1;
const RL: usize = 2;
const RR: usize = 3;

/// PI control of the yaw rate to the neutral-steer reference by braking
/// one wheel.
///
/// With `s = sign(r_des)` (+1 left turn, -1 right turn), the PI acts on the
/// turn-normalised error `e = s (r_des - r)`; its output `c` is positive
/// when more yaw is needed. `c > 0` brakes the inner rear wheel (left-rear
/// in a left turn, right-rear in a right turn) with current `c`; `c < 0`
/// brakes the outer front wheel (right-front in a left turn, left-front in
/// a right turn) with `-c`. All other brake currents are zero. Braking a
/// left wheel yaws the car left, a right wheel right.
///
/// Slip limiter: if the braked wheel's `|slip|` exceeds `slip_limit`, its
/// current is released (or scaled, see [`SlipAction`]) for that tick, and
/// at the next tick the integral is frozen against growing (the limiter
/// acted, so the PI must not wind up against it).
///
/// Reads `yaw_rate`, `u`, `driver_delta`, `slip_<i>`; writes
/// `brake_current_<i>`.
#[derive(Debug, Clone)]
pub struct BrakeYaw {
    params: BrakeYawParams,
    reference: NeutralSteer,
    pi: Pi,
    dir: f64,
    limited: bool,
    slots: Option<Slots>,
}

#[derive(Debug, Clone)]
struct Slots {
    r: MeasId,
    u: MeasId,
    delta: MeasId,
    slip: Vec<MeasId>,
    current: Vec<CmdId>,
}

impl BrakeYaw {
    /// A braking yaw controller tracking `reference`.
    ///
    /// The reference's speed is used as given, except that a
    /// `params.reference_speed` of [`ReferenceSpeed::Fixed`] holds the
    /// reference at that speed. [`ReferenceSpeed::Initial`] needs the run's
    /// initial speed, which the caller resolves into `reference`
    /// ([`crate::scenario::Scenario::build`] does).
    pub fn new(params: BrakeYawParams, reference: NeutralSteer) -> Result<Self, ParamError> {
        params.validate()?;
        let reference = match params.reference_speed {
            ReferenceSpeed::Fixed(u) => reference.with_speed(Some(u))?,
            _ => reference,
        };
        let lim = params.current_limit;
        Ok(Self {
            params,
            reference,
            pi: Pi::new(params.kp, params.ki, -lim, lim),
            dir: 0.0,
            limited: false,
            slots: None,
        })
    }

    /// The PI state.
    pub fn pi(&self) -> &Pi {
        &self.pi
    }

    /// The reference it tracks.
    pub fn reference(&self) -> &NeutralSteer {
        &self.reference
    }
}

impl Controller for BrakeYaw {
    fn period(&self) -> f64 {
        self.params.period
    }

    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        let mut slip = Vec::with_capacity(4);
        let mut current = Vec::with_capacity(4);
        for c in CORNERS {
            slip.push(meas.id(&format!("slip_{c}"))?);
            current.push(cmd.claim(&format!("brake_current_{c}"))?);
        }
        self.slots = Some(Slots {
            r: meas.id("yaw_rate")?,
            u: meas.id("u")?,
            delta: meas.id("driver_delta")?,
            slip,
            current,
        });
        Ok(())
    }

    fn update(&mut self, _t: f64, meas: &Measurements, cmd: &mut Commands) {
        let Some(s) = &self.slots else { return };
        let r_des = self.reference.yaw_rate(meas.get(s.u), meas.get(s.delta));
        let dir = if r_des > self.params.deadband {
            1.0
        } else if r_des < -self.params.deadband {
            -1.0
        } else {
            0.0
        };
        if dir != self.dir {
            self.pi.reset();
            self.dir = dir;
            self.limited = false;
        }
        for &c in &s.current {
            cmd.set(c, 0.0);
        }
        if dir == 0.0 {
            return;
        }
        let e = dir * (r_des - meas.get(s.r));
        let c = self.pi.update(e, self.params.period, !self.limited);
        let wheel = match (dir > 0.0, c > 0.0) {
            (true, true) => RL,
            (true, false) => FR,
            (false, true) => RR,
            (false, false) => FL,
        };
        let mut current = c.abs();
        let slip = meas.get(s.slip[wheel]).abs();
        self.limited = slip > self.params.slip_limit;
        if self.limited {
            current = match self.params.slip_action {
                SlipAction::Release => 0.0,
                SlipAction::Scale => current * self.params.slip_limit / slip,
            };
        }
        cmd.set(s.current[wheel], current);
    }

    fn name(&self) -> &str {
        "brake yaw PI"
    }

    fn reset(&mut self) {
        self.pi.reset();
        self.dir = 0.0;
        self.limited = false;
    }
}
