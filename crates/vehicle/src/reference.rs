//! The hand-derived reference equations x' = f(x, u) of the vehicle.
//!
//! [`ReferenceModel`] implements `docs/vehicle-model.md`, section "State
//! equations", directly from the document and independently of the
//! bond-graph engine. It is the oracle the bond-graph-assembled vehicle is
//! checked against, state by state and input by input, looked up by name.
//!
//! Corner order is fl, fr, rl, rr; states and inputs are ordered as in
//! [`ReferenceModel::state_names`] and [`ReferenceModel::input_names`].

mod names;

#[cfg(test)]
mod tests;

pub use names::{
    INPUT_NAMES, N_AUX_STATES, N_ENERGY_STATES, N_INPUTS, N_RELAXATION_STATES,
    RELAXATION_STATE_NAMES, STATE_NAMES,
};

use names::*;

use crate::params::{AttitudeCoupling, ParamsError, TyreModelKind, VehicleParams};
use crate::tyre::{AnyTyre, TyreForces, TyreInput, TyreModel, regularised_speed};

/// Which dissipative and external effects the reference model includes.
///
/// The default includes everything (the model of the document). Switching
/// all four off leaves a conservative system whose total stored energy
/// [`ReferenceModel::energy`] is constant under zero inputs, which the
/// energy tests use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ReferenceOptions {
    /// Suspension dampers bs and the steering-motor hold damping b_hold.
    /// `false` sets both to 0.
    pub dampers: bool,
    /// Horizontal tyre forces. `false` sets F_L = F_C = 0 (normal forces
    /// remain).
    pub tyre_forces: bool,
    /// Gravity on the sprung and unsprung masses. `false` drops the m g and
    /// mu g terms (the static state then is not an equilibrium).
    pub gravity: bool,
    /// Brake friction torques. `false` sets them to 0 whatever the
    /// currents.
    pub brakes: bool,
}

impl ReferenceOptions {
    /// Everything on: the full model.
    pub const FULL: ReferenceOptions = ReferenceOptions {
        dampers: true,
        tyre_forces: true,
        gravity: true,
        brakes: true,
    };

    /// Everything off: a conservative system (energy-storing elements,
    /// gyrators and transformers only).
    pub const CONSERVATIVE: ReferenceOptions = ReferenceOptions {
        dampers: false,
        tyre_forces: false,
        gravity: false,
        brakes: false,
    };
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions::FULL
    }
}

/// The vehicle's explicit state equations, hand-derived.
///
/// Build it from validated parameters with [`ReferenceModel::new`] (or
/// [`ReferenceModel::with_options`]), then evaluate
/// [`ReferenceModel::derivatives`] on slices of length
/// [`ReferenceModel::N_STATES`] and [`ReferenceModel::N_INPUTS`].
///
/// ```
/// use bondsim_vehicle::params::VehicleParams;
/// use bondsim_vehicle::reference::ReferenceModel;
///
/// let model = ReferenceModel::new(&VehicleParams::default()).unwrap();
/// let x = model.static_state(20.0);
/// let u = [0.0; ReferenceModel::N_INPUTS];
/// let mut dx = [0.0; ReferenceModel::N_STATES];
/// model.derivatives(&x, &u, &mut dx);
/// let ix = ReferenceModel::state_index("trajectory.x").unwrap();
/// assert!((dx[ix] - 20.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    params: VehicleParams,
    options: ReferenceOptions,
    tyre: AnyTyre,
    /// Sprung mass m.
    mass: f64,
    roll_inertia: f64,
    pitch_inertia: f64,
    yaw_inertia: f64,
    cg_height: f64,
    /// Corner positions x_i, y_i (fl, fr, rl, rr).
    corner_x: [f64; 4],
    corner_y: [f64; 4],
    /// Caster trail per corner: Ca front, 0 rear.
    caster: [f64; 4],
    /// Nominal tyre loads N0_i.
    nominal_load: [f64; 4],
    spring_stiffness: f64,
    /// bs, or 0 without dampers.
    spring_damping: f64,
    unsprung_mass: f64,
    tyre_stiffness: f64,
    wheel_radius: f64,
    spin_inertia: f64,
    /// g of the environment, or 0 without gravity.
    gravity: f64,
    /// Brake friction-torque capacity per amp, 2 mu_pad rd Tb / gb, or 0
    /// without brakes.
    brake_torque_per_amp: f64,
    stick_speed: f64,
    caster_trail: f64,
    steer_torque_constant: f64,
    motor_inertia: f64,
    gear_ratio: f64,
    /// r1 r2.
    motor_ratio: f64,
    hold_stiffness: f64,
    /// b_hold, or 0 without dampers.
    hold_damping: f64,
    /// The relaxation-length tyre's constants, when `tyre.relaxation` is on.
    carcass: Option<Carcass>,
    /// Rolling resistance f_r (0 without tyre forces).
    rolling_resistance: f64,
    /// Whether the struts and gravity act along the earth vertical
    /// (`body.attitude_coupling = "consistent"`).
    consistent: bool,
}

