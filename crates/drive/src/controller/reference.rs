//! The neutral-steer reference yaw rate.

/// The yaw rate a neutral-steer car would have: `r_des = U delta / L`.
///
/// `U` is the forward speed \[m/s\], `delta` the driver's road-wheel steer
/// command \[rad\] (hand-wheel angle times the steering gear ratio) and `L`
/// the wheelbase \[m\].
///
/// ```
/// use bondsim_drive::controller::NeutralSteer;
/// let r = NeutralSteer::new(2.85).unwrap();
/// assert!((r.yaw_rate(12.5, 0.043) - 12.5 * 0.043 / 2.85).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeutralSteer {
    wheelbase: f64,
}

impl NeutralSteer {
    /// A reference for wheelbase `wheelbase` \[m\] (> 0; Table 1: 2.85 m).
    pub fn new(wheelbase: f64) -> Result<Self, bondsim_sim::error::ParamError> {
        bondsim_sim::error::positive("wheelbase", wheelbase)?;
        Ok(Self { wheelbase })
    }

    /// The wheelbase \[m\].
    pub fn wheelbase(&self) -> f64 {
        self.wheelbase
    }

    /// Reference yaw rate \[rad/s\] at speed `u` \[m/s\] and road-wheel command
    /// `delta` \[rad\].
    pub fn yaw_rate(&self, u: f64, delta: f64) -> f64 {
        u * delta / self.wheelbase
    }
}
