//! A closed-loop path-following driver: the steering robot of a test
//! track, steering the hand wheel so the car follows a [`Path`].

use std::sync::Arc;

use serde::Deserialize;

use bondsim_sim::error::{ParamError, SetupError};
use bondsim_sim::plant::{SignalKind, index_of};

use crate::path::{Path, wrap};
use bondsim_sim::error::{finite, non_negative, positive};

/// Settings of [`PathFollower`] (scenario table `[driver.path]`).
///
/// The law (Stanley's, with curvature feed-forward and integral action):
///
/// ```text
/// delta = (l + K u^2) kappa(s + u T_ff)                  feed-forward
///       + k_psi wrap(psi_path - (psi + w_beta beta))     course error
///       - atan(k_e e / (u + u_soft))                     cross-track error
///       - k_i integral(e) dt                             (clamped to +-i_max)
/// theta_cmd = delta / g,   handwheel_rate = clamp((theta_cmd - theta_sw) / tau, +-rate_max)
/// ```
///
/// with `e` the signed distance of the front axle's centre from the path
/// (left positive), `beta` the body sideslip (so the course error is zero
/// on a steady curve), `g` the steering ratio and `theta_sw` the measured
/// steering-wheel angle (the driver's own: profile plus the integral of
/// its commanded rate).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PathFollowerParams {
    /// Cross-track gain `k_e` \[1/s\]. Default 2.5. Too large: weaves at
    /// speed through the steering and tyre lags; too small: drifts wide.
    pub cross_track_gain: f64,
    /// Course-error gain `k_psi` \[-\]. Default 1.0.
    pub heading_gain: f64,
    /// Weight `w_beta` of the sideslip in the course angle `psi + w_beta
    /// beta` \[-\], 0..1. Default 0 (Stanley's heading error; the
    /// integral removes the steady offset sideslip leaves on a curve). 1
    /// uses the velocity's direction, exact on a steady curve but it feeds
    /// the fast sideslip response back into the steering.
    pub sideslip_weight: f64,
    /// Softening speed `u_soft` \[m/s\] (> 0) keeping the law finite at
    /// rest. Default 1.
    pub soft_speed: f64,
    /// Integral gain `k_i` \[rad per m s\]. Default 0.1. Removes the steady
    /// offset left by an imperfect feed-forward; too large overshoots.
    pub integral_gain: f64,
    /// Bound on the integral term \[rad of road-wheel angle\]. Default 0.05.
    pub integral_limit: f64,
    /// Understeer gradient `K` of the feed-forward \[rad per m/s^2\];
    /// default 0 (kinematic); the procedures set the linear bicycle model's
    /// `m / l (b / C_f - a / C_r)` from the vehicle parameters.
    pub understeer_gradient: f64,
    /// Feed-forward preview time `T_ff` \[s\]. Default 0.15 (covers the
    /// steering robot's and the tyres' lag).
    pub preview_time: f64,
    /// Steering-robot time constant `tau` \[s\] (> 0). Default 0.08 (a
    /// faster servo lets the loop ring through the steering compliance).
    pub servo_time_constant: f64,
    /// Steering-robot rate limit \[rad/s\] (> 0). Default 1000 deg/s, what
    /// a test-track steering robot reaches.
    pub max_rate: f64,
    /// Largest steering-wheel angle \[rad\] (> 0). Default 720 deg.
    pub max_angle: f64,
}

impl Default for PathFollowerParams {
    fn default() -> Self {
        Self {
            cross_track_gain: 2.5,
            heading_gain: 1.0,
            sideslip_weight: 0.0,
            soft_speed: 1.0,
            integral_gain: 0.1,
            integral_limit: 0.05,
            understeer_gradient: 0.0,
            preview_time: 0.15,
            servo_time_constant: 0.08,
            max_rate: 1000f64.to_radians(),
            max_angle: 720f64.to_radians(),
        }
    }
}

