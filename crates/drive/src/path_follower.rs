//! A closed-loop path-following driver: the steering robot of a test
//! track, steering the hand wheel so the car follows a [`Path`].
//!
//! The law is a single-point *preview* driver (the kind MacAdam's and
//! Sharp's driver models build on) with curvature feed-forward. Where the
//! earlier Stanley law fed the heading error back as an angle, which made
//! the loop of driver and car ring at about 1.2 Hz above 3 m/s^2 lateral
//! acceleration, the preview driver predicts where the car will be a
//! preview distance ahead *on its present arc* (its course angle and its
//! path curvature `r / u`), and steers to bring that point back onto the
//! path. The prediction contains the yaw rate, so the law damps the yaw
//! motion, and the preview distance grows with speed, so the loop's
//! damping does not fall with speed. Linearised on a straight, with the car
//! following its commanded curvature, the lateral error `e` along the
//! distance travelled obeys
//!
//! ```text
//! e'' + (2 k / (1 + k)) e' / D + (2 k / (1 + k)) e / D^2 = 0
//! ```
//!
//! (`k` the lateral gain, `D` the preview distance): the natural distance
//! `D sqrt((1 + k) / 2k)`, the damping ratio `sqrt(k / (2 (1 + k)))`, 0.5 at
//! `k = 1`, 0.58 at `k = 2`, both independent of speed.

use std::sync::Arc;

use serde::Deserialize;

use bondsim_sim::error::{ParamError, SetupError};
use bondsim_sim::plant::{SignalKind, index_of};

use crate::path::Path;
use bondsim_sim::error::{finite, non_negative, positive};

/// Settings of [`PathFollower`] (scenario table `[driver.path]`).
///
/// The law, each tick:
///
/// ```text
/// D      = D_min + u T_p                                  preview distance
/// P      = cg + arc(D, course psi + w_beta beta, curvature r / u_s)
/// P0     = path(s) + arc(D, tangent at s, kappa_path(s))     the same for a car on the path
/// e_p    = dist(P) - w_c dist(P0)     (signed distances from the path, left positive)
/// kappa  = kappa_path(s + u T_ff) - k 2 e_p / D^2          commanded curvature
/// delta  = (l + K u^2) kappa - k_i integral(e) dt          (integral clamped to +-i_max)
/// theta_cmd = delta / g,  handwheel_rate = clamp((theta_cmd - theta_sw) / tau, +-rate_max)
/// ```
///
/// with `u_s = max(u, u_soft)`, `e` the distance of the cg from the path,
/// `s` the arc length of its projection, `g` the steering ratio and
/// `theta_sw` the driver's own steering-wheel angle (profile plus the
/// integral of its commanded rate). `arc(D, c, k)` is the point a distance
/// `D` along the circle of curvature `k` leaving in direction `c`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PathFollowerParams {
    /// Preview time `T_p` \[s\] (>= 0): the preview distance grows by
    /// `u T_p`. Default 0.5. Too small: the loop loses its phase lead over
    /// the car's yaw and tyre lags and rings; too large: cuts corners and
    /// corrects sluggishly.
    pub preview_time: f64,
    /// Preview distance at standstill `D_min` \[m\] (> 0). Default 2.
    /// Keeps the law finite at low speed.
    pub preview_distance: f64,
    /// Lateral gain `k` \[-\] (> 0) on the preview point's error. Default
    /// 2 (damping ratio 0.58 by the linear analysis above). Too large:
    /// the yaw-rate feedback it contains fights the car's yaw lag and the
    /// steering chatters; too small: weakly damped, wanders.
    pub lateral_gain: f64,
    /// Softening speed `u_soft` \[m/s\] (> 0) in the car's curvature `r /
    /// u` at low speed. Default 1.
    pub soft_speed: f64,
    /// Integral gain `k_i` \[rad per m s\] (>= 0) on the cg's distance from
    /// the path. Default 0.05. Removes the steady offset left by an
    /// imperfect feed-forward (tyres beyond their linear range); too large
    /// overshoots.
    pub integral_gain: f64,
    /// Bound on the integral term \[rad of road-wheel angle\] (>= 0).
    /// Default 0.05.
    pub integral_limit: f64,
    /// Understeer gradient `K` of the feed-forward \[rad per m/s^2\];
    /// default 0 (kinematic); the procedures set the linear bicycle model's
    /// `m / l (b / C_f - a / C_r)` from the vehicle parameters.
    pub understeer_gradient: f64,
    /// Feed-forward preview time `T_ff` \[s\] (>= 0): the path curvature is
    /// read `u T_ff` ahead. Default 0.15 (the steering robot's and the
    /// car's yaw lag). Too small: late into a curve (the feedback takes
    /// it up); too large: turns in early.
    pub feedforward_time: f64,
    /// Steering-robot time constant `tau` \[s\] (> 0). Default 0.05.
    /// Too large: a lag the loop must overcome; too small: the command's
    /// tick-to-tick steps reach the rack.
    pub servo_time_constant: f64,
    /// Steering-robot rate limit \[rad/s\] (> 0). Default 1000 deg/s, what
    /// a test-track steering robot reaches.
    pub max_rate: f64,
    /// Largest steering-wheel angle \[rad\] (> 0). Default 720 deg.
    pub max_angle: f64,
    /// Weight `w_beta` \[-\] (0..1) of the body sideslip in the course
    /// the prediction leaves along, `psi + w_beta beta`. Default 0.5. 1 is
    /// the velocity's true direction, exact on a steady curve, but feeds
    /// the fast sideslip response back into the steering (on a rough road
    /// the error grows by a fifth); 0 is the heading, which leaves a
    /// steady offset on curves for the integral to remove.
    pub sideslip_weight: f64,
    /// Weight `w_c` \[-\] (0..1) of the curvature-change compensation.
    /// Default 0.7. A circle leaving the path's point tangentially, on the
    /// path's curvature there, parts from the path where the curvature
    /// changes; with `w_c = 1` that offset is subtracted from `e_p` (the
    /// preview then corrects only real errors, and turns in no earlier
    /// than the feed-forward says: late into a step of curvature), with 0
    /// it is left in (the preview anticipates curvature changes on top of
    /// the feed-forward: cuts into lane changes).
    pub curvature_compensation: f64,
}

