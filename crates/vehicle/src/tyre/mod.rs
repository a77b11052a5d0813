//! Horizontal tyre force laws.
//!
//! Every model maps the kinematic state of one contact patch
//! ([`TyreInput`]) to the force the road exerts on the vehicle there
//! ([`TyreForces`]), in the wheel frame (longitudinal along the wheel
//! heading, lateral to its left). See `docs/vehicle-model.md`, "Tyre
//! models".
//!
//! All models share these properties (property-tested):
//!
//! * finite forces for every finite input, including v_l = 0, N = 0 and a
//!   locked wheel (slips divide by [`regularised_speed`], never by |v_l|);
//! * zero force when N = 0 (a tyre off the ground);
//! * the force opposes the slip, component by component: F_L has the sign of
//!   v_s and F_C the opposite sign of v_t, so the tyre only dissipates,
//!   F_L v_s - F_C v_t >= 0;
//! * the resultant stays inside the friction circle, |F| <= mu N;
//! * the same slopes at zero slip: dF_L/ds = Sl N and
//!   dF_C/d(tan alpha) = -C_alpha N / N0.
//!
//! [`TyreModel::forces`] is on the hot path of the vehicle's derivative:
//! implementations allocate nothing and dispatch nothing dynamically. Use
//! [`AnyTyre`] for static dispatch over the three models, or
//! [`tyre_model_from_params`] for a boxed trait object. [`ContactTyre`] is
//! one tyre of the vehicle: the model stored by value with the divisions
//! that depend only on its nominal load ([`SlipGains`]) done once, giving
//! the same bits as [`TyreModel::forces`].

mod any;
mod contact;
mod dugoff;
mod linear;
mod pacejka;
mod relaxation;
mod slip;

#[cfg(test)]
mod tests;

pub use any::{AnyTyre, tyre_model_from_params};
pub use contact::ContactTyre;
pub use dugoff::DugoffTyre;
pub use linear::LinearTyre;
pub use pacejka::{PacejkaTyre, magic_formula};
pub use relaxation::Relaxation;
pub use slip::{MAX_SLIP, MIN_NOMINAL_LOAD, regularised_speed, slip_angle, slip_ratio};

/// Kinematic state of one tyre's contact patch, wheel frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreInput {
    /// Longitudinal slip velocity v_s = Rw omega - v_l, m/s: positive when
    /// the tread moves backwards relative to the road (driving), negative
    /// when braking.
    pub slip_velocity: f64,
    /// Velocity v_l of the contact point along the wheel heading, m/s,
    /// forward positive.
    pub long_velocity: f64,
    /// Velocity v_t of the contact point across the wheel heading, m/s, left
    /// positive.
    pub lat_velocity: f64,
    /// Normal force N >= 0 from the vertical tyre spring, N. Negative values
    /// are treated as 0.
    pub normal_force: f64,
    /// Nominal (static) load N0 of this tyre, N, the load at which the
    /// cornering stiffness is quoted. Values below [`MIN_NOMINAL_LOAD`] are
    /// treated as that.
    pub nominal_load: f64,
}

/// The factors a tyre model multiplies the slip ratio s and the slip angle
/// (or tan(alpha)) by, fixed by its parameters and the tyre's nominal load
/// N0, so they can be computed once per tyre instead of at every call. What
/// they are is model-specific: Sl and -C_alpha / N0 (forces per unit normal
/// load) for [`LinearTyre`] and [`DugoffTyre`], the stiffness factors B_x and
/// B_y (per unit slip) for [`PacejkaTyre`]. Made by each model's `gains`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipGains {
    /// Factor on the slip ratio s.
    pub long: f64,
    /// Factor on the slip angle alpha (tan(alpha)).
    pub lat: f64,
}

impl SlipGains {
    /// The gains of a tyre with longitudinal slip slope `slip_slope` (Sl,
    /// 1 per unit slip ratio) and cornering stiffness `cornering_stiffness`
    /// (C_alpha, N/rad) at nominal load `nominal_load` (N, floored at
    /// [`MIN_NOMINAL_LOAD`]): `long` = Sl, `lat` = -C_alpha / N0 (the
    /// linear and the Dugoff tyre share them).
    #[inline]
    pub fn from_stiffness(slip_slope: f64, cornering_stiffness: f64, nominal_load: f64) -> Self {
        Self {
            long: slip_slope,
            lat: -cornering_stiffness / slip::floored_nominal_load(nominal_load),
        }
    }
}

/// Horizontal force of the road on the vehicle at one contact patch, wheel
/// frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TyreForces {
    /// Longitudinal force F_L on the vehicle along the wheel heading, N,
    /// forward positive.
    pub long: f64,
    /// Lateral (cornering) force F_C on the vehicle across the wheel
    /// heading, N, left positive.
    pub lat: f64,
}

impl TyreForces {
    /// No force.
    pub const ZERO: TyreForces = TyreForces {
        long: 0.0,
        lat: 0.0,
    };

    /// Magnitude of the resultant, sqrt(F_L^2 + F_C^2), N.
    pub fn magnitude(&self) -> f64 {
        self.long.hypot(self.lat)
    }

    /// Power the tyre dissipates at the given input, F_L v_s - F_C v_t, W;
    /// never negative for the models of this module.
    pub fn dissipated_power(&self, input: &TyreInput) -> f64 {
        self.long * input.slip_velocity - self.lat * input.lat_velocity
    }
}

/// A horizontal tyre force law.
pub trait TyreModel: Send + Sync + std::fmt::Debug {
    /// The force on the vehicle for one contact patch's kinematic state.
    /// Allocation-free; finite for every finite input.
    fn forces(&self, input: &TyreInput) -> TyreForces;

    /// The model's name as written in parameter files: `"linear"`,
    /// `"pacejka"` or `"dugoff"`.
    fn name(&self) -> &'static str;
}
