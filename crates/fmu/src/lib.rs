//! # bondsim-fmu
//!
//! FMI 2.0 export of bondsim models, for Model Exchange and Co-Simulation.
//!
//! The crate is both a `cdylib` and an `rlib`:
//!
//! * the **cdylib** (`libbondsim_fmu.so`) implements the `fmi2*` C functions
//!   (`ffi.rs`). It carries no model: at `fmi2Instantiate` it reads the model
//!   from the FMU's `resources/` (a bond-graph model file, or the vehicle's
//!   parameter set) and compiles it, the vehicle with its generated code.
//!   One library therefore serves every FMU;
//! * the **rlib** is the exporter: [`export::export`] writes the `.fmu`
//!   archive with `modelDescription.xml` ([`description`]), the library and
//!   the resources. The CLI's `bondsim fmu export` calls it.
//!
//! The variables and their value references are described in
//! [`variables`]; the FMI state machine and its checks in [`instance`];
//! the vehicle's optional built-in yaw controllers in [`control`].
//! `docs/interop.md` explains the design.
//!
//! ```
//! use bondsim_fmu::instance::{Instance, Kind};
//! use bondsim_fmu::source::ModelSource;
//! let text = r#"
//! bonds = [["F", "m"]]
//! outputs = ["v"]
//! [elements]
//! F = { kind = "Se", value = 2.0 }
//! m = { kind = "I", m = 4.0 }
//! v = { kind = "Df", bond = "F-m", unit = "m/s" }
//! "#;
//! let source = ModelSource::model_text(text.to_string(), "mass.toml").unwrap();
//! let mut fmu = Instance::new(source, Kind::CoSimulation).unwrap();
//! fmu.enter_initialization().unwrap();
//! fmu.exit_initialization().unwrap();
//! for k in 0..10 {
//!     fmu.do_step(k as f64 * 0.1, 0.1).unwrap();
//! }
//! let v = fmu.table().vr("v").unwrap();
//! let mut y = [0.0];
//! fmu.get_real(&[v], &mut y).unwrap();
//! assert!((y[0] - 0.5).abs() < 1e-12); // v = F t / m
//! assert!(fmu.do_step(1.0, -0.1).is_err()); // a negative step is an error
//! ```

pub mod control;
pub mod description;
pub mod error;
pub mod export;
pub mod ffi;
pub mod instance;
pub mod resources;
pub mod source;
pub mod variables;

pub use error::FmuError;
