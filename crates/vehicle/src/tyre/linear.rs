//! The paper's linear tyre law, limited to the friction circle.

use super::slip::{bounded_slips, normal_force};
use super::{SlipGains, TyreForces, TyreInput, TyreModel};
use crate::params::VehicleParams;

/// The paper's tyre law (eqs. 2-5), the default model:
///
/// ```text
/// F_L = Sl s N,    F_C = -C_alpha alpha N / N0
/// ```
///
/// with s = v_s / d and alpha = v_t / d ([`super::regularised_speed`]). If
/// the resultant exceeds mu N both components are scaled down by the same
/// factor onto the friction circle; below that limit the law is exactly the
/// paper's. With the defaults (Sl = 8.33, mu = 1) the longitudinal force
/// alone reaches mu N at slip 1/8.33 = 0.12, the paper's slip limit, so the
/// cap binds there. [`LinearTyre::uncapped`] (`tyre.model =
/// "linear_uncapped"`) is the paper's law with no cap.
///
/// ```
/// use bondsim_vehicle::params::VehicleParams;
/// use bondsim_vehicle::tyre::{LinearTyre, TyreInput, TyreModel};
/// let p = VehicleParams::default();
/// // Locked wheel at 10 m/s (slip -1) under 4000 N.
/// let input = TyreInput { slip_velocity: -10.0, long_velocity: 10.0, lat_velocity: 0.0,
///                         normal_force: 4000.0, nominal_load: 4000.0 };
/// assert!((LinearTyre::new(&p).forces(&input).long + 4000.0).abs() < 1e-9); // mu N
/// assert!((LinearTyre::uncapped(&p).forces(&input).long + 8.33 * 4000.0).abs() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearTyre {
    /// Longitudinal slope Sl, N per N per unit slip (`tyre.slip_slope`).
    pub slip_slope: f64,
    /// Cornering stiffness of this tyre at its nominal load, C_alpha, N/rad
    /// (half of `tyre.cornering_stiffness_per_axle`).
    pub cornering_stiffness: f64,
    /// Road friction mu (`tyre.road_friction`).
    pub road_friction: f64,
    /// Regularisation speed v_eps, m/s (`tyre.regularisation_speed`).
    pub regularisation_speed: f64,
    /// Whether the resultant is limited to mu N (true for `"linear"`, false
    /// for `"linear_uncapped"`).
    pub friction_cap: bool,
}

impl LinearTyre {
    /// The linear tyre of a (validated) parameter set.
    pub fn new(params: &VehicleParams) -> Self {
        LinearTyre {
            slip_slope: params.tyre.slip_slope,
            cornering_stiffness: params.cornering_stiffness_per_wheel(),
            road_friction: params.tyre.road_friction,
            regularisation_speed: params.tyre.regularisation_speed,
            friction_cap: true,
        }
    }

    /// The paper's law with no friction limit (`tyre.model =
    /// "linear_uncapped"`).
    pub fn uncapped(params: &VehicleParams) -> Self {
        LinearTyre {
            friction_cap: false,
            ..Self::new(params)
        }
    }

    /// The slip gains at nominal load `nominal_load` (N, floored at
    /// [`super::MIN_NOMINAL_LOAD`]): `long` = Sl, `lat` = -C_alpha / N0, the
    /// forces per unit normal load per unit slip ratio and slip angle.
    #[inline]
    pub fn gains(&self, nominal_load: f64) -> SlipGains {
        SlipGains::from_stiffness(self.slip_slope, self.cornering_stiffness, nominal_load)
    }

    /// The force with the slip gains given ([`LinearTyre::gains`] of this
    /// tyre's nominal load); `input.nominal_load` is not read. Bit for bit
    /// [`TyreModel::forces`] when `gains` is `self.gains(input.nominal_load)`.
    #[inline]
    pub fn forces_with(&self, input: &TyreInput, gains: SlipGains) -> TyreForces {
        let n = normal_force(input);
        if n == 0.0 {
            return TyreForces::ZERO;
        }
        let (s, alpha) = bounded_slips(input, self.regularisation_speed);
        // Forces per unit normal load.
        let mut long = gains.long * s;
        let mut lat = gains.lat * alpha;
        // Compare squares first: the square root is only needed on the
        // friction circle (the forces per unit load are bounded by the slip
        // bound, so the squares cannot overflow).
        let squared = long * long + lat * lat;
        if self.friction_cap && squared > self.road_friction * self.road_friction {
            let scale = self.road_friction / squared.sqrt();
            long *= scale;
            lat *= scale;
        }
        TyreForces {
            long: long * n,
            lat: lat * n,
        }
    }
}

impl TyreModel for LinearTyre {
    #[inline]
    fn forces(&self, input: &TyreInput) -> TyreForces {
        self.forces_with(input, self.gains(input.nominal_load))
    }

    fn name(&self) -> &'static str {
        if self.friction_cap {
            "linear"
        } else {
            "linear_uncapped"
        }
    }
}
