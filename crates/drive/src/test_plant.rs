//! A small stand-in vehicle for tests, benchmarks and examples.
//!
//! [`TestCar`] is *not* the paper's model. It is a linear-tyre planar car
//! (forward, lateral and yaw motion) with four independent quarter cars
//! for the vertical dynamics, wheel spin with brakes, and an additive
//! steering angle that follows the steering-motor current through a first
//! order lag. It speaks the same input and output names as the vehicle
//! crate, so the whole closed loop (road, driver, sensors, all built-in
//! controllers) can be exercised without it.

use bondsim_sim::plant::Plant;

use crate::CORNERS;
use crate::geometry::VehicleGeometry;

const GRAVITY: f64 = 9.81;

/// Parameters of [`TestCar`]; the defaults follow Table 1 where it applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestCarParams {
    /// Mass \[kg\]. Default 1513.
    pub mass: f64,
    /// Yaw inertia \[kg m^2\]. Default 2345.53.
    pub yaw_inertia: f64,
    /// Centre of gravity to front axle \[m\]. Default 1.17.
    pub a: f64,
    /// Centre of gravity to rear axle \[m\]. Default 1.68.
    pub b: f64,
    /// Track \[m\]. Default 1.54.
    pub track: f64,
    /// Cornering stiffness per wheel at nominal load \[N/rad\]. Default
    /// 61754 / 2.
    pub cornering_stiffness: f64,
    /// Slope of the longitudinal slip curve \[-\]. Default 8.33.
    pub slip_slope: f64,
    /// Wheel radius \[m\]. Default 0.32.
    pub wheel_radius: f64,
    /// Wheel spin inertia \[kg m^2\]. Default 1.95.
    pub wheel_inertia: f64,
    /// Brake torque per ampere \[N m/A\]. Default 100.
    pub brake_gain: f64,
    /// Wheel speed below which the brake torque fades (tanh) \[rad/s\].
    /// Default 1.
    pub brake_stick_speed: f64,
    /// Steering gear ratio \[-\]. Default 1/18.3.
    pub steering_ratio: f64,
    /// Additive road-wheel steer per ampere of motor current in steady
    /// state \[rad/A\]. Default 0.002.
    pub steer_gain: f64,
    /// Time constant of the additive steer \[s\]. Default 0.05.
    pub steer_lag: f64,
    /// Suspension stiffness \[N/m\]. Default 14900.
    pub ks: f64,
    /// Suspension damping \[N s/m\]. Default 475.
    pub bs: f64,
    /// Tyre stiffness \[N/m\]. Default 150000.
    pub kt: f64,
    /// Unsprung mass \[kg\]. Default 38.42.
    pub unsprung_mass: f64,
    /// Slip regularisation speed \[m/s\]. Default 1.
    pub v_eps: f64,
}

impl Default for TestCarParams {
    fn default() -> Self {
        Self {
            mass: 1513.0,
            yaw_inertia: 2345.53,
            a: 1.17,
            b: 1.68,
            track: 1.54,
            cornering_stiffness: 61754.0 / 2.0,
            slip_slope: 8.33,
            wheel_radius: 0.32,
            wheel_inertia: 1.95,
            brake_gain: 100.0,
            brake_stick_speed: 1.0,
            steering_ratio: 1.0 / 18.3,
            steer_gain: 0.002,
            steer_lag: 0.05,
            ks: 14900.0,
            bs: 475.0,
            kt: 150_000.0,
            unsprung_mass: 38.42,
            v_eps: 1.0,
        }
    }
}

// State layout.
const U: usize = 0;
const V: usize = 1;
const R: usize = 2;
const PSI: usize = 3;
const X: usize = 4;
const Y: usize = 5;
const DELTA_DRV: usize = 6;
const DELTA_ADD: usize = 7;
const OMEGA: usize = 8; // 4 wheel speeds
const CORNER: usize = 12; // 4 x (qs, vs, vu, qt)
const N_STATES: usize = 28;

// Input layout.
const IN_ROAD: usize = 0;
const IN_HANDWHEEL: usize = 4;
const IN_STEER: usize = 5;
const IN_BRAKE: usize = 6;
const IN_SUSP: usize = 10;
const IN_DRIVE: usize = 14;
const N_INPUTS: usize = 18;

