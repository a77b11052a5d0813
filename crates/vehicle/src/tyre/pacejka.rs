//! The Magic Formula tyre with combined slip.

use super::slip::{bounded_slips, normal_force};
use super::{SlipGains, TyreForces, TyreInput, TyreModel};
use crate::params::VehicleParams;

/// Upper bound on the Magic Formula's argument; atan is pi/2 to within
/// 1e-15 there, so clamping changes nothing but keeps extreme slips finite.
const MAX_ARGUMENT: f64 = 1e15;

/// The normalised Magic Formula sin(C atan(x - E (x - atan x))) for
/// normalised slip x = B * slip >= 0, dimensionless, in [0, 1] for
/// C in (0, 2] and E <= 1.
///
/// Slope C at x = 0; peak 1 where the inner angle is pi / (2 C); sliding
/// value sin(C pi / 2) as x grows.
#[inline]
pub fn magic_formula(x: f64, shape: f64, curvature: f64) -> f64 {
    let x = x.min(MAX_ARGUMENT);
    // libm's atan and sin (musl's, pure Rust): the same bits on every
    // x86-64, where glibc's pick an FMA or a non-FMA path by CPU.
    let inner = (1.0 - curvature) * x + curvature * libm::atan(x);
    libm::sin(shape * libm::atan(inner))
}

/// The Magic Formula (Pacejka) tyre with combined slip.
///
/// Pure slip, per unit normal load:
///
/// ```text
/// F_L / N =  mu MF(B_x s,         C_x, E_x)
/// F_C / N = -mu MF(B_y tan(alpha), C_y, E_y)
/// ```
///
/// (odd extension for negative slips), with D = mu N and the stiffness
/// factors from the linear model's slopes at zero slip:
/// B_x = Sl / (C_x mu), B_y = C_alpha / (N0 C_y mu). Combined slip uses the
/// normalised slips n_x = B_x s, n_y = B_y tan(alpha) and their magnitude
/// sigma: F_L = mu N MF(sigma, C_x, E_x) n_x / sigma,
/// F_C = -mu N MF(sigma, C_y, E_y) n_y / sigma, so the resultant lies
/// inside the friction ellipse with semi-axes mu N, each component opposes
/// its slip, and the pure-slip curves are recovered exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PacejkaTyre {
    /// Longitudinal slope Sl at zero slip, N per N per unit slip.
    pub slip_slope: f64,
    /// Cornering stiffness of this tyre at its nominal load, C_alpha, N/rad.
    pub cornering_stiffness: f64,
    /// Road friction mu: the peak factor D is mu N.
    pub road_friction: f64,
    /// Regularisation speed v_eps, m/s.
    pub regularisation_speed: f64,
    /// Longitudinal shape factor C_x, in (0, 2].
    pub long_shape: f64,
    /// Longitudinal curvature factor E_x, <= 1.
    pub long_curvature: f64,
    /// Lateral shape factor C_y, in (0, 2].
    pub lat_shape: f64,
    /// Lateral curvature factor E_y, <= 1.
    pub lat_curvature: f64,
}

impl PacejkaTyre {
    /// The Magic Formula tyre of a (validated) parameter set.
    pub fn new(params: &VehicleParams) -> Self {
        let pacejka = &params.tyre.pacejka;
        PacejkaTyre {
            slip_slope: params.tyre.slip_slope,
            cornering_stiffness: params.cornering_stiffness_per_wheel(),
            road_friction: params.tyre.road_friction,
            regularisation_speed: params.tyre.regularisation_speed,
            long_shape: pacejka.long_shape,
            long_curvature: pacejka.long_curvature,
            lat_shape: pacejka.lat_shape,
            lat_curvature: pacejka.lat_curvature,
        }
    }

    /// Longitudinal stiffness factor B_x = Sl / (C_x mu), per unit slip.
    pub fn long_stiffness_factor(&self) -> f64 {
        self.slip_slope / (self.long_shape * self.road_friction)
    }

    /// Lateral stiffness factor B_y = C_alpha / (N0 C_y mu), per unit
    /// tan(alpha), at nominal load `nominal_load` (N).
    pub fn lat_stiffness_factor(&self, nominal_load: f64) -> f64 {
        self.cornering_stiffness
            / (super::slip::floored_nominal_load(nominal_load)
                * self.lat_shape
                * self.road_friction)
    }
}

impl PacejkaTyre {
    /// The slip gains at nominal load `nominal_load` (N): `long` = B_x,
    /// `lat` = B_y ([`PacejkaTyre::long_stiffness_factor`],
    /// [`PacejkaTyre::lat_stiffness_factor`]), which turn the slip ratio and
    /// tan(alpha) into the normalised slips n_x and n_y.
    #[inline]
    pub fn gains(&self, nominal_load: f64) -> SlipGains {
        SlipGains {
            long: self.long_stiffness_factor(),
            lat: self.lat_stiffness_factor(nominal_load),
        }
    }

    /// The force with the slip gains given ([`PacejkaTyre::gains`] of this
    /// tyre's nominal load); `input.nominal_load` is not read. Bit for bit
    /// [`TyreModel::forces`] when `gains` is `self.gains(input.nominal_load)`.
    #[inline]
    pub fn forces_with(&self, input: &TyreInput, gains: SlipGains) -> TyreForces {
        let n = normal_force(input);
        if n == 0.0 {
            return TyreForces::ZERO;
        }
        let (s, tan_alpha) = bounded_slips(input, self.regularisation_speed);
        let n_x = gains.long * s;
        let n_y = gains.lat * tan_alpha;
        let sigma = n_x.hypot(n_y);
        if sigma == 0.0 {
            return TyreForces::ZERO;
        }
        let peak = self.road_friction * n;
        let long = magic_formula(sigma, self.long_shape, self.long_curvature);
        let lat = magic_formula(sigma, self.lat_shape, self.lat_curvature);
        TyreForces {
            long: peak * long * (n_x / sigma),
            lat: -peak * lat * (n_y / sigma),
        }
    }
}

impl TyreModel for PacejkaTyre {
    #[inline]
    fn forces(&self, input: &TyreInput) -> TyreForces {
        self.forces_with(input, self.gains(input.nominal_load))
    }

    fn name(&self) -> &'static str {
        "pacejka"
    }
}
