//! The vehicle's bond-graph fragments. Each function returns a
//! [`BondGraph`](bondsim_engine::BondGraph) with named power ports and
//! signal ports, ready to be instantiated by [`crate::assembly`].
//!
//! | fragment | power ports | signal ports (in) | exposed signals |
//! |---|---|---|---|
//! | [`rigid_body`] | `<c>.x`, `<c>.y` (1-junctions, contact-point velocities along body x, y), `<c>.z` (0-junction, vertical corner velocity; earth-vertical with the consistent attitude coupling) | consistent attitude coupling only: `pitch_angle`, `roll_angle` | `u v w roll_rate pitch_rate yaw_rate`, `<c>.force_x`, `<c>.force_y` |
//! | [`suspension_corner`] | `body` (0-junction, strut force) | `road_velocity`, `actuator_force` | `normal_force`, `compression`, `compression_rate` |
//! | [`wheel`] | `body_x`, `body_y` (1-junctions), `spin` (1-junction), `steer` (steered only) | `drive_torque`, `normal_force`, steered: `cos_delta`, `sin_delta`, `neg_sin_delta` | `spin_speed`, `slip`, `slip_angle`, `force_long`, `force_lat`, `long_velocity`, `spin_torque` (the torques on the spin junction but the inertia's and the brake's) |
//! | [`electric_brake`] | `disc` (the friction MR) | `current`, `wheel_torque` (the wheel's `spin_torque`) | `pad_force` |
//! | [`steering`] | `road_wheels` (1-junction, steer rate) | `handwheel_rate`, `motor_current` | `delta`, `steer_rate`, `motor_angle`, `motor_speed`, `cos_delta`, `sin_delta`, `neg_sin_delta` |
//!
//! `<c>` is a corner tag, `fl`, `fr`, `rl` or `rr`.

mod electric_brake;
pub mod laws;
mod rigid_body;
mod steering;
mod suspension_corner;
mod wheel;

pub use electric_brake::electric_brake;
pub use rigid_body::rigid_body;
pub use steering::steering;
pub use suspension_corner::suspension_corner;
pub use wheel::wheel;

/// Which dissipative and source effects a fragment includes. The
/// conservative variant (all false) keeps the same graph and causality with
/// zero-force laws, so energy conservation can be checked on the very
/// equations the full model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FragmentOptions {
    /// Suspension dampers bs and the steering-motor hold damping.
    pub dampers: bool,
    /// Longitudinal and lateral tyre forces.
    pub tyre_forces: bool,
    /// Gravity on the body and unsprung masses.
    pub gravity: bool,
    /// Brake friction.
    pub brakes: bool,
}

impl Default for FragmentOptions {
    fn default() -> Self {
        FragmentOptions {
            dampers: true,
            tyre_forces: true,
            gravity: true,
            brakes: true,
        }
    }
}

impl FragmentOptions {
    /// Everything that dissipates or supplies energy removed.
    pub fn conservative() -> Self {
        FragmentOptions {
            dampers: false,
            tyre_forces: false,
            gravity: false,
            brakes: false,
        }
    }
}
