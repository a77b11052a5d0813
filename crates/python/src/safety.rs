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
/// core). ``figures=True`` adds ``figures``: the data of the report's
/// figures (title, axis labels, ``series`` with numpy ``x``/``y``, and
/// the criterion ``markers``), for plotting.
///
/// The GIL is released while the procedure runs. Errors (an unknown
/// procedure or control, an invalid vehicle file, a run that cannot be
/// set up) raise ``BondsimError`` with the CLI's message; a variant that
/// could not be driven is reported in ``could_not_run``, not raised.
#[pyfunction]
#[pyo3(signature = (procedure, vehicle = None, control = None, threads = None, figures = false))]
pub fn test<'py>(
    py: Python<'py>,
    procedure: &str,
    vehicle: Option<PathBuf>,
    control: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    figures: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "threads: expected at least 1, found 0 (None: one per core)",
        ));
    }
    let names = control_names(control)?;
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
