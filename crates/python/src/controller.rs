//! `bondsim.Controller`: a Python callable ticked in the closed loop.

use std::sync::{Arc, Mutex};

use bondsim_sim::controller::{CmdId, Commands, Controller as SimController, MeasId, Measurements};
use bondsim_sim::error::SetupError;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A controller written in Python.
///
/// ``Controller(callback, period, reads, writes)``: every ``period``
/// seconds the runner calls ``callback(t, m)`` with ``m`` a dict
/// ``{name: value}`` of the measurements named in ``reads``, and the
/// callback returns the commands named in ``writes``, as a dict
/// ``{name: value}`` (missing names keep their value) or a sequence in
/// the order of ``writes``. Commands are held between calls (zero-order
/// hold). ``period`` must be a whole multiple of the scenario's step.
///
/// Measurements are the sensed plant outputs (``yaw_rate``, ``u``, ...)
/// plus ``t``, ``handwheel_angle``, ``handwheel_rate`` and ``driver_delta``;
/// commands are plant inputs not driven by the road or driver
/// (``steer_motor_current``, ``brake_current_rl``, ...).
#[pyclass(module = "bondsim", frozen)]
pub struct Controller {
    callback: Py<PyAny>,
    period: f64,
    reads: Vec<String>,
    writes: Vec<String>,
    name: String,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (callback, period, reads, writes, name = None))]
    fn new(
        callback: Bound<'_, PyAny>,
        period: f64,
        reads: Vec<String>,
        writes: Vec<String>,
        name: Option<String>,
    ) -> PyResult<Self> {
        if !callback.is_callable() {
            return Err(PyTypeError::new_err(
                "callback must be callable as callback(t, measurements)",
            ));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(PyValueError::new_err(format!(
                "period = {period}: must be a finite number > 0 (s)"
            )));
        }
        Ok(Controller {
            callback: callback.unbind(),
            period,
            reads,
            writes,
            name: name.unwrap_or_else(|| "python controller".to_string()),
        })
    }

    /// Seconds between calls.
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }
    /// Measurement names passed to the callback.
    #[getter]
    fn reads(&self) -> Vec<String> {
        self.reads.clone()
    }
    /// Command names the callback sets.
    #[getter]
    fn writes(&self) -> Vec<String> {
        self.writes.clone()
    }
}

/// The first Python exception a controller raised during a run.
pub type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// The Rust side: a [`SimController`] that calls back into Python.
pub struct PyController {
    callback: Py<PyAny>,
    period: f64,
    reads: Vec<String>,
    writes: Vec<String>,
    name: String,
    meas: Vec<MeasId>,
    cmds: Vec<CmdId>,
    error: ErrorSlot,
}

impl PyController {
    pub fn new(py: Python<'_>, c: &Controller, error: ErrorSlot) -> Self {
        PyController {
            callback: c.callback.clone_ref(py),
            period: c.period,
            reads: c.reads.clone(),
            writes: c.writes.clone(),
            name: c.name.clone(),
            meas: Vec::new(),
            cmds: Vec::new(),
            error,
        }
    }

    fn call(
        &self,
        py: Python<'_>,
        t: f64,
        meas: &Measurements,
        cmd: &mut Commands,
    ) -> PyResult<()> {
        let m = PyDict::new(py);
        for (name, id) in self.reads.iter().zip(&self.meas) {
            m.set_item(name, meas.get(*id))?;
        }
        let out = self.callback.bind(py).call1((t, m))?;
        if out.is_none() {
            return Ok(());
        }
        if let Ok(d) = out.cast::<PyDict>() {
            for (k, v) in d.iter() {
                let key: String = k.extract()?;
                let Some(i) = self.writes.iter().position(|w| *w == key) else {
                    return Err(PyValueError::new_err(format!(
                        "{}: returned command `{key}`, which is not in writes {:?}",
                        self.name, self.writes
                    )));
                };
                cmd.set(self.cmds[i], finite(&self.name, &key, v.extract()?)?);
            }
            return Ok(());
        }
        let values: Vec<f64> = out.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{}: the callback must return a dict {{name: value}}, a sequence of {} numbers, or None",
                self.name,
                self.writes.len()
            ))
        })?;
        if values.len() != self.writes.len() {
            return Err(PyValueError::new_err(format!(
                "{}: returned {} values for {} commands {:?}",
                self.name,
                values.len(),
                self.writes.len(),
                self.writes
            )));
        }
        for ((name, id), v) in self.writes.iter().zip(&self.cmds).zip(values) {
            cmd.set(*id, finite(&self.name, name, v)?);
        }
        Ok(())
    }
}

fn finite(who: &str, name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{who}: command `{name}` = {v}: must be finite"
        )))
    }
}

impl SimController for PyController {
    fn period(&self) -> f64 {
        self.period
    }

    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        self.meas = self
            .reads
            .iter()
            .map(|n| meas.id(n))
            .collect::<Result<_, _>>()?;
        self.cmds = self
            .writes
            .iter()
            .map(|n| cmd.claim(n))
            .collect::<Result<_, _>>()?;
        Ok(())
    }

    fn update(&mut self, t: f64, meas: &Measurements, cmd: &mut Commands) {
        let mut slot = self.error.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_some() {
            return; // the run is reported failed; stop calling back
        }
        if let Err(e) = Python::attach(|py| self.call(py, t, meas, cmd)) {
            *slot = Some(e);
        }
    }

    fn name(&self) -> &str {
        &self.name
    }
}
