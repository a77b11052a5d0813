//! `bondsim.run` and `bondsim.run_batch`: scenario runs, the trace as a
//! dict of numpy arrays by column.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use bondsim_drive::closed_loop::from_parts;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::{VehiclePlant, simulation_from_scenario, vehicle_params};
use bondsim_sim::runner::Simulation;
use bondsim_sim::trace::Trace;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controller::{Controller, ErrorSlot, PyController};
use crate::error::{to_py, warn_all};

/// A trace as ``{column: numpy array}``, `t` first.
pub(crate) fn to_dict<'py>(py: Python<'py>, trace: &Trace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let cols = trace.columns();
    let (rows, n) = (trace.len(), cols.len());
    let data = trace.data();
    for (j, name) in cols.iter().enumerate() {
        let col: Vec<f64> = (0..rows).map(|i| data[i * n + j]).collect();
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// A finished run: its trace and its warnings, or the error message.
type Outcome = Result<(Trace, Vec<String>), String>;

/// Runs a scenario file; returns the trace and the run's warnings.
fn run_file(path: &Path) -> Outcome {
    let scenario = Scenario::from_file(path).map_err(|e| e.to_string())?;
    let mut sim = simulation_from_scenario(&scenario).map_err(|e| e.to_string())?;
    let trace = sim.run(|_| {}).map_err(|e| e.to_string())?;
    Ok((trace, warnings(&scenario, &sim)))
}

/// The warnings of a finished run as `bondsim run` prints them: the
/// scenario's own name the file and line; the others get the file.
fn warnings(scenario: &Scenario, sim: &Simulation<VehiclePlant>) -> Vec<String> {
    let label = scenario.label();
    let mut out: Vec<String> = scenario
        .warnings()
        .iter()
        .map(ToString::to_string)
        .collect();
    out.extend(
        bondsim_drive::vehicle_plant::vehicle_run_warnings(sim)
            .into_iter()
            .map(|w| format!("{label}: {w}")),
    );
    out
}

/// Runs a scenario file (scenarios/*.toml) and returns its trace as a dict
/// ``{column: numpy array}`` (``t`` first, then the scenario's columns).
///
/// What ``bondsim run`` prints as warnings (a value outside its plausible
/// range, wheels off the ground, ...) is issued as
/// ``bondsim.BondsimWarning`` through Python's ``warnings`` module.
///
/// ``controllers``: ``bondsim.Controller`` objects ticked in the loop in
/// addition to those of the scenario's ``[control]`` section. The run
/// itself releases the GIL; a Python controller takes it for each call.
#[pyfunction]
#[pyo3(signature = (scenario_path, controllers = None))]
pub fn run<'py>(
    py: Python<'py>,
    scenario_path: PathBuf,
    controllers: Option<Vec<PyRef<'py, Controller>>>,
) -> PyResult<Bound<'py, PyDict>> {
    let error: ErrorSlot = Arc::new(Mutex::new(None));
    let extra: Vec<PyController> = controllers
        .unwrap_or_default()
        .iter()
        .map(|c| PyController::new(py, c, error.clone()))
        .collect();
    let result = py.detach(move || -> Outcome {
        if extra.is_empty() {
            return run_file(&scenario_path);
        }
        let scenario = Scenario::from_file(&scenario_path).map_err(|e| e.to_string())?;
        let params = vehicle_params(&scenario).map_err(|e| e.to_string())?;
        let plant =
            VehiclePlant::new(bondsim_vehicle::Vehicle::new(params).map_err(|e| e.to_string())?);
        let mut parts = scenario
            .build(&plant.geometry())
            .map_err(|e| e.to_string())?;
        for c in extra {
            parts.controllers.push(Box::new(c));
        }
        let x0 = plant.initial_state(parts.initial_speed);
        let mut sim = from_parts(plant, x0, parts).map_err(|e| e.to_string())?;
        let trace = sim.run(|_| {}).map_err(|e| e.to_string())?;
        Ok((trace, warnings(&scenario, &sim)))
    });
    if let Some(e) = error.lock().unwrap_or_else(|e| e.into_inner()).take() {
        return Err(e);
    }
    let (trace, warned) = result.map_err(to_py)?;
    warn_all(py, &warned)?;
    to_dict(py, &trace)
}

/// Runs several scenario files on ``threads`` threads (default: the
/// number of cores) without holding the GIL, and returns their traces in
/// the same order. The first failing scenario raises ``BondsimError``;
/// each run's warnings are issued as ``bondsim.BondsimWarning``, in order.
#[pyfunction]
#[pyo3(signature = (scenario_paths, threads = None))]
pub fn run_batch<'py>(
    py: Python<'py>,
    scenario_paths: Vec<PathBuf>,
    threads: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let results: Vec<Outcome> = py.detach(|| {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let slots: Vec<Mutex<Option<Outcome>>> =
            scenario_paths.iter().map(|_| Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..threads.min(scenario_paths.len()) {
                s.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(path) = scenario_paths.get(i) else {
                            break;
                        };
                        let r = run_file(path);
                        *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    }
                });
            }
        });
        slots
            .into_iter()
            .map(|m| {
                m.into_inner()
                    .unwrap_or_else(|e| e.into_inner())
                    .unwrap_or_else(|| Err("not run".into()))
            })
            .collect()
    });
    results
        .into_iter()
        .map(|r| {
            let (trace, warned) = r.map_err(to_py)?;
            warn_all(py, &warned)?;
            to_dict(py, &trace)
        })
        .collect()
}