impl Default for PathFollowerParams {
    fn default() -> Self {
        Self {
            preview_time: 0.5,
            preview_distance: 2.0,
            lateral_gain: 2.0,
            soft_speed: 1.0,
            integral_gain: 0.05,
            integral_limit: 0.05,
            understeer_gradient: 0.0,
            feedforward_time: 0.15,
            servo_time_constant: 0.05,
            max_rate: 1000f64.to_radians(),
            max_angle: 720f64.to_radians(),
            sideslip_weight: 0.5,
            curvature_compensation: 0.7,
        }
    }
}

impl PathFollowerParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("preview_time", self.preview_time)?;
        positive("preview_distance", self.preview_distance)?;
        positive("lateral_gain", self.lateral_gain)?;
        positive("soft_speed", self.soft_speed)?;
        non_negative("integral_gain", self.integral_gain)?;
        non_negative("integral_limit", self.integral_limit)?;
        finite("understeer_gradient", self.understeer_gradient)?;
        non_negative("feedforward_time", self.feedforward_time)?;
        positive("servo_time_constant", self.servo_time_constant)?;
        positive("max_rate", self.max_rate)?;
        positive("max_angle", self.max_angle)?;
        unit("sideslip_weight", self.sideslip_weight)?;
        unit("curvature_compensation", self.curvature_compensation)?;
        Ok(())
    }
}

fn unit(key: &str, v: f64) -> Result<(), ParamError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ParamError::new(key, "a number in [0, 1]", v))
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Slots {
    x: usize,
    y: usize,
    psi: usize,
    u: usize,
    r: usize,
    beta: usize,
}