/// Per-corner quantities computed by [`TestCar::forces`].
#[derive(Debug, Clone, Copy, Default)]
struct Corner {
    fx: f64,
    fy: f64,
    fl: f64,
    slip: f64,
    alpha: f64,
    normal: f64,
    brake: f64,
}

/// The stand-in car; see the module docs.
///
/// ```
/// use bondsim_sim::plant::Plant;
/// use bondsim_drive::test_plant::TestCar;
/// let mut car = TestCar::default();
/// let x = car.initial_state(12.5);
/// let u = vec![0.0; car.input_names().len()];
/// let mut dx = vec![0.0; x.len()];
/// car.derivatives(0.0, &x, &u, &mut dx);
/// // Straight running at constant speed is an equilibrium.
/// assert!(dx.iter().zip(car.state_names()).all(|(d, n)| n == "x" || d.abs() < 1e-9));
/// ```
#[derive(Debug, Clone)]
pub struct TestCar {
    p: TestCarParams,
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    /// Corner positions (x_i, y_i) and static loads.
    pos: [(f64, f64); 4],
    sprung: [f64; 4],
    n0: [f64; 4],
}

impl Default for TestCar {
    fn default() -> Self {
        Self::new(TestCarParams::default())
    }
}

fn names(prefix: &str) -> impl Iterator<Item = String> + '_ {
    CORNERS.iter().map(move |c| format!("{prefix}_{c}"))
}

