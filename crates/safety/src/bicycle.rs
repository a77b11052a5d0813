//! The linear single-track (bicycle) model, the independent reference the
//! procedures' results are checked against.
//!
//! States: lateral velocity `v` \[m/s\] and yaw rate `r` \[rad/s\] at
//! constant forward speed `u`; input: road-wheel angle `delta` \[rad\].
//!
//! ```text
//! m (v' + u r) = F_f + F_r,      I_z r' = a F_f - b F_r
//! F_f = C_f (delta - (v + a r) / u),   F_r = C_r (-(v - b r) / u)
//! a_y = v' + u r
//! ```

use bondsim_vehicle::params::VehicleParams;

/// The bicycle model of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bicycle {
    /// Mass \[kg\].
    pub mass: f64,
    /// Yaw inertia \[kg m^2\].
    pub yaw_inertia: f64,
    /// cg to front axle \[m\].
    pub a: f64,
    /// cg to rear axle \[m\].
    pub b: f64,
    /// Front axle cornering stiffness \[N/rad\].
    pub c_front: f64,
    /// Rear axle cornering stiffness \[N/rad\].
    pub c_rear: f64,
    /// Road-wheel per hand-wheel angle \[-\].
    pub steering_ratio: f64,
}

impl Bicycle {
    /// From the vehicle's parameters (both axles with
    /// `cornering_stiffness_per_axle`).
    pub fn from_params(p: &VehicleParams) -> Self {
        Self {
            mass: p.body.mass,
            yaw_inertia: p.body.yaw_inertia,
            a: p.body.cg_to_front_axle,
            b: p.body.cg_to_rear_axle,
            c_front: p.tyre.cornering_stiffness_per_axle,
            c_rear: p.tyre.cornering_stiffness_per_axle,
            steering_ratio: p.steering.gear_ratio,
        }
    }

    /// Wheelbase \[m\].
    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// Understeer gradient `K = m / l (b / C_f - a / C_r)` \[rad per m/s^2,
    /// road wheels\].
    pub fn understeer_gradient(&self) -> f64 {
        self.mass / self.wheelbase() * (self.b / self.c_front - self.a / self.c_rear)
    }

    /// Steady-state road-wheel angle for lateral acceleration `ay` on a
    /// circle of radius `r` \[m\]: `l / R + K a_y` \[rad\].
    pub fn steady_steer(&self, radius: f64, ay: f64) -> f64 {
        self.wheelbase() / radius + self.understeer_gradient() * ay
    }

    fn rhs(&self, u: f64, delta: f64, v: f64, r: f64) -> (f64, f64, f64) {
        let ff = self.c_front * (delta - (v + self.a * r) / u);
        let fr = self.c_rear * (-(v - self.b * r) / u);
        let vdot = (ff + fr) / self.mass - u * r;
        let rdot = (self.a * ff - self.b * fr) / self.yaw_inertia;
        (vdot, rdot, vdot + u * r)
    }

    /// Integrates the model at speed `u` \[m/s\] with the hand-wheel angle
    /// `theta(t)` \[rad\] (RK4, step `dt` \[s\]) from rest in the lateral
    /// states to `t_end`; returns (t, yaw rate, a_y) samples every step.
    pub fn simulate(
        &self,
        u: f64,
        theta: impl Fn(f64) -> f64,
        dt: f64,
        t_end: f64,
    ) -> Vec<(f64, f64, f64)> {
        let n = (t_end / dt).ceil() as usize;
        let mut out = Vec::with_capacity(n + 1);
        let (mut v, mut r) = (0.0, 0.0);
        let g = self.steering_ratio;
        for k in 0..=n {
            let t = k as f64 * dt;
            let (_, _, ay) = self.rhs(u, g * theta(t), v, r);
            out.push((t, r, ay));
            if k == n {
                break;
            }
            let d0 = g * theta(t);
            let dm = g * theta(t + 0.5 * dt);
            let d1 = g * theta(t + dt);
            let (k1v, k1r, _) = self.rhs(u, d0, v, r);
            let (k2v, k2r, _) = self.rhs(u, dm, v + 0.5 * dt * k1v, r + 0.5 * dt * k1r);
            let (k3v, k3r, _) = self.rhs(u, dm, v + 0.5 * dt * k2v, r + 0.5 * dt * k2r);
            let (k4v, k4r, _) = self.rhs(u, d1, v + dt * k3v, r + dt * k3r);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            r += dt / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        }
        out
    }

    /// Yaw-rate / hand-wheel-angle frequency response at `f` \[Hz\] and
    /// speed `u`: (gain \[1/s\], phase \[deg\]).
    pub fn yaw_response(&self, u: f64, f: f64) -> (f64, f64) {
        // [s + (Cf + Cr)/(m u), u + (a Cf - b Cr)/(m u)] [v]   [Cf/m]
        // [(a Cf - b Cr)/(Iz u), s + (a^2 Cf + b^2 Cr)/(Iz u)] [r] = [a Cf/Iz] delta
        let (m, iz, a, b, cf, cr) = (
            self.mass,
            self.yaw_inertia,
            self.a,
            self.b,
            self.c_front,
            self.c_rear,
        );
        let w = std::f64::consts::TAU * f;
        let s = (0.0, w);
        let a11 = (s.0 + (cf + cr) / (m * u), s.1);
        let a12 = u + (a * cf - b * cr) / (m * u);
        let a21 = (a * cf - b * cr) / (iz * u);
        let a22 = (s.0 + (a * a * cf + b * b * cr) / (iz * u), s.1);
        let (b1, b2) = (cf / m, a * cf / iz);
        // r = (a11 b2 - a21 b1) / (a11 a22 - a12 a21)
        let num = (a11.0 * b2 - a21 * b1, a11.1 * b2);
        let den = (
            a11.0 * a22.0 - a11.1 * a22.1 - a12 * a21,
            a11.0 * a22.1 + a11.1 * a22.0,
        );
        let mag = (num.0.hypot(num.1) / den.0.hypot(den.1)) * self.steering_ratio;
        let phase = (num.1.atan2(num.0) - den.1.atan2(den.0)).to_degrees();
        (mag, phase)
    }
}
