//! The `bondsim` Python module (PyO3, abi3).
//!
//! ```python
//! import bondsim
//! car = bondsim.vehicle()                 # Table 1; or vehicle("my_car.toml")
//! x = car.initial_state(12.5)             # static equilibrium at 12.5 m/s
//! u = numpy.zeros(len(car.input_names))
//! dx = car.rhs(x, u)                      # x' = f(t, x, u)
//! trace = bondsim.run("scenarios/steer_control.toml")   # {"t": array, "yaw_rate": array, ...}
//! table = bondsim.sweep("examples/sweeps/speed_friction_grid.toml")  # {"run": array, "initial.speed": array, ...}
//! report = bondsim.test("fmvss126", control="steer")    # report.json as a dict
//! ```
//!
//! | file | concept |
//! |---|---|
//! | `model.rs` | `Model`: names, units, `rhs`, `outputs` on numpy arrays |
//! | `run.rs` | `run`, `run_batch` (GIL released), traces as dicts of arrays |
//! | `controller.rs` | `Controller`: a Python callable in the closed loop |
//! | `sweep.rs` | `sweep`: a sweep file's results table by column (GIL released) |
//! | `safety.rs` | `test`: a standard test procedure's report as a dict (GIL released) |
//! | `error.rs` | `bondsim.BondsimError` |
//!
//! Every error of the Rust libraries becomes a `bondsim.BondsimError` (a
//! `ValueError`) with the same message the CLI prints.

mod controller;
mod error;
mod model;
mod run;
mod safety;
mod sweep;

use pyo3::prelude::*;

/// Bond-graph models, the Margolis-Shim vehicle and controller-in-the-loop
/// runs, on numpy arrays.
#[pymodule]
fn bondsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BondsimError", m.py().get_type::<error::BondsimError>())?;
    m.add("BondsimWarning", m.py().get_type::<error::BondsimWarning>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(model::vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(safety::test, m)?)?;
    Ok(())
}