/// The path-following steering law; see [`PathFollowerParams`]. Part of
/// the driver ([`crate::closed_loop::DriverFeed`]): it reads the true
/// plant outputs `x`, `y` \[m\], `psi` \[rad\], `u` \[m/s\], `yaw_rate`
/// \[rad/s\], `sideslip` \[rad\] once per tick and returns the hand-wheel
/// rate to hold until the next tick.
#[derive(Debug, Clone)]
pub struct PathFollower {
    params: PathFollowerParams,
    path: Arc<Path>,
    wheelbase: f64,
    ratio: f64,
    integral: f64,
    last_t: Option<f64>,
    hint: Option<usize>,
    preview_hint: Option<usize>,
    slots: Slots,
}

/// The point a distance `d` \[m\] along the circle of curvature `k`
/// \[1/m\] that leaves (x, y) in direction `c` \[rad\].
pub fn arc_point(x: f64, y: f64, c: f64, k: f64, d: f64) -> (f64, f64) {
    let phi = k * d;
    // Chord length and direction; sin(phi/2)/(k/2) -> d as k -> 0.
    let chord = if phi.abs() < 1e-6 {
        d * (1.0 - phi * phi / 24.0)
    } else {
        2.0 * (0.5 * phi).sin() / k
    };
    let dir = c + 0.5 * phi;
    (x + chord * dir.cos(), y + chord * dir.sin())
}

impl PathFollower {
    /// Follows `path` with a car of wheelbase \[m\] and steering ratio
    /// (road-wheel per hand-wheel angle) `ratio` \[-\]. `front_axle` (the
    /// cg-to-front-axle distance \[m\]) is checked but no longer used: the
    /// law tracks the cg.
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
            wheelbase,
            ratio,
            integral: 0.0,
            last_t: None,
            hint: None,
            preview_hint: None,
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
            r: f("yaw_rate")?,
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
        let (x0, y0, psi, u) = (y[sl.x], y[sl.y], y[sl.psi], y[sl.u]);
        let q = self.path.project(x0, y0, self.hint);
        self.hint = Some(q.segment);
        let d = p.preview_distance + u.max(0.0) * p.preview_time;
        let course = psi + p.sideslip_weight * y[sl.beta];
        let k_car = y[sl.r] / u.max(p.soft_speed);
        let (px, py) = arc_point(x0, y0, course, k_car, d);
        let qp = self
            .path
            .project(px, py, self.preview_hint.or(Some(q.segment)));
        self.preview_hint = Some(qp.segment);
        // Beyond the search window of the hint (a long preview on a finely
        // spaced path) the projection may have stopped short: search all.
        let qp = if (qp.s - q.s - d).abs() > 0.5 * d + 1.0 {
            let full = self.path.project(px, py, None);
            self.preview_hint = Some(full.segment);
            full
        } else {
            qp
        };
        // The same prediction for a car exactly on the path (at the cg's
        // projection, along the tangent, on the path's curvature there):
        // its offset is what the path's own curvature change puts between
        // a circle and the path, not an error.
        let e0 = if p.curvature_compensation > 0.0 {
            let (sx, sy, _) = self.path.at(q.s);
            let sh = self.path.tangent(q.s);
            let (ox, oy) = arc_point(sx, sy, sh, self.path.curvature(q.s), d);
            p.curvature_compensation * self.path.project(ox, oy, Some(qp.segment)).lateral
        } else {
            0.0
        };
        let kappa_ff = self.path.curvature(q.s + u.max(0.0) * p.feedforward_time);
        let kappa = kappa_ff - p.lateral_gain * 2.0 * (qp.lateral - e0) / (d * d);
        self.integral = (self.integral + p.integral_gain * q.lateral * dt)
            .clamp(-p.integral_limit, p.integral_limit);
        let delta = (self.wheelbase + p.understeer_gradient * u * u) * kappa - self.integral;
        let theta_cmd = (delta / self.ratio).clamp(-p.max_angle, p.max_angle);
        let rate = ((theta_cmd - theta) / p.servo_time_constant).clamp(-p.max_rate, p.max_rate);
        if rate.is_finite() { rate } else { 0.0 }
    }

    /// Clears the integral and the search hints before a run.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.last_t = None;
        self.hint = None;
        self.preview_hint = None;
    }
}
