//! One tyre of the vehicle: its model at its own nominal load.

use super::{AnyTyre, SlipGains, TyreForces, TyreInput, TyreModel};

/// One tyre's horizontal force law as the vehicle's derivative evaluates
/// it: the model ([`AnyTyre`], stored by value, no pointer to follow) at a
/// fixed nominal load N0, with the model's [`SlipGains`] (for the default
/// linear tyre the division -C_alpha / N0) computed once here rather than
/// at each of the 4 x 50 000 calls of a 10 s run.
///
/// The same equations, in the same order: [`ContactTyre::forces`] gives
/// bit for bit what [`TyreModel::forces`] of the model gives with
/// `nominal_load` = N0 (property-tested).
///
/// ```
/// use bondsim_vehicle::params::VehicleParams;
/// use bondsim_vehicle::tyre::{AnyTyre, ContactTyre, TyreInput, TyreModel};
/// let model = AnyTyre::from_params(&VehicleParams::default());
/// let tyre = ContactTyre::new(model, 3769.0);
/// let input = TyreInput { slip_velocity: 0.3, long_velocity: 12.5, lat_velocity: -0.4,
///                         normal_force: 3500.0, nominal_load: 3769.0 };
/// assert_eq!(tyre.forces(0.3, 12.5, -0.4, 3500.0), model.forces(&input));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactTyre {
    model: AnyTyre,
    nominal_load: f64,
    gains: SlipGains,
}

impl ContactTyre {
    /// The tyre `model` carrying nominal load `nominal_load` (N0, N, the
    /// static load at which its cornering stiffness is quoted).
    pub fn new(model: AnyTyre, nominal_load: f64) -> Self {
        ContactTyre {
            model,
            nominal_load,
            gains: model.gains(nominal_load),
        }
    }

    /// The tyre model.
    pub fn model(&self) -> &AnyTyre {
        &self.model
    }

    /// The nominal load N0, N.
    pub fn nominal_load(&self) -> f64 {
        self.nominal_load
    }

    /// The model's name (`"linear"`, ...), as [`TyreModel::name`].
    pub fn name(&self) -> &'static str {
        self.model.name()
    }

    /// The force on the vehicle at slip velocity v_s (m/s), contact-point
    /// velocities v_l and v_t (m/s) and normal force N (N): the model's
    /// [`TyreModel::forces`] for a [`TyreInput`] with this tyre's nominal
    /// load.
    #[inline]
    pub fn forces(
        &self,
        slip_velocity: f64,
        long_velocity: f64,
        lat_velocity: f64,
        normal_force: f64,
    ) -> TyreForces {
        let input = TyreInput {
            slip_velocity,
            long_velocity,
            lat_velocity,
            normal_force,
            nominal_load: self.nominal_load,
        };
        self.model.forces_with(&input, self.gains)
    }
}