impl TestCar {
    /// A test car with the given parameters.
    pub fn new(p: TestCarParams) -> Self {
        let mut states: Vec<String> = ["u", "v", "r", "psi", "x", "y", "delta_driver", "delta_add"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        states.extend(names("omega"));
        for c in CORNERS {
            for s in ["qs", "vs", "vu", "qt"] {
                states.push(format!("{s}_{c}"));
            }
        }
        let mut inputs: Vec<String> = names("road_velocity").collect();
        inputs.push("handwheel_rate".into());
        inputs.push("steer_motor_current".into());
        inputs.extend(names("brake_current"));
        inputs.extend(names("suspension_force"));
        inputs.extend(names("drive_torque"));
        let mut outputs: Vec<String> = ["u", "v", "yaw_rate", "ax", "ay", "delta", "x", "y", "psi"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for prefix in [
            "wheel_speed",
            "slip",
            "slip_angle",
            "normal_force",
            "body_corner_velocity",
            "suspension_velocity",
            "suspension_deflection",
        ] {
            outputs.extend(names(prefix));
        }
        let l = p.a + p.b;
        let w2 = p.track / 2.0;
        let pos = [(p.a, w2), (p.a, -w2), (-p.b, w2), (-p.b, -w2)];
        let front = p.mass * p.b / (2.0 * l);
        let rear = p.mass * p.a / (2.0 * l);
        let sprung = [front, front, rear, rear];
        let n0 = sprung.map(|m| (m + p.unsprung_mass) * GRAVITY);
        Self {
            p,
            states,
            inputs,
            outputs,
            pos,
            sprung,
            n0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &TestCarParams {
        &self.p
    }

    /// The dimensions the vehicle loop needs, from the parameters.
    pub fn geometry(&self) -> VehicleGeometry {
        VehicleGeometry {
            front_axle: self.p.a,
            rear_axle: self.p.b,
            track: self.p.track,
            steering_ratio: self.p.steering_ratio,
        }
    }

    /// Straight running at `speed` \[m/s\], wheels rolling, springs at their
    /// static deflection (all deviation states zero).
    pub fn initial_state(&self, speed: f64) -> Vec<f64> {
        let mut x = vec![0.0; N_STATES];
        x[U] = speed;
        for i in 0..4 {
            x[OMEGA + i] = speed / self.p.wheel_radius;
        }
        x
    }

    fn forces(&self, x: &[f64], u: &[f64], out: &mut [Corner; 4]) {
        let p = &self.p;
        let delta = x[DELTA_DRV] + x[DELTA_ADD];
        let (sd, cd) = delta.sin_cos();
        for i in 0..4 {
            let (xi, yi) = self.pos[i];
            let vx = x[U] - yi * x[R];
            let vy = x[V] + xi * x[R];
            let (s, c) = if i < 2 { (sd, cd) } else { (0.0, 1.0) };
            let vl = c * vx + s * vy;
            let vt = -s * vx + c * vy;
            let d = if vl.abs() >= p.v_eps {
                vl.abs()
            } else {
                (vl * vl + p.v_eps * p.v_eps) / (2.0 * p.v_eps)
            };
            let omega = x[OMEGA + i];
            let slip = (p.wheel_radius * omega - vl) / d;
            let alpha = vt / d;
            let qt = x[CORNER + 4 * i + 3];
            let normal = (self.n0[i] + p.kt * qt).max(0.0);
            let mut fl = p.slip_slope * slip * normal;
            let mut fc = -p.cornering_stiffness * alpha * normal / self.n0[i];
            // Friction circle, mu = 1.
            let f = fl.hypot(fc);
            if f > normal && f > 0.0 {
                fl *= normal / f;
                fc *= normal / f;
            }
            let brake =
                p.brake_gain * u[IN_BRAKE + i].max(0.0) * (omega / p.brake_stick_speed).tanh();
            out[i] = Corner {
                fx: c * fl - s * fc,
                fy: s * fl + c * fc,
                fl,
                slip,
                alpha,
                normal,
                brake,
            };
        }
    }
}

impl Plant for TestCar {
    fn state_names(&self) -> &[String] {
        &self.states
    }

    fn input_names(&self) -> &[String] {
        &self.inputs
    }

    fn output_names(&self) -> &[String] {
        &self.outputs
    }

    fn derivatives(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        if x.len() < N_STATES || u.len() < N_INPUTS || dx.len() < N_STATES {
            dx.fill(f64::NAN);
            return;
        }
        let p = self.p;
        let mut c = [Corner::default(); 4];
        self.forces(x, u, &mut c);
        let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
        for (i, ci) in c.iter().enumerate() {
            let (xi, yi) = self.pos[i];
            fx += ci.fx;
            fy += ci.fy;
            mz += xi * ci.fy - yi * ci.fx;
        }
        dx[U] = fx / p.mass + x[V] * x[R];
        dx[V] = fy / p.mass - x[U] * x[R];
        dx[R] = mz / p.yaw_inertia;
        let (sp, cp) = x[PSI].sin_cos();
        dx[PSI] = x[R];
        dx[X] = x[U] * cp - x[V] * sp;
        dx[Y] = x[U] * sp + x[V] * cp;
        dx[DELTA_DRV] = p.steering_ratio * u[IN_HANDWHEEL];
        dx[DELTA_ADD] = (p.steer_gain * u[IN_STEER] - x[DELTA_ADD]) / p.steer_lag;
        for i in 0..4 {
            dx[OMEGA + i] =
                (u[IN_DRIVE + i] - p.wheel_radius * c[i].fl - c[i].brake) / p.wheel_inertia;
            let k = CORNER + 4 * i;
            let (qs, vs, vu) = (x[k], x[k + 1], x[k + 2]);
            let f_susp = p.ks * qs + p.bs * (vu - vs) + u[IN_SUSP + i];
            dx[k] = vu - vs;
            dx[k + 1] = f_susp / self.sprung[i];
            // Deviations from the static load (N0 carries the corner's
            // weight); an airborne tyre has N = 0.
            dx[k + 2] = (c[i].normal - self.n0[i] - f_susp) / p.unsprung_mass;
            dx[k + 3] = u[IN_ROAD + i] - vu;
        }
    }

    fn outputs(&mut self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        if x.len() < N_STATES || u.len() < N_INPUTS || y.len() < self.outputs.len() {
            y.fill(f64::NAN);
            return;
        }
        let p = self.p;
        let mut c = [Corner::default(); 4];
        self.forces(x, u, &mut c);
        let fx: f64 = c.iter().map(|ci| ci.fx).sum();
        let fy: f64 = c.iter().map(|ci| ci.fy).sum();
        y[0] = x[U];
        y[1] = x[V];
        y[2] = x[R];
        y[3] = fx / p.mass;
        y[4] = fy / p.mass;
        y[5] = x[DELTA_DRV] + x[DELTA_ADD];
        y[6] = x[X];
        y[7] = x[Y];
        y[8] = x[PSI];
        for i in 0..4 {
            let k = CORNER + 4 * i;
            y[9 + i] = x[OMEGA + i];
            y[13 + i] = c[i].slip;
            y[17 + i] = c[i].alpha;
            y[21 + i] = c[i].normal;
            y[25 + i] = x[k + 1];
            y[29 + i] = x[k + 2] - x[k + 1];
            y[33 + i] = x[k];
        }
    }
}
