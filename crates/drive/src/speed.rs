//! The driver's feet: speed hold by a PI law on wheel torque, throttle
//! release at a time or a distance, and a brake pedal.

use serde::Deserialize;

use bondsim_sim::error::{ParamError, SetupError};
use bondsim_sim::plant::{SignalKind, index_of};

use bondsim_sim::error::{finite, non_negative, positive};

const WHEELS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// Settings of [`Longitudinal`] (scenario table `\[driver.speed\]`).
///
/// **Decision (brake pedal):** the pedal is a *friction brake* separate
/// from the paper's electric brakes (which stay free for the brake yaw
/// controller): a total torque demand split front/rear, applied through
/// the wheels' torque inputs `drive_torque_<i>` as `-T_i tanh(omega_i /
/// omega_0)` with `omega_0 = stick_speed`, so it opposes the spin and fades
/// to zero at rest instead of driving the car backwards. That pedal cannot
/// hold a standing car (its torque vanishes at rest): to brake to rest and
/// hold, press the car's own brakes instead, `brake_current`, which drives
/// the electric brakes' motor currents `brake_current_<i>` and so their
/// stiction law (docs/vehicle-model.md, "Brake"; not with the brake yaw
/// controller, which drives the same inputs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LongitudinalParams {
    /// Speed targets: (from time \[s\], forward speed \[m/s\]) in ascending
    /// time; empty = no speed hold (coast). Default empty.
    pub schedule: Vec<(f64, f64)>,
    /// Proportional gain \[N m per m/s of speed error, total over the
    /// driven wheels\]. Default 600 (with 1500 kg and 0.3 m wheels a time
    /// constant of about 0.75 s). Too large: torque chatters with the
    /// tyres' slip dynamics; too small: slow and droops in turns.
    pub kp: f64,
    /// Integral gain \[N m per m of integrated speed error\]. Default 300.
    /// Removes the droop from tyre drag in a turn; too large overshoots.
    pub ki: f64,
    /// Largest total drive torque \[N m\] (and braking torque of the speed
    /// hold, which brakes by negative drive torque). Default 4000.
    pub max_torque: f64,
    /// Share of drive torque on the front axle \[-\], 0 (rear-wheel drive)
    /// .. 1 (front-wheel drive). Default 0.5.
    pub front_share: f64,
    /// Throttle release: the speed hold stops at this time \[s\] (and the
    /// car coasts). Default: never.
    pub release_time: Option<f64>,
    /// Throttle release when the cg has travelled this far along x \[m\]
    /// (an event, e.g. a course's entry line). Default: never.
    pub release_x: Option<f64>,
    /// Brake pedal: total friction-brake torque demand \[N m\] (>= 0).
    /// Default 0.
    pub brake_torque: f64,
    /// Time the brake pedal is pressed \[s\]. Default 0.
    pub brake_from: f64,
    /// Share of brake torque on the front axle \[-\]. Default 0.65.
    pub brake_front_share: f64,
    /// Wheel speed over which the friction torque builds up \[rad/s\] (>
    /// 0). Default 0.5. Smaller is closer to Coulomb friction but stiffer.
    pub stick_speed: f64,
    /// Brake pedal through the car's electric brakes: this motor current
    /// \[A\] (>= 0) on all four brakes from `brake_from` on, written to the
    /// plant inputs `brake_current_<i>`. Default 0 (the inputs are left to
    /// the controllers). With the default brake 3 A is 346 N m per wheel, a
    /// 0.27 g stop; the brakes' stiction holds the car at rest. Too large
    /// locks the wheels (25 A is about 1 g).
    pub brake_current: f64,
    /// Open-loop drive torque per wheel fl, fr, rl, rr \[N m, forward
    /// positive\], added to the speed hold's for the whole run (also after
    /// a throttle release: it is not the throttle). Default 0 each; each
    /// at most `max_torque` in magnitude.
    pub wheel_torque: [f64; 4],
}

impl Default for LongitudinalParams {
    fn default() -> Self {
        Self {
            schedule: Vec::new(),
            kp: 600.0,
            ki: 300.0,
            max_torque: 4000.0,
            front_share: 0.5,
            release_time: None,
            release_x: None,
            brake_torque: 0.0,
            brake_from: 0.0,
            brake_front_share: 0.65,
            stick_speed: 0.5,
            brake_current: 0.0,
            wheel_torque: [0.0; 4],
        }
    }
}

impl LongitudinalParams {
    /// A speed hold at `speed` \[m/s\] from t = 0.
    pub fn hold(speed: f64) -> Self {
        Self {
            schedule: vec![(0.0, speed)],
            ..Self::default()
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let mut last = f64::NEG_INFINITY;
        for &(t, v) in &self.schedule {
            if !(t.is_finite() && t >= last) {
                return Err(ParamError::new("schedule", "times finite and ascending", t));
            }
            non_negative("schedule speed", v)?;
            last = t;
        }
        non_negative("kp", self.kp)?;
        non_negative("ki", self.ki)?;
        positive("max_torque", self.max_torque)?;
        share("front_share", self.front_share)?;
        share("brake_front_share", self.brake_front_share)?;
        if let Some(t) = self.release_time {
            non_negative("release_time", t)?;
        }
        if let Some(x) = self.release_x {
            finite("release_x", x)?;
        }
        non_negative("brake_torque", self.brake_torque)?;
        non_negative("brake_from", self.brake_from)?;
        positive("stick_speed", self.stick_speed)?;
        non_negative("brake_current", self.brake_current)?;
        for (k, &t) in self.wheel_torque.iter().enumerate() {
            if !(t.is_finite() && t.abs() <= self.max_torque) {
                return Err(ParamError::new(
                    [
                        "wheel_torque[0]",
                        "wheel_torque[1]",
                        "wheel_torque[2]",
                        "wheel_torque[3]",
                    ][k],
                    "a torque within +-max_torque, in N m",
                    t,
                ));
            }
        }
        Ok(())
    }
}

fn share(key: &str, v: f64) -> Result<(), ParamError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ParamError::new(key, "a number in [0, 1]", v))
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Slots {
    u: usize,
    x: usize,
    spin: [usize; 4],
    torque: [usize; 4],
    /// `brake_current_<i>`, bound only with a `brake_current`.
    current: [usize; 4],
}

