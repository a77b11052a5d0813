//! Dugoff's combined-slip tyre.

use super::slip::{bounded_slips, normal_force};
use super::{SlipGains, TyreForces, TyreInput, TyreModel};
use crate::params::VehicleParams;

/// Dugoff's tyre law with combined slip, using the linear model's
/// stiffnesses C_s = Sl N (per unit slip) and C_a = C_alpha N / N0 (per unit
/// tan(alpha)):
///
/// ```text
/// lambda = mu_eff N / (2 sqrt((C_s s)^2 + (C_a tan(alpha))^2))
/// f      = (2 - lambda) lambda   if lambda < 1,   1 otherwise
/// F_L    =  C_s s f,   F_C = -C_a tan(alpha) f
/// mu_eff = mu max(0, 1 - eps sqrt(v_s^2 + v_t^2))
/// ```
///
/// **Decision:** the original's (1 - s) denominators, which refer the slip
/// to the wheel's speed under braking, are dropped because s here is
/// referred to the (regularised) ground speed and is unbounded in both
/// directions. The law then equals the linear model exactly while the
/// linear force is below mu_eff N / 2 and approaches mu_eff N from below at
/// large slip, so |F| < mu N always.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DugoffTyre {
    /// Longitudinal slope Sl, N per N per unit slip.
    pub slip_slope: f64,
    /// Cornering stiffness of this tyre at its nominal load, C_alpha, N/rad.
    pub cornering_stiffness: f64,
    /// Road friction mu.
    pub road_friction: f64,
    /// Regularisation speed v_eps, m/s.
    pub regularisation_speed: f64,
    /// Friction reduction with sliding speed eps, s/m, >= 0.
    pub friction_reduction: f64,
}

impl DugoffTyre {
    /// The Dugoff tyre of a (validated) parameter set.
    pub fn new(params: &VehicleParams) -> Self {
        DugoffTyre {
            slip_slope: params.tyre.slip_slope,
            cornering_stiffness: params.cornering_stiffness_per_wheel(),
            road_friction: params.tyre.road_friction,
            regularisation_speed: params.tyre.regularisation_speed,
            friction_reduction: params.tyre.dugoff.friction_reduction,
        }
    }
}

impl DugoffTyre {
    /// The slip gains at nominal load `nominal_load` (N, floored at
    /// [`super::MIN_NOMINAL_LOAD`]): `long` = Sl, `lat` = -C_alpha / N0, the
    /// linear forces per unit normal load per unit slip ratio and
    /// tan(alpha).
    #[inline]
    pub fn gains(&self, nominal_load: f64) -> SlipGains {
        SlipGains::from_stiffness(self.slip_slope, self.cornering_stiffness, nominal_load)
    }

    /// The force with the slip gains given ([`DugoffTyre::gains`] of this
    /// tyre's nominal load); `input.nominal_load` is not read. Bit for bit
    /// [`TyreModel::forces`] when `gains` is `self.gains(input.nominal_load)`.
    #[inline]
    pub fn forces_with(&self, input: &TyreInput, gains: SlipGains) -> TyreForces {
        let n = normal_force(input);
        if n == 0.0 {
            return TyreForces::ZERO;
        }
        let (s, tan_alpha) = bounded_slips(input, self.regularisation_speed);
        // Linear forces per unit normal load.
        let long = gains.long * s;
        let lat = gains.lat * tan_alpha;
        let linear = long.hypot(lat);
        if linear == 0.0 {
            return TyreForces::ZERO;
        }
        let sliding_speed = input.slip_velocity.hypot(input.lat_velocity);
        let reduction = (1.0 - self.friction_reduction * sliding_speed).max(0.0);
        let lambda = self.road_friction * reduction / (2.0 * linear);
        let f = if lambda < 1.0 {
            (2.0 - lambda) * lambda
        } else {
            1.0
        };
        TyreForces {
            long: long * f * n,
            lat: lat * f * n,
        }
    }
}

impl TyreModel for DugoffTyre {
    #[inline]
    fn forces(&self, input: &TyreInput) -> TyreForces {
        self.forces_with(input, self.gains(input.nominal_load))
    }

    fn name(&self) -> &'static str {
        "dugoff"
    }
}