impl PathFollowerParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("cross_track_gain", self.cross_track_gain)?;
        non_negative("heading_gain", self.heading_gain)?;
        non_negative("sideslip_weight", self.sideslip_weight)?;
        positive("soft_speed", self.soft_speed)?;
        non_negative("integral_gain", self.integral_gain)?;
        non_negative("integral_limit", self.integral_limit)?;
        finite("understeer_gradient", self.understeer_gradient)?;
        non_negative("preview_time", self.preview_time)?;
        positive("servo_time_constant", self.servo_time_constant)?;
        positive("max_rate", self.max_rate)?;
        positive("max_angle", self.max_angle)?;
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Slots {
    x: usize,
    y: usize,
    psi: usize,
    u: usize,
    beta: usize,
}

/// The path-following steering law; see [`PathFollowerParams`]. Part of
/// the driver ([`crate::closed_loop::DriverFeed`]): it reads the true
/// plant outputs `x`, `y` \[m\], `psi` \[rad\], `u` \[m/s\], `sideslip`
/// \[rad\] once per tick and returns the hand-wheel rate to hold until
/// the next tick.
#[derive(Debug, Clone)]
pub struct PathFollower {
    params: PathFollowerParams,
    path: Arc<Path>,
    front_axle: f64,
    wheelbase: f64,
    ratio: f64,
    integral: f64,
    last_t: Option<f64>,
    hint: Option<usize>,
    slots: Slots,
}

impl PathFollower {
    /// Follows `path` with a car of cg-to-front-axle distance `front_axle`
    /// \[m\], wheelbase \[m\] and steering ratio (road-wheel per hand-wheel
    /// angle) `ratio` \[-\].
    pub fn new(
        params: PathFollowerParams,
        path: Arc<Path>,
        front_axle: f64,
        wheelbase: f64,
        ratio: f64,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        positive("front_axle", front_axle)?;
        positive("wheelbase", wheelbase)?;
        positive("steering_ratio", ratio)?;
        Ok(Self {
            params,
            path,
            front_axle,
            wheelbase,
            ratio,
            integral: 0.0,
            last_t: None,
            hint: None,
            slots: Slots::default(),
        })
    }

    /// The path.
    pub fn path(&self) -> &Arc<Path> {
        &self.path
    }

    /// The settings.
    pub fn params(&self) -> &PathFollowerParams {
        &self.params
    }

    /// Looks up the outputs it reads.
    pub fn bind(&mut self, outputs: &[String]) -> Result<(), SetupError> {
        let f = |n: &str| index_of(outputs, n, SignalKind::Output, "path follower");
        self.slots = Slots {
            x: f("x")?,
            y: f("y")?,
            psi: f("psi")?,
            u: f("u")?,
            beta: f("sideslip")?,
        };
        Ok(())
    }

    /// The hand-wheel rate \[rad/s\] at tick `t` \[s\] from the true
    /// outputs `y` and the present hand-wheel angle `theta` \[rad\].
    pub fn update(&mut self, t: f64, y: &[f64], theta: f64) -> f64 {
        let sl = self.slots;
        let p = &self.params;
        let dt = self.last_t.map_or(0.0, |t0| (t - t0).max(0.0));
        self.last_t = Some(t);
        let psi = y[sl.psi];
        let u = y[sl.u];
        let fx = y[sl.x] + self.front_axle * psi.cos();
        let fy = y[sl.y] + self.front_axle * psi.sin();
        let q = self.path.project(fx, fy, self.hint);
        self.hint = Some(q.segment);
        let e = q.lateral;
        let kappa = self.path.curvature(q.s + u.max(0.0) * p.preview_time);
        let ff = (self.wheelbase + p.understeer_gradient * u * u) * kappa;
        let course = wrap(q.heading - (psi + self.params.sideslip_weight * y[sl.beta]));
        self.integral =
            (self.integral + p.integral_gain * e * dt).clamp(-p.integral_limit, p.integral_limit);
        let delta = ff + p.heading_gain * course
            - (p.cross_track_gain * e / (u.abs() + p.soft_speed)).atan()
            - self.integral;
        let theta_cmd = (delta / self.ratio).clamp(-p.max_angle, p.max_angle);
        let rate = ((theta_cmd - theta) / p.servo_time_constant).clamp(-p.max_rate, p.max_rate);
        if rate.is_finite() { rate } else { 0.0 }
    }

    /// Clears the integral and the search hint before a run.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.last_t = None;
        self.hint = None;
    }
}
