//! PI yaw-rate control through the additive-steering motor.

use serde::Deserialize;

use bondsim_sim::controller::{CmdId, Commands, Controller, MeasId, Measurements, Pi};

use super::{NeutralSteer, ReferenceSpeed, default_period};
use bondsim_sim::error::{ParamError, SetupError, non_negative, positive};

/// Settings of [`SteerYaw`] (scenario table `\[control.steer\]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SteerYawParams {
    /// Proportional gain \[A per rad/s of yaw-rate error\]. Default 100.
    /// Too large: the loop rings or goes unstable through the steering
    /// motor dynamics; too small: slow correction.
    pub kp: f64,
    /// Integral gain \[A per rad of integrated yaw-rate error\]. Default
    /// 1000. Removes the steady-state (understeer) error; too large
    /// overshoots.
    pub ki: f64,
    /// Largest current magnitude \[A\]. Default 20. Too small: the controller
    /// cannot add enough steer; too large: the motor may overheat.
    pub current_limit: f64,
    /// Update period \[s\]. Default 1e-3.
    pub period: f64,
    /// Speed of the neutral-steer reference `r_des = U delta / L`:
    /// `"measured"` (default: the measured `u` at each tick), `"initial"`
    /// (the scenario's initial speed, held) or a speed \[m/s, >= 0\], held.
    /// A held speed above the actual one asks for more yaw than a
    /// neutral-steer car would have as the car slows; see
    /// [`ReferenceSpeed`].
    pub reference_speed: ReferenceSpeed,
}

impl Default for SteerYawParams {
    fn default() -> Self {
        Self {
            kp: 100.0,
            ki: 1000.0,
            current_limit: 20.0,
            period: default_period(),
            reference_speed: ReferenceSpeed::Measured,
        }
    }
}

impl SteerYawParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("kp", self.kp)?;
        non_negative("ki", self.ki)?;
        positive("current_limit", self.current_limit)?;
        positive("period", self.period)?;
        self.reference_speed.validate()?;
        Ok(())
    }
}

/// PI control of the yaw rate to the neutral-steer reference through the
/// steering motor current: `e = r_des - r`, `steer_motor_current =
/// PI(e)` limited to `+-current_limit`. A positive current adds left
/// (positive) road-wheel steer, i.e. more yaw rate in a left turn; the law
/// is odd in `e`, so a right turn is mirrored.
///
/// Reads `yaw_rate` \[rad/s\], `u` \[m/s\], `driver_delta` \[rad\]; writes
/// `steer_motor_current` \[A\]. The reference's speed is that of the
/// [`NeutralSteer`] it is given (measured, or held; the scenario sets it
/// from `reference_speed`).
///
/// ```
/// use bondsim_drive::controller::*;
/// use bondsim_sim::controller::*;
/// let mut meas = Measurements::new(vec!["yaw_rate".into(), "u".into(), "driver_delta".into()]);
/// let mut cmd = Commands::new(vec!["steer_motor_current".into()]);
/// let mut c = SteerYaw::new(SteerYawParams::default(), NeutralSteer::new(2.85).unwrap()).unwrap();
/// c.bind(&meas, &mut cmd).unwrap();
/// meas.set(meas.id("u").unwrap(), 12.5);
/// meas.set(meas.id("driver_delta").unwrap(), 0.04);
/// meas.set(meas.id("yaw_rate").unwrap(), 0.14); // below r_des = 0.175
/// c.update(0.0, &meas, &mut cmd);
/// assert!(cmd.values()[0] > 0.0); // steer further left
/// ```
#[derive(Debug, Clone)]
pub struct SteerYaw {
    params: SteerYawParams,
    reference: NeutralSteer,
    pi: Pi,
    slots: Option<(MeasId, MeasId, MeasId, CmdId)>,
}

impl SteerYaw {
    /// A steering yaw controller tracking `reference`.
    ///
    /// The reference's speed is used as given, except that a
    /// `params.reference_speed` of [`ReferenceSpeed::Fixed`] holds the
    /// reference at that speed. [`ReferenceSpeed::Initial`] needs the run's
    /// initial speed, which the caller resolves into `reference`
    /// ([`crate::scenario::Scenario::build`] does).
    pub fn new(params: SteerYawParams, reference: NeutralSteer) -> Result<Self, ParamError> {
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

impl Controller for SteerYaw {
    fn period(&self) -> f64 {
        self.params.period
    }

    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        self.slots = Some((
            meas.id("yaw_rate")?,
            meas.id("u")?,
            meas.id("driver_delta")?,
            cmd.claim("steer_motor_current")?,
        ));
        Ok(())
    }

    fn update(&mut self, _t: f64, meas: &Measurements, cmd: &mut Commands) {
        let Some((r, u, delta, out)) = self.slots else {
            return;
        };
        let r_des = self.reference.yaw_rate(meas.get(u), meas.get(delta));
        let e = r_des - meas.get(r);
        let i = self.pi.update(e, self.params.period, true);
        cmd.set(out, i);
    }

    fn name(&self) -> &str {
        "steer yaw PI"
    }

    fn reset(&mut self) {
        self.pi.reset();
    }
}
