//! `bondsim.sweep`: a parameter sweep or Monte Carlo study
//! (`bondsim_sweep`), its results table by column as numpy arrays.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use bondsim_sweep::Sweep;
use bondsim_sweep::axis::AxisValue;
use bondsim_sweep::metrics::{DriveMetrics, MetricValue};
use bondsim_sweep::runner::RunRecord;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::to_py;
use crate::run::to_dict;

/// What the sweep gave: the records sorted by run, the axis keys and the
/// metric names, in the order of `results.csv`.
struct Finished {
    records: Vec<RunRecord>,
    axes: Vec<String>,
    metrics: Vec<String>,
}

fn execute(path: &std::path::Path, jobs: usize, traces: bool) -> Result<Finished, String> {
    let sweep = Sweep::load(path).map_err(|e| e.to_string())?;
    let metrics = DriveMetrics;
    sweep.check_metrics(&metrics).map_err(|e| e.to_string())?;
    let runs: Vec<u64> = (0..sweep.spec.runs).collect();
    let prepared = sweep.prepare(&runs, &metrics).map_err(|e| e.to_string())?;
    let records = Mutex::new(Vec::with_capacity(prepared.len()));
    let stop = AtomicBool::new(false);
    sweep
        .execute(&prepared, jobs, &metrics, traces, &stop, &|r| {
            records.lock().unwrap_or_else(|e| e.into_inner()).push(r)
        })
        .map_err(|e| e.to_string())?;
    let mut records = records.into_inner().unwrap_or_else(|e| e.into_inner());
    records.sort_by_key(|r| r.run);
    Ok(Finished {
        records,
        axes: sweep.axis_keys(),
        metrics: sweep.spec.metrics.clone(),
    })
}

/// One axis column: integers, floats or booleans as numpy arrays of
/// that type (ints and floats mixed: floats), text as a list of str.
fn axis_column<'py>(py: Python<'py>, values: &[&AxisValue]) -> PyResult<Bound<'py, PyAny>> {
    if values.iter().all(|v| matches!(v, AxisValue::Int(_))) {
        let col: Vec<i64> = values
            .iter()
            .map(|v| match v {
                AxisValue::Int(i) => *i,
                _ => 0,
            })
            .collect();
        return Ok(PyArray1::from_vec(py, col).into_any());
    }
    if values.iter().all(|v| matches!(v, AxisValue::Bool(_))) {
        let col: Vec<bool> = values
            .iter()
            .map(|v| matches!(v, AxisValue::Bool(true)))
            .collect();
        return Ok(PyArray1::from_vec(py, col).into_any());
    }
    if let Some(col) = values
        .iter()
        .map(|v| match v {
            AxisValue::Float(_) | AxisValue::Int(_) => v.as_f64(),
            _ => None,
        })
        .collect::<Option<Vec<f64>>>()
    {
        return Ok(PyArray1::from_vec(py, col).into_any());
    }
    let col: Vec<String> = values.iter().map(|v| v.to_string()).collect();
    Ok(col.into_pyobject(py)?.into_any())
}

/// One metric column as float64: the value, 1.0/0.0 for pass/fail, NaN
/// where the metric does not apply or the run failed.
fn metric_column(records: &[RunRecord], j: usize) -> Vec<f64> {
    records
        .iter()
        .map(|r| match r.metrics.get(j) {
            Some(MetricValue::Value(v)) => *v,
            Some(MetricValue::Pass(p)) => f64::from(u8::from(*p)),
            Some(MetricValue::NotApplicable(_)) | None => f64::NAN,
        })
        .collect()
}

/// Runs the sweep file ``sweep_path`` (examples/sweeps/*.toml) as
/// ``bondsim sweep`` does, on ``jobs`` worker threads (default: one per
/// core) with the GIL released, and returns its results table by column:
///
/// * ``run``: the run index (int64 array, sorted);
/// * one entry per axis key (``initial.speed``, ``road.seed``, ...): int64,
///   float64 or bool arrays, a list of str for text axes
///   (``control.yaw``);
/// * one float64 array per metric, NaN where the metric does not apply
///   or the run failed; a pass/fail metric is 1.0 (pass) or 0.0 (fail),
///   so ``numpy.nanmean`` is its pass rate;
/// * ``warnings``: a list of str, the run's warnings (values outside their
///   plausible range, conditions the validity monitor counted) joined by
///   `` | `` as in ``results.csv``, ``""`` for none;
/// * ``status``: a list of str, ``"ok"`` or the run's error message;
/// * with ``traces=True``, ``traces``: one trace per run (a dict of
///   arrays as ``bondsim.run`` returns, ``None`` for a failed run).
///
/// The values are those of the ``results.csv`` that ``bondsim sweep``
/// writes for the same file, bit for bit (run ``i`` depends only on the
/// sweep seed and ``i``, not on ``jobs``). Nothing is written to disk.
/// An invalid sweep file raises ``BondsimError`` with the CLI's message;
/// a failing run does not raise, its ``status`` says why.
#[pyfunction]
#[pyo3(signature = (sweep_path, jobs = None, traces = false))]
pub fn sweep<'py>(
    py: Python<'py>,
    sweep_path: PathBuf,
    jobs: Option<usize>,
    traces: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if jobs == Some(0) {
        return Err(PyValueError::new_err(
            "jobs: expected at least 1 worker thread, found 0 (None: one per core)",
        ));
    }
    let done = py
        .detach(|| execute(&sweep_path, jobs.unwrap_or(0), traces))
        .map_err(to_py)?;
    let d = PyDict::new(py);
    let records = &done.records;
    let runs: Vec<i64> = records.iter().map(|r| r.run as i64).collect();
    d.set_item("run", PyArray1::from_vec(py, runs))?;
    for (k, key) in done.axes.iter().enumerate() {
        let values: Vec<&AxisValue> = records.iter().filter_map(|r| r.values.get(k)).collect();
        d.set_item(key, axis_column(py, &values)?)?;
    }
    for (j, name) in done.metrics.iter().enumerate() {
        d.set_item(name, PyArray1::from_vec(py, metric_column(records, j)))?;
    }
    // As results.csv's `warnings` cell: joined, empty for none.
    let warnings: Vec<String> = records.iter().map(RunRecord::warnings_cell).collect();
    d.set_item("warnings", warnings)?;
    let status: Vec<String> = records
        .iter()
        .map(|r| match &r.status {
            Ok(()) => "ok".to_string(),
            Err(m) => m.clone(),
        })
        .collect();
    d.set_item("status", status)?;
    if traces {
        let list = records
            .iter()
            .map(|r| match &r.trace {
                Some(t) => to_dict(py, t).map(|t| t.into_any()),
                None => Ok(py.None().into_bound(py)),
            })
            .collect::<PyResult<Vec<_>>>()?;
        d.set_item("traces", list)?;
    }
    Ok(d)
}