/// Speed hold (PI on the total wheel torque, anti-windup by conditional
/// integration), throttle release and friction brake pedal. Part of the
/// driver ([`crate::closed_loop::DriverFeed`]): reads the true outputs `u`
/// \[m/s\], `x` \[m\], `wheel_speed_<i>` \[rad/s\] once per tick and
/// drives `drive_torque_<i>` \[N m\] until the next. Once released (by
/// time or by distance) the speed hold stays off for the rest of the run.
#[derive(Debug, Clone)]
pub struct Longitudinal {
    params: LongitudinalParams,
    integral: f64,
    released: bool,
    last_t: Option<f64>,
    slots: Slots,
    torque: [f64; 4],
    current: f64,
}

impl Longitudinal {
    /// Checks the settings.
    pub fn new(params: LongitudinalParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            integral: 0.0,
            released: false,
            last_t: None,
            slots: Slots::default(),
            torque: [0.0; 4],
            current: 0.0,
        })
    }

    /// The settings.
    pub fn params(&self) -> &LongitudinalParams {
        &self.params
    }

    fn target(&self, t: f64) -> Option<f64> {
        let k = self.params.schedule.partition_point(|(t0, _)| *t0 <= t);
        (k > 0).then(|| self.params.schedule[k - 1].1)
    }

    /// Looks up the inputs it drives (returned) and the outputs it reads.
    pub fn bind(
        &mut self,
        inputs: &[String],
        outputs: &[String],
    ) -> Result<Vec<usize>, SetupError> {
        let o = |n: String| index_of(outputs, &n, SignalKind::Output, "speed driver");
        let i = |n: String| index_of(inputs, &n, SignalKind::Input, "speed driver");
        let mut spin = [0; 4];
        let mut torque = [0; 4];
        let mut current = [0; 4];
        let mut claimed = Vec::new();
        for k in 0..4 {
            spin[k] = o(format!("wheel_speed_{}", WHEELS[k]))?;
            torque[k] = i(format!("drive_torque_{}", WHEELS[k]))?;
            claimed.push(torque[k]);
        }
        if self.params.brake_current > 0.0 {
            for k in 0..4 {
                current[k] = i(format!("brake_current_{}", WHEELS[k]))?;
                claimed.push(current[k]);
            }
        }
        self.slots = Slots {
            u: o("u".into())?,
            x: o("x".into())?,
            spin,
            torque,
            current,
        };
        Ok(claimed)
    }

    /// Computes the wheel torques to hold from tick `t` \[s\] on, from the
    /// true outputs `y`.
    pub fn update(&mut self, t: f64, y: &[f64]) {
        let sl = self.slots;
        let p = &self.params;
        let dt = self.last_t.map_or(0.0, |t0| (t - t0).max(0.0));
        self.last_t = Some(t);
        if p.release_time.is_some_and(|r| t >= r) || p.release_x.is_some_and(|x| y[sl.x] >= x) {
            self.released = true;
        }
        let mut total = 0.0;
        if !self.released
            && let Some(v_ref) = self.target(t)
        {
            let e = v_ref - y[sl.u];
            let trial = p.kp * e + p.ki * (self.integral + e * dt);
            // Integrate only while unsaturated, or when it unwinds.
            if trial.abs() < p.max_torque || trial.signum() != e.signum() {
                self.integral += e * dt;
            }
            total = (p.kp * e + p.ki * self.integral).clamp(-p.max_torque, p.max_torque);
        }
        let front = 0.5 * total * p.front_share;
        let rear = 0.5 * total * (1.0 - p.front_share);
        self.current = if t >= p.brake_from {
            p.brake_current
        } else {
            0.0
        };
        let braking = t >= p.brake_from && p.brake_torque > 0.0;
        for k in 0..4 {
            let mut torque = if k < 2 { front } else { rear } + p.wheel_torque[k];
            if braking {
                let share = if k < 2 {
                    p.brake_front_share
                } else {
                    1.0 - p.brake_front_share
                };
                torque -= 0.5 * p.brake_torque * share * (y[sl.spin[k]] / p.stick_speed).tanh();
            }
            self.torque[k] = if torque.is_finite() { torque } else { 0.0 };
        }
    }

    /// Writes the held torques into the plant inputs `u`.
    #[inline]
    pub fn write_inputs(&self, u: &mut [f64]) {
        for k in 0..4 {
            u[self.slots.torque[k]] = self.torque[k];
        }
        if self.params.brake_current > 0.0 {
            for k in 0..4 {
                u[self.slots.current[k]] = self.current;
            }
        }
    }

    /// Whether the throttle has been released.
    pub fn released(&self) -> bool {
        self.released
    }

    /// Clears the integral and the release before a run.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.released = false;
        self.last_t = None;
        self.torque = [0.0; 4];
        self.current = 0.0;
    }
}
