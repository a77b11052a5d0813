//! Slip quantities with the low-speed regularisation.

use super::TyreInput;

/// Largest slip magnitude the models evaluate, dimensionless. Slip ratio
/// and tan(slip angle) are scaled down together (keeping their ratio, hence
/// the force direction) when either exceeds it. Every model is saturated
/// far below this slip, so the forces are unchanged; the bound only keeps
/// extreme inputs from overflowing.
pub const MAX_SLIP: f64 = 1e6;

/// Smallest nominal load the models divide by, N. A nominal load is a
/// static tyre load, hundreds or thousands of newtons; the floor only keeps
/// a zero nominal load from dividing by zero.
pub const MIN_NOMINAL_LOAD: f64 = 1.0;

/// The regularised speed d(v_l) that slips divide by, m/s:
///
/// ```text
/// d(v_l) = |v_l|                              if |v_l| >= v_eps
///        = (v_l^2 + v_eps^2) / (2 v_eps)      otherwise
/// ```
///
/// Equal to |v_l| above `v_eps`, continuously differentiable, even in v_l,
/// and never below `v_eps / 2`. `v_eps` (m/s) must be positive; it is
/// `tyre.regularisation_speed`, default 4 m/s. A larger `v_eps` widens the
/// band where the slip laws are viscous; a smaller one makes the laws
/// steeper at standstill.
///
/// ```
/// use bondsim_vehicle::tyre::regularised_speed;
/// assert_eq!(regularised_speed(-3.0, 1.0), 3.0);
/// assert_eq!(regularised_speed(0.0, 1.0), 0.5);
/// assert_eq!(regularised_speed(1.0, 1.0), 1.0);
/// ```
#[inline]
pub fn regularised_speed(v_l: f64, v_eps: f64) -> f64 {
    let speed = v_l.abs();
    if speed >= v_eps {
        speed
    } else {
        let ratio = speed / v_eps;
        0.5 * v_eps * (1.0 + ratio * ratio)
    }
}

/// Longitudinal slip s = v_s / d(v_l), dimensionless: positive when
/// driving (wheel faster than the road), negative when braking; -1 is a
/// locked wheel above `v_eps`. `v_s` and `v_l` in m/s, `v_eps` > 0 in m/s.
/// Not bounded: see [`MAX_SLIP`] for what the models do with huge slips.
#[inline]
pub fn slip_ratio(v_s: f64, v_l: f64, v_eps: f64) -> f64 {
    v_s / regularised_speed(v_l, v_eps)
}

/// Slip angle in the paper's small-angle form, alpha = v_t / d(v_l),
/// dimensionless (rad for the linear model; tan(alpha) for Pacejka and
/// Dugoff). Positive when the contact point moves to the left of the wheel
/// heading, so the cornering force is negative (to the right). `v_t` and
/// `v_l` in m/s, `v_eps` > 0 in m/s.
#[inline]
pub fn slip_angle(v_t: f64, v_l: f64, v_eps: f64) -> f64 {
    v_t / regularised_speed(v_l, v_eps)
}

/// Slip ratio and slip angle of `input`, scaled down together so that
/// neither exceeds [`MAX_SLIP`].
#[inline]
pub(crate) fn bounded_slips(input: &TyreInput, v_eps: f64) -> (f64, f64) {
    let d = regularised_speed(input.long_velocity, v_eps);
    let largest = input.slip_velocity.abs().max(input.lat_velocity.abs());
    if largest > MAX_SLIP * d {
        let scale = MAX_SLIP / largest;
        (input.slip_velocity * scale, input.lat_velocity * scale)
    } else {
        (input.slip_velocity / d, input.lat_velocity / d)
    }
}

/// The normal force to use, N: negative values clamped at 0.
#[inline]
pub(crate) fn normal_force(input: &TyreInput) -> f64 {
    input.normal_force.max(0.0)
}

/// The nominal load to divide by, N: `nominal_load` (N), at least
/// [`MIN_NOMINAL_LOAD`].
#[inline]
pub(crate) fn floored_nominal_load(nominal_load: f64) -> f64 {
    nominal_load.max(MIN_NOMINAL_LOAD)
}
