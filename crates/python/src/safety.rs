//! `bondsim.test`: a standard vehicle-safety test procedure
//! (`bondsim_safety`), its report as the dict of `report.json`.

use std::path::PathBuf;

use bondsim_safety::report::Figure;
use bondsim_safety::{Control, Procedure, Report, TestSetup};
use bondsim_vehicle::params::VehicleParams;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::error::to_py;

/// `control` as the list of variant names: a str (one variant, or
/// several separated by commas as on the command line) or a sequence of
/// str; `None` is the CLI's default (all three).
fn control_names(control: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(c) = control else {
        return Ok(Vec::new());
    };
    if let Ok(s) = c.cast::<PyString>() {
        return Ok(s
            .to_str()?
            .split(',')
            .map(|p| p.trim().to_string())
            .collect());
    }
    c.extract::<Vec<String>>().map_err(|_| {
        PyTypeError::new_err(
            "control: expected a str (\"none\", \"steer\", \"brake\", or several separated by commas) or a list of str",
        )
    })
}

/// A controller's settings given as a dict (``steer={"ki": 300.0}``) as
/// the TOML table a test file's ``[control.<name>]`` holds.
fn gains_table(name: &str, d: Option<&Bound<'_, PyDict>>) -> PyResult<Option<toml::Table>> {
    let Some(d) = d else {
        return Ok(None);
    };
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name}: expected a dict with str keys, found key {k}"
            ))
        })?;
        // bool before int: Python's True is an int.
        let value = if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
            toml::Value::Boolean(b.is_true())
        } else if let Ok(i) = v.cast::<pyo3::types::PyInt>() {
            toml::Value::Integer(i.extract().map_err(|_| {
                PyValueError::new_err(format!("{name}: `{key}`: the integer {v} is too large"))
            })?)
        } else if let Ok(f) = v.extract::<f64>() {
            toml::Value::Float(f)
        } else if let Ok(s) = v.extract::<String>() {
            toml::Value::String(s)
        } else {
            return Err(PyTypeError::new_err(format!(
                "{name}: `{key}`: expected a number or a str, found {}",
                v.get_type().name()?
            )));
        };
        t.insert(key, value);
    }
    Ok(Some(t))
}

fn figure<'py>(py: Python<'py>, f: &Figure) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("file", &f.file)?;
    d.set_item("title", &f.title)?;
    d.set_item("x_label", &f.x_label)?;
    d.set_item("y_label", &f.y_label)?;
    let series = PyList::empty(py);
    for s in &f.series {
        let e = PyDict::new(py);
        e.set_item("label", &s.label)?;
        e.set_item("x", PyArray1::from_slice(py, &s.x))?;
        e.set_item("y", PyArray1::from_slice(py, &s.y))?;
        series.append(e)?;
    }
    d.set_item("series", series)?;
    let markers = PyList::empty(py);
    for m in &f.markers {
        let e = PyDict::new(py);
        e.set_item("group", m.group)?;
        e.set_item("label", &m.label)?;
        e.set_item("x", m.x)?;
        e.set_item("y", m.y)?;
        markers.append(e)?;
    }
    d.set_item("markers", markers)?;
    Ok(d)
}

/// Runs the standard test ``procedure`` (``"fmvss126"``, ``"r140"``,
/// ``"iso4138"``, ``"iso7401"``, ...) as ``bondsim test`` does and returns
/// its report as a dict with the values of ``report.json``: the first
/// control variant's measured values, ``criteria`` (name, value, limit,
/// compare, margin, pass, unit), ``pass`` and ``could_not_run`` at the top
/// level, every variant under ``variants``, ``verdict``,
/// ``controller_changes_verdict`` and ``notes``. A non-finite number is
/// ``None``, as JSON has it.
///
/// ``vehicle``: a vehicle parameter file (default Table 1). ``control``:
/// the control variants, ``"none"``, ``"steer"``, ``"brake"``, a list of
/// them or a comma-separated str (default all three, as the CLI).
/// ``threads``: worker threads for the procedure's runs (default: one per
/// core). ``steer``, ``brake``: the controllers' settings as dicts with
/// the keys of a scenario's ``[control.steer]`` / ``[control.brake]``
/// (``steer={"kp": 50.0, "ki": 100.0}``; a key left out keeps its
/// default), checked as there: a bad key or value raises ``ValueError``
/// naming it, an implausible one gives a ``UserWarning``; the report's
/// ``notes`` list the settings each controlled variant ran with. ``figures=True`` adds ``figures``: the data of the report's
/// figures (title, axis labels, ``series`` with numpy ``x``/``y``, and
/// the criterion ``markers``), for plotting.
///
/// The GIL is released while the procedure runs. Errors (an unknown
/// procedure or control, an invalid vehicle file, a run that cannot be
/// set up) raise ``BondsimError`` with the CLI's message; a variant that
/// could not be driven is reported in ``could_not_run``, not raised.
#[pyfunction]
#[pyo3(signature = (procedure, vehicle = None, control = None, threads = None, figures = false, steer = None, brake = None))]
#[allow(clippy::too_many_arguments)]
pub fn test<'py>(
    py: Python<'py>,
    procedure: &str,
    vehicle: Option<PathBuf>,
    control: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    figures: bool,
    steer: Option<&Bound<'py, PyDict>>,
    brake: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "threads: expected at least 1, found 0 (None: one per core)",
        ));
    }
    let names = control_names(control)?;
    let mut tables = toml::Table::new();
    for (name, d) in [("steer", steer), ("brake", brake)] {
        if let Some(t) = gains_table(name, d)? {
            tables.insert(name.to_string(), toml::Value::Table(t));
        }
    }
    let mut doc = toml::Table::new();
    doc.insert("control".into(), toml::Value::Table(tables));
    let text = toml::to_string(&doc).map_err(to_py)?;
    let (steer, brake, warnings) =
        bondsim_drive::scenario::Scenario::yaw_controls_of(&text, "test")
            .map_err(|e| PyValueError::new_err(e.message()))?;
    if !warnings.is_empty() {
        let w = py.import("warnings")?;
        for x in &warnings {
            w.call_method1("warn", (x.message(),))?;
        }
    }
    let procedure = procedure.to_string();
    let report = py
        .detach(move || -> Result<Report, String> {
            let procedure = Procedure::from_name(&procedure).map_err(|e| e.to_string())?;
            let controls = names
                .iter()
                .map(|c| Control::from_name(c))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| e.to_string())?;
            let (params, label) = match &vehicle {
                Some(p) => (
                    VehicleParams::from_file(p).map_err(|e| e.to_string())?,
                    p.display().to_string(),
                ),
                None => (
                    VehicleParams::default(),
                    "Table 1 (vehicle/default.toml)".to_string(),
                ),
            };
            let mut setup = TestSetup::new(params, controls);
            setup.vehicle_label = label;
            (setup.steer, setup.brake) = (steer, brake);
            if let Some(n) = threads {
                setup.threads = n;
            }
            procedure.run(&setup).map_err(|e| e.to_string())
        })
        .map_err(to_py)?;
    let text = serde_json::to_string(&report.json()).map_err(to_py)?;
    let json = py.import("json")?;
    let d = json.call_method1("loads", (text,))?.cast_into::<PyDict>()?;
    if figures {
        let list = PyList::empty(py);
        for f in &report.figures {
            list.append(figure(py, f)?)?;
        }
        d.set_item("figures", list)?;
    }
    Ok(d)
}
