//! `bondsim.Model`: a compiled bond-graph model or the vehicle.

use std::path::PathBuf;

use bondsim_engine::{Evaluator, Model as EngineModel};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::error::to_py;

/// A compiled model: a bond-graph model file or the Margolis-Shim vehicle.
///
/// States, inputs and outputs are named (``state_names``, ...) and have
/// SI units (``state_units``, ...). ``rhs(x, u, t)`` is x' = f(t, x, u)
/// and ``outputs(x, u, t)`` is y = g(t, x, u), on 1-D float arrays.
#[pyclass(module = "bondsim")]
pub struct Model {
    model: EngineModel,
    vehicle: Option<Vehicle>,
    evaluator: Evaluator,
    origin: String,
}

fn names(list: &[bondsim_engine::SignalInfo]) -> Vec<String> {
    list.iter().map(|s| s.name.clone()).collect()
}

fn units(list: &[bondsim_engine::SignalInfo]) -> Vec<String> {
    list.iter().map(|s| s.unit.clone()).collect()
}

impl Model {
    pub(crate) fn from_vehicle(vehicle: Vehicle, origin: String) -> Self {
        Model {
            model: vehicle.model().clone(),
            evaluator: vehicle.evaluator(),
            vehicle: Some(vehicle),
            origin,
        }
    }

    fn vectors<'a>(&self, x: &'a [f64], u: &'a [f64]) -> PyResult<()> {
        let (n, m) = (self.model.state_count(), self.model.inputs().len());
        if x.len() != n {
            return Err(PyValueError::new_err(format!(
                "x has {} values, the model has {n} states",
                x.len()
            )));
        }
        if u.len() != m {
            return Err(PyValueError::new_err(format!(
                "u has {} values, the model has {m} inputs",
                u.len()
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl Model {
    /// Loads and compiles a bond-graph model file (TOML,
    /// docs/model-format.md). Errors name the file, item and line.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let model = EngineModel::from_toml_file(&path).map_err(to_py)?;
        Ok(Model {
            evaluator: model.evaluator(),
            model,
            vehicle: None,
            origin: path.display().to_string(),
        })
    }

    /// State names, in the order of ``x``.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.model.state_names()
    }
    /// State units.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.model.states().iter().map(|s| s.unit.clone()).collect()
    }
    /// Input names, in the order of ``u``.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        names(self.model.inputs())
    }
    /// Input units.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        units(self.model.inputs())
    }
    /// Output names, in the order of ``outputs(x, u)``.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        names(self.model.outputs())
    }
    /// Output units.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        units(self.model.outputs())
    }
    /// Whether this is the built-in vehicle.
    #[getter]
    fn is_vehicle(&self) -> bool {
        self.vehicle.is_some()
    }

    /// The initial state: for the vehicle the static equilibrium driving
    /// straight at ``speed`` m/s (default 0, standing); for a model file
    /// zeros (``speed`` must then be 0).
    #[pyo3(signature = (speed = 0.0))]
    fn initial_state<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !speed.is_finite() {
            return Err(PyValueError::new_err(format!(
                "speed = {speed}: must be finite (m/s)"
            )));
        }
        let x = match &self.vehicle {
            Some(v) => v.static_state(speed),
            None if speed == 0.0 => vec![0.0; self.model.state_count()],
            None => {
                return Err(PyValueError::new_err(
                    "speed applies to the vehicle only; a model file starts at rest (zeros)",
                ));
            }
        };
        Ok(PyArray1::from_vec(py, x))
    }

    /// x' = f(t, x, u) as a new array. ``x`` has one value per state,
    /// ``u`` one per input (both 1-D, float or convertible).
    #[pyo3(signature = (x, u, t = 0.0))]
    fn rhs<'py>(
        &mut self,
        py: Python<'py>,
        x: PyArrayLike1<'py, f64, AllowTypeChange>,
        u: PyArrayLike1<'py, f64, AllowTypeChange>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, u) = (x.as_slice()?, u.as_slice()?);
        self.vectors(x, u)?;
        let out = PyArray1::<f64>::zeros(py, x.len(), false);
        // SAFETY: a fresh, contiguous array no one else references yet.
        let dx = unsafe { out.as_slice_mut()? };
        self.evaluator.derivatives(t, x, u, dx);
        Ok(out)
    }

    /// y = g(t, x, u) as a new array, in the order of ``output_names``.
    #[pyo3(signature = (x, u, t = 0.0))]
    fn outputs<'py>(
        &mut self,
        py: Python<'py>,
        x: PyArrayLike1<'py, f64, AllowTypeChange>,
        u: PyArrayLike1<'py, f64, AllowTypeChange>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, u) = (x.as_slice()?, u.as_slice()?);
        self.vectors(x, u)?;
        let out = PyArray1::<f64>::zeros(py, self.model.outputs().len(), false);
        // SAFETY: as in `rhs`.
        let y = unsafe { out.as_slice_mut()? };
        self.evaluator.outputs(t, x, u, y);
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "<bondsim.Model {} ({} states, {} inputs, {} outputs)>",
            self.origin,
            self.model.state_count(),
            self.model.inputs().len(),
            self.model.outputs().len()
        )
    }
}

/// The built-in Margolis-Shim vehicle, with the parameters of
/// ``params_path`` (a TOML file like vehicle/default.toml; Table 1 when
/// omitted). Errors name the file, key and line.
#[pyfunction]
#[pyo3(signature = (params_path = None))]
pub fn vehicle(params_path: Option<PathBuf>) -> PyResult<Model> {
    let (params, origin) = match params_path {
        Some(p) => (
            VehicleParams::from_file(&p).map_err(to_py)?,
            p.display().to_string(),
        ),
        None => (VehicleParams::default(), "vehicle (Table 1)".to_string()),
    };
    let car = Vehicle::new(params).map_err(to_py)?;
    Ok(Model::from_vehicle(car, origin))
}