/// The constants of the relaxation-length tyre (`docs/vehicle-model.md`,
/// "Relaxation-length tyre"), as the reference uses them.
#[derive(Clone, Copy, Debug)]
struct Carcass {
    /// sigma_x, sigma_y, m.
    sigma_x: f64,
    sigma_y: f64,
    /// tau_c, s.
    tau: f64,
    /// v_slide, m/s.
    v_slide: f64,
    /// Whether the law has a friction limit (all but linear_uncapped).
    limited: bool,
    /// Sl, C_alpha per wheel (N/rad), mu, v_eps (m/s).
    sl: f64,
    c_alpha: f64,
    mu: f64,
    v_eps: f64,
}

impl ReferenceModel {
    /// Number of states: 23 energy states + 5 auxiliary.
    pub const N_STATES: usize = names::N_STATES;

    /// Number of inputs.
    pub const N_INPUTS: usize = names::N_INPUTS;

    /// The full model (all [`ReferenceOptions`] on) of a parameter set.
    /// Fails if the parameters do not validate.
    pub fn new(params: &VehicleParams) -> Result<Self, ParamsError> {
        Self::with_options(params, ReferenceOptions::FULL)
    }

    /// The model of a parameter set with the given effects switched on or
    /// off. Fails if the parameters do not validate.
    pub fn with_options(
        params: &VehicleParams,
        options: ReferenceOptions,
    ) -> Result<Self, ParamsError> {
        params.validate()?;
        let body = &params.body;
        let a = body.cg_to_front_axle;
        let b = body.cg_to_rear_axle;
        let half = 0.5 * body.track;
        let steering = &params.steering;
        let (n0_front, n0_rear) = (params.nominal_load_front(), params.nominal_load_rear());
        Ok(ReferenceModel {
            params: params.clone(),
            options,
            tyre: AnyTyre::from_params(params),
            mass: body.mass,
            roll_inertia: body.roll_inertia,
            pitch_inertia: body.pitch_inertia,
            yaw_inertia: body.yaw_inertia,
            cg_height: body.cg_height,
            corner_x: [a, a, -b, -b],
            corner_y: [half, -half, half, -half],
            caster: [steering.caster_trail, steering.caster_trail, 0.0, 0.0],
            nominal_load: [n0_front, n0_front, n0_rear, n0_rear],
            spring_stiffness: params.suspension.stiffness,
            spring_damping: if options.dampers {
                params.suspension.damping
            } else {
                0.0
            },
            unsprung_mass: params.wheel.unsprung_mass,
            tyre_stiffness: params.wheel.tyre_stiffness,
            wheel_radius: params.wheel.radius,
            spin_inertia: params.wheel.spin_inertia,
            gravity: if options.gravity {
                params.environment.gravity
            } else {
                0.0
            },
            brake_torque_per_amp: if options.brakes {
                params.brake_torque_per_amp()
            } else {
                0.0
            },
            stick_speed: params.brake.stick_speed,
            caster_trail: steering.caster_trail,
            steer_torque_constant: steering.motor_torque_constant,
            motor_inertia: steering.motor_inertia,
            gear_ratio: steering.gear_ratio,
            motor_ratio: params.steer_motor_ratio(),
            hold_stiffness: steering.hold_stiffness,
            hold_damping: if options.dampers {
                steering.hold_damping
            } else {
                0.0
            },
            carcass: params.tyre.relaxation.then(|| Carcass {
                sigma_x: params.tyre.relaxation_length_long,
                sigma_y: params.tyre.relaxation_length_lat,
                tau: params.tyre.carcass_damping_time,
                v_slide: params.tyre.relaxation_sliding_speed,
                limited: params.tyre.model != TyreModelKind::LinearUncapped,
                sl: params.tyre.slip_slope,
                c_alpha: params.tyre.cornering_stiffness_per_axle / 2.0,
                mu: params.tyre.road_friction,
                v_eps: params.tyre.regularisation_speed,
            }),
            rolling_resistance: if options.tyre_forces {
                params.tyre.rolling_resistance
            } else {
                0.0
            },
            consistent: body.attitude_coupling == AttitudeCoupling::Consistent,
        })
    }

