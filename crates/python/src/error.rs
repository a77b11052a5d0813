//! `bondsim.BondsimError`: every library error, with its message.

use pyo3::create_exception;
use pyo3::exceptions::{PyUserWarning, PyValueError};
use pyo3::prelude::*;

create_exception!(
    bondsim,
    BondsimError,
    PyValueError,
    "An invalid model, parameter or scenario file, or a failed run; the message names the file, key and line as the bondsim CLI does."
);

create_exception!(
    bondsim,
    BondsimWarning,
    PyUserWarning,
    "A run's warning, as `bondsim run` prints it: a value outside its plausible range (naming the file, line and key), or a condition the validity monitor counted (wheels off the ground, slip beyond the tyre model's range). Catch with `warnings.catch_warnings(record=True)` or `pytest.warns(bondsim.BondsimWarning)`."
);

/// Issues each of `warnings` as a `bondsim.BondsimWarning` (through
/// Python's `warnings` module, so the user's filters apply: an "error"
/// filter makes the first one raise).
pub fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<BondsimWarning>().into_any();
    for w in warnings {
        let text = std::ffi::CString::new(w.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}

/// The Python exception for a library error.
pub fn to_py(e: impl std::fmt::Display) -> PyErr {
    BondsimError::new_err(e.to_string())
}
