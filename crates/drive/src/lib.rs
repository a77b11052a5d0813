//! The vehicle loop of bondsim.
//!
//! The generic closed loop of `bondsim-sim` knows no car; this crate makes a
//! drive out of it: the driver and the road as feeds, the paper's
//! controllers, the bondsim vehicle as a plant, scenario files, and the
//! standard trace columns. The vehicle's dimensions come from its own
//! parameters.
//!
//! | module | concept |
//! |---|---|
//! | [`closed_loop`] | the driver and road feeds, [`closed_loop::simulation`], the standard columns |
//! | [`driver`] | hand-wheel angle profiles with analytic rates and breakpoints (ramp, step, sine, sine with dwell, constant rate, sweep, table) |
//! | [`speed`] | the driver's feet: speed hold (PI on wheel torque), throttle release, friction brake pedal |
//! | [`path`] | paths in the ground plane: points, straight, circle, lane changes |
//! | [`course`] | the ISO 3888 courses: cone layouts from the vehicle width, the body's footprint, the driver's line through the cones, the cones struck |
//! | [`path_follower`] | the closed-loop path-following steering law (single-point preview with curvature feed-forward) |
//! | [`road`] | smooth and random (ISO 8608) roads as road velocities under each wheel |
//! | [`controller`] | skyhook, yaw PI by steering and by braking, the neutral-steer reference |
//! | [`scenario`] | TOML scenario files |
//! | [`geometry`] | the few vehicle dimensions the loop needs |
//! | [`metrics`] | the drive's metrics catalogue (`yaw_ratio`, `final_speed`, ...) |
//! | [`vehicle_plant`] | the bondsim vehicle as a plant; a run from a scenario file |
//! | [`test_plant`] | a small stand-in car for tests, benchmarks and examples |
//!
//! # Signal names
//!
//! The loop and the built-in controllers use these plant signals (a plant
//! offers those it supports), with `<i>` one of [`CORNERS`]:
//!
//! * inputs: `road_velocity_<i>` \[m/s, up\], `handwheel_rate` \[rad/s, left
//!   positive\], `steer_motor_current` \[A\], `brake_current_<i>` \[A\],
//!   `suspension_force_<i>` \[N, pushes body up\], `drive_torque_<i>` \[N m\];
//! * outputs: `u`, `v`, `w` \[m/s\], `roll_rate`, `pitch_rate`, `yaw_rate`
//!   \[rad/s\], `ax`, `ay` \[m/s^2\], `delta` \[rad\], `wheel_speed_<i>` \[rad/s\],
//!   `slip_<i>` \[-\], `slip_angle_<i>` \[rad\], `normal_force_<i>` \[N\],
//!   `body_corner_velocity_<i>` \[m/s\], `suspension_velocity_<i>` \[m/s\],
//!   `suspension_deflection_<i>` \[m\], `x`, `y` \[m\], `psi` \[rad\].
//!
//! # Example
//!
//! ```
//! use bondsim_drive::closed_loop::from_parts;
//! use bondsim_drive::scenario::Scenario;
//! use bondsim_drive::test_plant::TestCar;
//!
//! let scenario = Scenario::parse_str(r#"
//!     [sim]
//!     duration = 2.0
//!     [initial]
//!     speed = 12.5
//!     [driver.steer]
//!     kind = "ramp"
//!     amplitude_deg = 45.0
//!     start = 0.5
//!     duration = 1.0
//!     [road]
//!     kind = "random"
//!     seed = 1
//!     [control]
//!     suspension = "skyhook"
//!     yaw = "steer"
//! "#, "example.toml").unwrap();
//! let car = TestCar::default();
//! let parts = scenario.build(&car.geometry()).unwrap();
//! let x0 = car.initial_state(parts.initial_speed);
//! let mut sim = from_parts(car, x0, parts).unwrap();
//! let trace = sim.run(|_progress| {}).unwrap();
//! assert_eq!(trace.columns()[0], "t");
//! let mut csv = Vec::new();
//! trace.write_csv(&mut csv).unwrap();
//! ```
//!
//! # Determinism
//!
//! Every random input is seeded: the road by `\[road\] seed`, sensor noise by
//! `\[sim\] seed` and the sensor's signal name. The same scenario gives a
//! bit-identical trace on every run.

#![warn(missing_docs)]

pub mod closed_loop;
pub mod controller;
pub mod course;
pub mod driver;
pub mod geometry;
pub mod metrics;
pub mod path;
pub mod path_follower;
pub mod road;
pub mod scenario;
pub mod speed;
pub mod test_plant;
pub mod validity;
pub mod vehicle_plant;

/// The four corners in the order used throughout the crate: front left,
/// front right, rear left, rear right.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
