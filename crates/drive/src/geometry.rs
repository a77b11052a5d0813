//! The few vehicle dimensions the simulation layer needs.

use bondsim_sim::error::{ParamError, positive};

/// Vehicle dimensions used by the vehicle loop (wheel positions along the
/// road, the driver's steering gear) and the yaw reference (wheelbase).
/// There is no default: take them from the plant
/// ([`crate::vehicle_plant::VehiclePlant::geometry`],
/// [`crate::test_plant::TestCar::geometry`]), so the loop and the model
/// always agree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleGeometry {
    /// Distance from the centre of gravity to the front axle `a` \[m\].
    pub front_axle: f64,
    /// Distance from the centre of gravity to the rear axle `b` \[m\].
    pub rear_axle: f64,
    /// Track width (front and rear alike) \[m\]: the distance between the
    /// left and right wheels' contact points. The ISO 3888 courses take the
    /// vehicle width from it ([`crate::course::Footprint::from_geometry`]).
    pub track: f64,
    /// Steering gear ratio `g` \[rad road wheel per rad hand wheel\]: the
    /// driver's road-wheel command is `g` times the hand-wheel angle.
    pub steering_ratio: f64,
}

impl VehicleGeometry {
    /// The wheelbase `L = a + b` \[m\].
    pub fn wheelbase(&self) -> f64 {
        self.front_axle + self.rear_axle
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("front_axle", self.front_axle)?;
        positive("rear_axle", self.rear_axle)?;
        positive("track", self.track)?;
        positive("steering_ratio", self.steering_ratio)?;
        Ok(())
    }
}