    /// The parameters the model was built from.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The effects the model includes.
    pub fn options(&self) -> ReferenceOptions {
        self.options
    }

    /// The tyre model (selected by `params.tyre.model`).
    pub fn tyre(&self) -> &AnyTyre {
        &self.tyre
    }

    /// Nominal tyre loads N0_i (fl, fr, rl, rr), N.
    pub fn nominal_loads(&self) -> [f64; 4] {
        self.nominal_load
    }

    /// The 31 state names, in the order `derivatives` uses: the 23 energy
    /// states of the document's table (body 6; corners fl, fr, rl, rr with
    /// spring, unsprung mass, tyre spring; steering motor; wheels fl..rr),
    /// then `steering.delta`, `steering.motor_angle`, `trajectory.psi`,
    /// `trajectory.x`, `trajectory.y`, `attitude.roll`, `attitude.pitch`,
    /// `steering.handwheel_angle`.
    pub fn state_names() -> &'static [&'static str] {
        &STATE_NAMES
    }

    /// The number of states of this model: [`Self::N_STATES`], plus
    /// [`N_RELAXATION_STATES`] with the relaxation-length tyre.
    pub fn state_count(&self) -> usize {
        if self.carcass.is_some() {
            Self::N_STATES + N_RELAXATION_STATES
        } else {
            Self::N_STATES
        }
    }

    /// The state names of this model, in the order `derivatives` uses:
    /// [`Self::state_names`], then, with the relaxation-length tyre,
    /// [`RELAXATION_STATE_NAMES`].
    pub fn model_state_names(&self) -> Vec<&'static str> {
        let mut names = STATE_NAMES.to_vec();
        if self.carcass.is_some() {
            names.extend(RELAXATION_STATE_NAMES);
        }
        names
    }

    /// The 18 input names, in the order `derivatives` uses:
    /// `road_velocity_<i>`, `handwheel_rate`, `steer_motor_current`,
    /// `brake_current_<i>`, `suspension_force_<i>`, `drive_torque_<i>`
    /// (i = fl, fr, rl, rr).
    pub fn input_names() -> &'static [&'static str] {
        &INPUT_NAMES
    }

    /// Position of the state called `name`, if there is one.
    pub fn state_index(name: &str) -> Option<usize> {
        STATE_NAMES.iter().position(|&n| n == name)
    }

    /// Position of the input called `name`, if there is one.
    pub fn input_index(name: &str) -> Option<usize> {
        INPUT_NAMES.iter().position(|&n| n == name)
    }

    /// Evaluates x' = f(x, u) into `dx`. Allocation-free.
    ///
    /// # Panics
    ///
    /// If `x` or `dx` is shorter than [`Self::state_count`] or `u` shorter
    /// than [`Self::N_INPUTS`].
    pub fn derivatives(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.state_count();
        let x = &x[..n];
        let u = &u[..Self::N_INPUTS];
        let dx = &mut dx[..n];

        // Kinematics.
        let m = self.mass;
        let vel_u = x[PX] / m;
        let vel_v = x[PY] / m;
        let vel_w = x[PZ] / m;
        let roll_rate = x[HX] / self.roll_inertia;
        let pitch_rate = x[HY] / self.pitch_inertia;
        let yaw_rate = x[HZ] / self.yaw_inertia;
        let h = self.cg_height;
        let motor_speed = x[MOTOR_P] / self.motor_inertia;
        let steer_rate = self.gear_ratio * (u[HANDWHEEL] + self.motor_ratio * motor_speed);
        let (sin_delta, cos_delta) = x[DELTA].sin_cos();
        // Attitude coupling: the earth-vertical velocity of a body point is
        // its body-z velocity - theta u + phi v (consistent), or the body-z
        // velocity itself (paper).
        let (theta, phi) = if self.consistent {
            (x[PITCH], x[ROLL])
        } else {
            (0.0, 0.0)
        };
        let tilt_velocity = -theta * vel_u + phi * vel_v;

        let mut sum_fx = 0.0;
        let mut sum_fy = 0.0;
        let mut sum_fz = 0.0;
        let mut roll_moment = 0.0;
        let mut pitch_moment = 0.0;
        let mut yaw_moment = 0.0;
        let mut front_cornering = 0.0;

        for i in 0..4 {
            let xi = self.corner_x[i];
            let yi = self.corner_y[i];
            let (s, c) = if i < 2 {
                (sin_delta, cos_delta)
            } else {
                (0.0, 1.0)
            };
            // Body velocity at the contact point (height -h).
            let v_x = vel_u - h * pitch_rate - yi * yaw_rate;
            let v_y = vel_v + h * roll_rate + xi * yaw_rate;
            let v_z = vel_w + yi * roll_rate - xi * pitch_rate + tilt_velocity;
            // Along and across the wheel heading.
            let v_l = c * v_x + s * v_y;
            let v_t = -s * v_x + c * v_y - self.caster[i] * steer_rate;
            let base = corner(i);
            let spin = x[WHEEL + i] / self.spin_inertia;
            let v_s = self.wheel_radius * spin - v_l;
            let normal = self.tyre_stiffness * x[base + TYRE].max(0.0);

            // The input of the steady tyre law: the wheel's slip velocities,
            // or, with carcass compliance, the contact patch's slips
            // (docs/vehicle-model.md, "Relaxation-length tyre").
            let law_input = match &self.carcass {
                None => TyreInput {
                    slip_velocity: v_s,
                    long_velocity: v_l,
                    lat_velocity: v_t,
                    normal_force: normal,
                    nominal_load: self.nominal_load[i],
                },
                Some(k) => {
                    let (u_x, u_y) = (x[RELAX + 2 * i], x[RELAX + 2 * i + 1]);
                    let kappa = u_x / k.sigma_x;
                    let alpha = u_y / k.sigma_y;
                    // Relaxation speed: |v_l|, or the sliding speed times
                    // the excess over the friction limit when faster.
                    let mut v_r = v_l.abs();
                    if k.limited {
                        let n0 = self.nominal_load[i].max(1.0);
                        let linear =
                            ((k.sl * kappa).powi(2) + (k.c_alpha / n0 * alpha).powi(2)).sqrt();
                        let excess = linear / k.mu - 1.0;
                        if excess > 0.0 && k.v_slide * excess > v_r {
                            v_r = k.v_slide * excess;
                        }
                    }
                    let rate_x = (v_s - v_r * kappa) / (1.0 + k.tau * v_r / k.sigma_x);
                    let rate_y = (v_t - v_r * alpha) / (1.0 + k.tau * v_r / k.sigma_y);
                    dx[RELAX + 2 * i] = rate_x;
                    dx[RELAX + 2 * i + 1] = rate_y;
                    let patch_kappa = (u_x + k.tau * rate_x) / k.sigma_x;
                    let patch_alpha = (u_y + k.tau * rate_y) / k.sigma_y;
                    let d = regularised_speed(v_l, k.v_eps);
                    TyreInput {
                        slip_velocity: patch_kappa * d,
                        long_velocity: v_l,
                        lat_velocity: patch_alpha * d,
                        normal_force: normal,
                        nominal_load: self.nominal_load[i],
                    }
                }
            };
            let forces = if self.options.tyre_forces {
                self.tyre.forces(&law_input)
            } else {
                TyreForces::ZERO
            };
            let f_x = c * forces.long - s * forces.lat;
            let f_y = s * forces.long + c * forces.lat;

            // Suspension.
            let unsprung_velocity = x[base + UNSPRUNG] / self.unsprung_mass;
            let compression_rate = unsprung_velocity - v_z;
            let f_z = self.spring_stiffness * x[base + SPRING]
                + self.spring_damping * compression_rate
                + u[SUSPENSION + i];

            dx[base + SPRING] = compression_rate;
            dx[base + UNSPRUNG] = normal - f_z - self.unsprung_mass * self.gravity;
            dx[base + TYRE] = u[ROAD + i] - unsprung_velocity;
            // Rolling resistance: a force f_r N against the rolling speed
            // Rw omega, smoothed by tanh below v_rr.
            let rolling = -self.rolling_resistance
                * normal
                * self.wheel_radius
                * (self.wheel_radius * spin / crate::params::ROLLING_RESISTANCE_SPEED).tanh();
            // Brake: stiction by the Karnopp-style law. The other torques on
            // the wheel, T_w, are held up to the capacity T_c; in the stick
            // band the friction adds T_c / omega_stick of damping, within
            // bounds that narrow from +-T_c at rest to the Coulomb torque
            // T_c sign(omega) at |omega| = 2 omega_stick.
            let wheel_torque = u[DRIVE + i] - self.wheel_radius * forces.long + rolling;
            let capacity = self.brake_torque_per_amp * u[BRAKE + i].max(0.0);
            let brake_torque = if capacity > 0.0 {
                let ratio = spin / self.stick_speed;
                let hold = wheel_torque + capacity * ratio;
                let lo = capacity * (ratio - 1.0).clamp(-1.0, 1.0);
                let hi = capacity * (ratio + 1.0).clamp(-1.0, 1.0);
                -hold.max(lo).min(hi)
            } else {
                0.0
            };
            dx[WHEEL + i] = wheel_torque + brake_torque;

            sum_fx += f_x;
            sum_fy += f_y;
            sum_fz += f_z;
            roll_moment += yi * f_z + h * f_y;
            pitch_moment += -h * f_x - xi * f_z;
            yaw_moment += xi * f_y - yi * f_x;
            if i < 2 {
                front_cornering += forces.lat;
            }
        }

        // Body. Consistent coupling: the vertical strut forces and gravity
        // have the components (- theta, phi) along x and y, and the
        // transport term of heave is complete, m (q u - p v).
        let weight = m * self.gravity;
        dx[PX] = sum_fx + m * yaw_rate * vel_v - m * pitch_rate * vel_w + theta * (weight - sum_fz);
        dx[PY] = sum_fy - m * yaw_rate * vel_u - phi * (weight - sum_fz);
        dx[PZ] = sum_fz + m * pitch_rate * vel_u - weight;
        if self.consistent {
            dx[PY] += m * roll_rate * vel_w;
            dx[PZ] -= m * roll_rate * vel_v;
        }
        dx[HX] = roll_moment;
        dx[HY] = pitch_moment;
        dx[HZ] = yaw_moment;

        // Steering.
        let aligning_torque = -self.caster_trail * front_cornering;
        dx[MOTOR_P] = self.steer_torque_constant * u[STEER_CURRENT]
            - self.hold_stiffness * x[MOTOR_ANGLE]
            - self.hold_damping * motor_speed
            + self.motor_ratio * self.gear_ratio * aligning_torque;

        // Auxiliary.
        let (sin_psi, cos_psi) = x[PSI].sin_cos();
        dx[DELTA] = steer_rate;
        dx[MOTOR_ANGLE] = motor_speed;
        dx[PSI] = yaw_rate;
        dx[POS_X] = vel_u * cos_psi - vel_v * sin_psi;
        dx[POS_Y] = vel_u * sin_psi + vel_v * cos_psi;
        dx[ROLL] = roll_rate;
        dx[PITCH] = pitch_rate;
        dx[HANDWHEEL_ANGLE] = u[HANDWHEEL];
    }

    /// Total stored energy H(x), J: kinetic energy of the six body
    /// inertias, the four unsprung masses, the four wheel spins and the
    /// steering motor; 1/2 ks q^2 per suspension spring; 1/2 kt max(q, 0)^2
    /// per tyre; and 1/2 k_hold theta_m^2 in the steering motor's hold loop.
    ///
    /// **Decision:** the hold loop's torque -k_hold theta_m is a spring on
    /// the auxiliary state `steering.motor_angle`; its energy is included
    /// so that the conservative variant ([`ReferenceOptions::CONSERVATIVE`])
    /// conserves H exactly. Gravity's potential is not included (no heights
    /// are states): with gravity on, dH/dt contains -m g w - mu g sum w_u
    /// (paper attitude coupling) or -m g (w - theta u + phi v) - mu g sum
    /// w_u (consistent: gravity along the earth vertical).
    pub fn energy(&self, x: &[f64]) -> f64 {
        let x = &x[..self.state_count()];
        let mut kinetic = (x[PX] * x[PX] + x[PY] * x[PY] + x[PZ] * x[PZ]) / self.mass
            + x[HX] * x[HX] / self.roll_inertia
            + x[HY] * x[HY] / self.pitch_inertia
            + x[HZ] * x[HZ] / self.yaw_inertia
            + x[MOTOR_P] * x[MOTOR_P] / self.motor_inertia;
        let mut potential = self.hold_stiffness * x[MOTOR_ANGLE] * x[MOTOR_ANGLE];
        for i in 0..4 {
            let base = corner(i);
            let p_u = x[base + UNSPRUNG];
            let p_w = x[WHEEL + i];
            kinetic += p_u * p_u / self.unsprung_mass + p_w * p_w / self.spin_inertia;
            let q_s = x[base + SPRING];
            let q_t = x[base + TYRE].max(0.0);
            potential += self.spring_stiffness * q_s * q_s + self.tyre_stiffness * q_t * q_t;
        }
        0.5 * (kinetic + potential)
    }

    /// The equilibrium for straight driving at `speed` (m/s, forward
    /// positive; 0 is rest) with zero inputs: p_x = m speed, wheel spin
    /// momenta Jw speed / Rw (no slip), each suspension spring compressed by
    /// its static corner load (m g b / (2 L) / ks front, m g a / (2 L) / ks
    /// rear), each tyre by its nominal load N0 / kt, everything else 0.
    ///
    /// Uses the parameters' gravity whatever the options: without gravity
    /// it is not an equilibrium.
    pub fn static_state(&self, speed: f64) -> Vec<f64> {
        let p = &self.params;
        let mut x = vec![0.0; self.state_count()];
        x[PX] = self.mass * speed;
        let spring = [
            p.static_spring_compression_front(),
            p.static_spring_compression_front(),
            p.static_spring_compression_rear(),
            p.static_spring_compression_rear(),
        ];
        let tyre = [
            p.static_tyre_compression_front(),
            p.static_tyre_compression_front(),
            p.static_tyre_compression_rear(),
            p.static_tyre_compression_rear(),
        ];
        for i in 0..4 {
            x[corner(i) + SPRING] = spring[i];
            x[corner(i) + TYRE] = tyre[i];
            x[WHEEL + i] = self.spin_inertia * speed / self.wheel_radius;
        }
        x
    }
}
