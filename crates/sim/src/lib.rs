//! Controller-in-the-loop simulation for bondsim.
//!
//! This crate runs a plant (the vehicle, or anything implementing
//! [`plant::Plant`]) in closed loop with sensors, controllers, a driver and
//! a road, as in the demonstration of Margolis & Shim (2001), section 4. It
//! does not depend on the vehicle crate: every signal is matched by name at
//! set-up.
//!
//! | module | concept |
//! |---|---|
//! | [`plant`] | the [`plant::Plant`] trait a model implements |
//! | [`integrator`] | RK4, Dormand-Prince 5(4), Rosenbrock ROS34PW2 behind [`integrator::Integrator`] |
//! | [`metrics`] | trace metrics by name (`yaw_ratio`, `final_speed`, ...), never NaN: n/a with a reason |
//! | [`sensor`] | per-signal sensor pipelines: lag, delay, sample-and-hold, bias, noise, quantisation |
//! | [`road`] | smooth and random (ISO 8608) roads as road velocities under each wheel |
//! | [`driver`] | hand-wheel angle profiles with analytic rates and breakpoints |
//! | [`controller`] | the [`controller::Controller`] trait, named signal slots, skyhook, yaw PI by steering and by braking |
//! | [`scenario`] | TOML scenario files |
//! | [`runner`] | the closed loop, [`runner::Simulation`] |
//! | [`trace`] | results as named columns, CSV |
//! | [`geometry`] | the few vehicle dimensions the loop needs |
//! | [`test_plant`] | a small stand-in car for tests, benchmarks and examples |
//! | [`error`] | shared error types |
//! | [`vehicle_plant`] | the bondsim vehicle as a plant; a run from a scenario file |
//!
//! # Example
//!
//! ```
//! use bondsim_sim::geometry::VehicleGeometry;
//! use bondsim_sim::runner::Simulation;
//! use bondsim_sim::scenario::Scenario;
//! use bondsim_sim::test_plant::TestCar;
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
//! let parts = scenario.build(&VehicleGeometry::default()).unwrap();
//! let car = TestCar::default();
//! let x0 = car.initial_state(parts.initial_speed);
//! let mut sim = Simulation::from_parts(car, x0, parts).unwrap();
//! let trace = sim.run(|_progress| {}).unwrap();
//! assert_eq!(trace.columns()[0], "t");
//! let mut csv = Vec::new();
//! trace.write_csv(&mut csv).unwrap();
//! ```
//!
//! # Determinism
//!
//! Every random input is seeded: the road by `\[road\] seed`, sensor noise by
//! `\[sim\] seed` and the sensor's signal name. A run uses no clock, no
//! thread-dependent state and no hash-map iteration, so the same scenario
//! gives a bit-identical trace on every run.

#![warn(missing_docs)]

pub mod controller;
pub mod driver;
pub mod error;
pub mod geometry;
pub mod integrator;
pub mod metrics;
pub mod plant;
pub mod road;
pub mod runner;
pub mod scenario;
pub mod sensor;
pub mod test_plant;
pub mod trace;
pub mod vehicle_plant;
