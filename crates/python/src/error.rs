//! `bondsim.BondsimError`: every library error, with its message.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    bondsim,
    BondsimError,
    PyValueError,
    "An invalid model, parameter or scenario file, or a failed run; the message names the file, key and line as the bondsim CLI does."
);

/// The Python exception for a library error.
pub fn to_py(e: impl std::fmt::Display) -> PyErr {
    BondsimError::new_err(e.to_string())
}
