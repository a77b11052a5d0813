//! The controllers of the paper's demonstration, on the generic
//! [`Controller`](bondsim_sim::controller::Controller) trait.
//!
//! [`Skyhook`] suspension, [`SteerYaw`] (PI yaw-rate control through the
//! additive-steering motor current), [`BrakeYaw`] (PI yaw-rate control
//! through differential braking with a wheel-slip limiter). The yaw
//! controllers track the neutral-steer yaw rate of [`NeutralSteer`], at the
//! measured speed or at a held one ([`ReferenceSpeed`]). See
//! `examples/custom_controller.rs` for a controller written outside the
//! crate.

mod brake_yaw;
mod reference;
mod skyhook;
mod steer_yaw;

pub use brake_yaw::{BrakeYaw, BrakeYawParams, SlipAction};
pub use reference::{NeutralSteer, ReferenceSpeed};
pub use skyhook::{Skyhook, SkyhookParams};
pub use steer_yaw::{SteerYaw, SteerYawParams};

pub use bondsim_sim::controller::DEFAULT_PERIOD;

fn default_period() -> f64 {
    DEFAULT_PERIOD
}

#[cfg(test)]
mod tests;
