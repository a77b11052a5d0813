//! The generic closed loop of bondsim.
//!
//! This crate runs any plant (anything implementing [`plant::Plant`]) in
//! closed loop with input feeds, sensors and controllers at their own
//! periods, and records named signals. It knows no signal name in advance
//! and nothing about cars: the vehicle loop (driver, road, the paper's
//! controllers, scenario files) is built on top of it in `bondsim-drive`.
//! The integrators come from `bondsim-ode`, re-exported as [`ode`].
//!
//! | module | concept |
//! |---|---|
//! | [`plant`] | the [`plant::Plant`] trait a model implements |
//! | [`feed`] | [`feed::Feed`]: plant inputs driven as functions of time, exact between ticks |
//! | [`source`] | constant, step, ramp, sine and table sources; [`source::Sources`] drives named inputs with them |
//! | [`table`] | a signal against time from CSV, linearly interpolated; errors name file, row and column |
//! | [`model_plant`] | any compiled bond-graph `Model` as a plant, with its energy and power balance |
//! | [`metrics`] | trace metrics by name (generic kinds; the vehicle's catalogue is in `bondsim-drive`), never NaN: n/a with a reason |
//! | [`monitor`] | validity monitors: stop a run whose outputs leave physical bounds, count warnings |
//! | [`sensor`] | per-signal sensor pipelines: lag, delay, sample-and-hold, bias, noise, quantisation |
//! | [`controller`] | the [`controller::Controller`] trait, named signal slots, a PI law |
//! | [`runner`] | the closed loop, [`runner::Simulation`] |
//! | [`run_file`] | run files: how to simulate a model (duration, integrator, sources per input, initial states, trace) |
//! | [`trace`] | results as named columns, CSV |
//! | [`error`] | shared error types |
//!
//! # Example
//!
//! A first-order lag `x' = u - x` driven by a feed that holds `u = 1`:
//!
//! ```
//! use bondsim_sim::controller::Controller;
//! use bondsim_sim::error::SetupError;
//! use bondsim_sim::feed::{Feed, PlantSignals};
//! use bondsim_sim::plant::{Plant, SignalKind, index_of};
//! use bondsim_sim::runner::{SensorSuite, SimConfig, Simulation};
//!
//! struct Lag { names: [Vec<String>; 3] }
//! impl Plant for Lag {
//!     fn state_names(&self) -> &[String] { &self.names[0] }
//!     fn input_names(&self) -> &[String] { &self.names[1] }
//!     fn output_names(&self) -> &[String] { &self.names[2] }
//!     fn derivatives(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) { dx[0] = u[0] - x[0]; }
//!     fn outputs(&mut self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) { y[0] = x[0]; }
//! }
//! struct One(usize);
//! impl Feed for One {
//!     fn name(&self) -> &str { "one" }
//!     fn bind(&mut self, p: PlantSignals<'_>) -> Result<Vec<usize>, SetupError> {
//!         self.0 = index_of(p.inputs, "u", SignalKind::Input, "one")?;
//!         Ok(vec![self.0])
//!     }
//!     fn write_inputs(&self, _t: f64, _piece: f64, u: &mut [f64]) { u[self.0] = 1.0; }
//! }
//! let plant = Lag { names: [vec!["x".into()], vec!["u".into()], vec!["y".into()]] };
//! let config = SimConfig { duration: 2.0, ..Default::default() };
//! let feeds: Vec<Box<dyn Feed>> = vec![Box::new(One(0))];
//! let controllers: Vec<Box<dyn Controller>> = Vec::new();
//! let mut sim = Simulation::new(plant, vec![0.0], config, controllers, SensorSuite::new(), feeds)
//!     .unwrap();
//! let trace = sim.run(|_progress| {}).unwrap();
//! let y = trace.column("y").unwrap();
//! assert!((y[200] - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
//! ```
//!
//! # Determinism
//!
//! Every random input is seeded: sensor noise by [`runner::SimConfig::seed`]
//! and the sensor's signal name; feeds seed their own. A run uses no clock,
//! no thread-dependent state and no hash-map iteration, so the same set-up
//! gives a bit-identical trace on every run.

#![warn(missing_docs)]

pub use bondsim_ode as ode;

pub mod controller;
pub mod error;
pub mod feed;
pub mod metrics;
pub mod model_plant;
pub mod monitor;
pub mod plant;
pub mod run_file;
pub mod runner;
pub mod sensor;
pub mod source;
pub mod table;
pub mod trace;
