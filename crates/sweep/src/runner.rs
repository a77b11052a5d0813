//! Running a sweep: every run of a shard checked first, then run on a
//! thread pool, each finished row appended to `results.csv` at once.
//!
//! Set-up work is shared: the base vehicle is compiled once per sweep and
//! cloned into each run (a run whose `vehicle.` keys differ builds its
//! own). A run that fails (an integrator failure, a non-finite state, a
//! panic in a controller) gives a row whose `status` is the message; the
//! sweep goes on. Setting the stop flag (Ctrl-C in the CLI) lets the runs
//! in flight finish, starts no new one, and leaves a valid, sorted
//! `results.csv` that `--resume` continues.

use std::collections::{BTreeMap, BTreeSet};
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

use bondsim_drive::closed_loop::from_parts;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::validity::VehicleMonitor;
use bondsim_drive::vehicle_plant::{VehiclePlant, run_warnings, simulation_from_scenario};
use bondsim_sim::runner::Simulation;
use bondsim_sim::trace::Trace;
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use rayon::prelude::*;
use sha2::Digest;

use bondsim_safety::Control;

use crate::apply::BaseScenario;
use crate::axis::{AxisKind, AxisValue};
use crate::error::SweepError;
use crate::manifest::{InputFile, MANIFEST_FILE, Manifest, SweepIdentity};
use crate::metrics::{MetricSet, MetricValue};
use crate::plan::{MAX_LHS_SAMPLES, Plan};
use crate::procedure::{BaseProcedure, Gains, metric_of};
use crate::results::{RESULTS_FILE, ResultsTable, RowAppender, header};
use crate::shard::Shard;
use crate::spec::{Design, Subject, SweepSpec};

/// Sets `scenario`'s run up without running it (a road calibrated to an
/// RMS acceleration is taken at a fixed level instead: calibrating runs
/// the car): the checks only the set-up makes, as `bondsim run` reports
/// them (the file, the line, the key).
fn check_setup(scenario: &Scenario) -> Result<(), String> {
    let mut s = scenario.clone();
    if s.road.rms_cg_acceleration.take().is_some() {
        s.road.gd0 = Some(1e-6);
    }
    simulation_from_scenario(&s)
        .map(|_| ())
        .map_err(|e| one_line(&e.to_string()))
}

/// Worker threads for `runs` runs when `jobs` are asked for: at least
/// one, at most [`MAX_JOBS`], never more than the runs.
fn workers(jobs: usize, runs: usize) -> usize {
    jobs.clamp(1, MAX_JOBS).min(runs.max(1))
}

/// `runs` in consecutive chunks of at most `size` (>= 1), in order.
fn chunked(mut runs: impl Iterator<Item = u64>, size: usize) -> impl Iterator<Item = Vec<u64>> {
    std::iter::from_fn(move || {
        let chunk: Vec<u64> = runs.by_ref().take(size.max(1)).collect();
        (!chunk.is_empty()).then_some(chunk)
    })
}

/// Runs prepared at a time by [`Sweep::run_into`] (about 400 bytes each):
/// large enough that the threads seldom wait at a chunk's end (each thread
/// runs hundreds of a chunk's runs), small enough to keep a few MB.
const PREPARE_CHUNK: usize = 16_384;

/// Most worker threads a sweep starts (`--jobs`): far above any machine's
/// cores a sweep runs on, far below where starting the threads themselves
/// fails (tens of thousands exhaust the process's memory maps).
pub const MAX_JOBS: usize = 1024;

/// The bondsim version written into manifests.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What every run of a sweep starts from.
#[derive(Debug)]
pub enum Base {
    /// A scenario.
    Scenario(Box<BaseScenario>),
    /// A test procedure on a vehicle.
    Procedure(Box<BaseProcedure>),
}

impl Base {
    /// How `summary.md` names it.
    pub fn describe(&self) -> String {
        match self {
            Self::Scenario(b) => format!("Base scenario: `{}`.", b.path.display()),
            Self::Procedure(b) => format!(
                "Test procedure: {} on {}, control `{}` unless an axis sets it.",
                b.procedure.name(),
                b.vehicle_label,
                b.control.name()
            ),
        }
    }

    /// The run's input for axis values `values`, checked by the
    /// scenario's or the vehicle's parser.
    fn input(&self, axes: &[crate::axis::Axis], values: &[AxisValue]) -> Result<RunInput, String> {
        match self {
            Self::Scenario(b) => {
                let (scenario, params) = b.with_values(axes, values)?;
                Ok(RunInput::Scenario {
                    scenario: Box::new(scenario),
                    params,
                })
            }
            Self::Procedure(b) => {
                let (params, control, gains) = b.with_values(axes, values)?;
                Ok(RunInput::Procedure {
                    params,
                    control,
                    gains,
                })
            }
        }
    }
}

/// What one run runs.
#[derive(Debug, Clone)]
enum RunInput {
    Scenario {
        scenario: Box<Scenario>,
        params: Option<VehicleParams>,
    },
    Procedure {
        params: Option<VehicleParams>,
        control: Control,
        gains: Option<Box<Gains>>,
    },
}

/// A loaded, checked sweep: its file, base scenario or procedure and run
/// table.
#[derive(Debug)]
pub struct Sweep {
    /// The sweep file.
    pub spec: SweepSpec,
    /// The base scenario or procedure.
    pub base: Base,
    /// The run table.
    pub plan: Plan,
    vehicle: VehicleSlot,
}

/// A base vehicle, compiled on first use (or the reason it cannot be).
type VehicleSlot = OnceLock<Result<Vehicle, String>>;

/// One run, checked and ready.
#[derive(Debug, Clone)]
pub struct PreparedRun {
    /// Run index.
    pub run: u64,
    /// Its axis values.
    pub values: Vec<AxisValue>,
    input: RunInput,
}

/// What a finished run gave.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Run index.
    pub run: u64,
    /// Its axis values.
    pub values: Vec<AxisValue>,
    /// The metrics, in the sweep's order (empty if the run failed).
    pub metrics: Vec<MetricValue>,
    /// What the run warned of (values outside their plausible range,
    /// conditions the validity monitor counted), each on one line.
    pub warnings: Vec<String>,
    /// `Ok` or the error message (one line).
    pub status: Result<(), String>,
    /// The trace, when asked for.
    pub trace: Option<Trace>,
}

impl RunRecord {
    /// The `warnings` cell: each warning on one line, joined by
    /// [`crate::results::WARNING_SEPARATOR`]; empty for none.
    pub fn warnings_cell(&self) -> String {
        self.warnings
            .iter()
            .map(|w| one_line(w))
            .collect::<Vec<_>>()
            .join(crate::results::WARNING_SEPARATOR)
    }

    /// The row's `results.csv` fields.
    pub fn fields(&self, metric_count: usize) -> Vec<String> {
        let mut f = Vec::with_capacity(3 + self.values.len() + metric_count);
        f.push(self.run.to_string());
        f.extend(self.values.iter().map(ToString::to_string));
        for j in 0..metric_count {
            f.push(
                self.metrics
                    .get(j)
                    .map(MetricValue::cell)
                    .unwrap_or_default(),
            );
        }
        f.push(self.warnings_cell());
        f.push(match &self.status {
            Ok(()) => "ok".to_string(),
            Err(m) => m.clone(),
        });
        f
    }
}

/// How to run; the default is the whole sweep on every core, into a
/// fresh folder, without traces.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads; 0 = one per core.
    pub jobs: usize,
    /// Which share of the runs.
    pub shard: Shard,
    /// Continue the runs missing from an existing `results.csv`.
    pub resume: bool,
    /// Start afresh in a folder that holds results.
    pub force: bool,
    /// Also write each run's trace to `traces/run-NNNNNN.csv`.
    pub traces: bool,
}

/// What [`Sweep::run_into`] did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The shard.
    pub shard: Shard,
    /// Runs of the shard.
    pub shard_runs: u64,
    /// Runs found in `results.csv` and skipped (`--resume`).
    pub resumed: u64,
    /// Runs done now.
    pub ran: u64,
    /// Rows whose status is an error (all rows of the table).
    pub failed: u64,
    /// Whether the stop flag ended the sweep early.
    pub interrupted: bool,
    /// Worker threads used (`--jobs`, at most the runs to do).
    pub threads: usize,
    /// The final table.
    pub table: ResultsTable,
}

/// The error message of a failed run, on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn describe(values: &[AxisValue], keys: &[String]) -> String {
    keys.iter()
        .zip(values)
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Sweep {
    /// Reads the sweep file and its base scenario and checks every level
    /// of every axis (and the finite bounds of every distribution) against
    /// the scenario's own checks.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        Self::from_spec(SweepSpec::from_file(path)?)
    }

    /// [`Sweep::load`] for a parsed file.
    pub fn from_spec(spec: SweepSpec) -> Result<Self, SweepError> {
        if let Design::LatinHypercube { samples } = spec.design
            && samples > MAX_LHS_SAMPLES
        {
            return Err(SweepError::Spec {
                file: spec.file.clone(),
                line: 1,
                key: "sweep.samples".into(),
                message: format!(
                    "at most {MAX_LHS_SAMPLES} Latin-hypercube samples, found {samples}"
                ),
            });
        }
        let base = match &spec.subject {
            Subject::Scenario(path) => {
                Base::Scenario(Box::new(BaseScenario::load(path).map_err(|e| match e {
                    SweepError::Scenario(m) => SweepError::Scenario(format!(
                        "{}: `sweep.scenario`: the base scenario is invalid: {m}",
                        spec.file
                    )),
                    // A file that cannot be read (missing, a folder,
                    // `/dev/zero`): named with the key that names it.
                    other => {
                        SweepError::Scenario(format!("{}: `sweep.scenario`: {other}", spec.file))
                    }
                })?))
            }
            Subject::Procedure(p) => Base::Procedure(Box::new(BaseProcedure::load(p, &spec.file)?)),
        };
        // A controller's key on a sweep whose runs never use that
        // controller would give columns that change nothing.
        if let Base::Procedure(b) = &base
            && !spec
                .axes
                .iter()
                .any(|a| a.key == crate::procedure::CONTROL_KEY)
        {
            for axis in &spec.axes {
                for (prefix, control) in [
                    ("control.steer.", Control::Steer),
                    ("control.brake.", Control::Brake),
                ] {
                    if axis.key.starts_with(prefix) && b.control != control {
                        return Err(SweepError::Spec {
                            file: spec.file.clone(),
                            line: axis.line,
                            key: axis.key.clone(),
                            message: format!(
                                "sets the {} controller, but every run is control `{}`: set `sweep.control = \"{}\"` or add a `control` axis",
                                control.name(),
                                b.control.name(),
                                control.name()
                            ),
                        });
                    }
                }
            }
        }
        // What only setting the run up checks (a sensor on no vehicle
        // output, a trace column that is no signal), once for the base
        // scenario, so that a typo is an error before any run instead of
        // every run's status.
        if let Base::Scenario(b) = &base {
            check_setup(&b.scenario).map_err(|m| {
                SweepError::Scenario(format!(
                    "{}: `sweep.scenario`: the base scenario is invalid: {m}",
                    spec.file
                ))
            })?;
        }
        for axis in &spec.axes {
            let mut probes: Vec<(String, AxisValue)> = Vec::new();
            match &axis.kind {
                AxisKind::Levels(levels) => {
                    for (i, v) in levels.iter().enumerate() {
                        probes.push((
                            format!("value {} of {} ({v})", i + 1, levels.len()),
                            v.clone(),
                        ));
                    }
                }
                AxisKind::Distribution(d) => {
                    let (lo, hi) = d.bounds();
                    if let Some(lo) = lo {
                        probes.push((
                            format!("the distribution's lower bound ({lo:?})"),
                            AxisValue::Float(lo),
                        ));
                    }
                    if let Some(hi) = hi {
                        probes.push((
                            format!("the distribution's upper bound ({hi:?})"),
                            AxisValue::Float(hi),
                        ));
                    }
                    // A value in the middle checks that the key exists and
                    // takes a number.
                    probes.push((
                        format!("its median ({:?})", d.quantile(0.5)),
                        AxisValue::Float(d.quantile(0.5)),
                    ));
                }
                AxisKind::Seed => probes.push(("a seed (0)".into(), AxisValue::Int(0))),
            }
            for (i, (what, v)) in probes.into_iter().enumerate() {
                let axis_error = |message: String| SweepError::Axis {
                    file: spec.file.clone(),
                    line: axis.line,
                    key: axis.key.clone(),
                    what: what.clone(),
                    message,
                };
                let input = base
                    .input(std::slice::from_ref(axis), std::slice::from_ref(&v))
                    .map_err(axis_error)?;
                // A sensor's key names the sensor: set up the first value's
                // run, as above.
                if i == 0
                    && axis.key.starts_with("sensors.")
                    && let RunInput::Scenario { scenario, .. } = &input
                {
                    check_setup(scenario).map_err(axis_error)?;
                }
            }
        }
        let plan = Plan::new(&spec);
        Ok(Self {
            spec,
            base,
            plan,
            vehicle: OnceLock::new(),
        })
    }

    /// Axis keys, in column order.
    pub fn axis_keys(&self) -> Vec<String> {
        self.spec.axes.iter().map(|a| a.key.clone()).collect()
    }

    /// The `results.csv` header.
    pub fn header(&self) -> Vec<String> {
        header(&self.axis_keys(), &self.spec.metrics)
    }

    /// What identifies this sweep in manifests. For a procedure sweep the
    /// `scenario` entry names the procedure and its base control, hashed.
    pub fn identity(&self) -> SweepIdentity {
        let (scenario, vehicle_file) = match &self.base {
            Base::Scenario(b) => (
                InputFile {
                    path: b.path.display().to_string(),
                    sha256: b.hash.clone(),
                },
                b.vehicle_file.as_ref(),
            ),
            Base::Procedure(b) => {
                let path = format!(
                    "procedure {} (control {})",
                    b.procedure.name(),
                    b.control.name()
                );
                let sha256 = crate::spec::hex(&sha2::Sha256::digest(path.as_bytes()));
                (InputFile { path, sha256 }, b.vehicle_file.as_ref())
            }
        };
        SweepIdentity {
            bondsim_version: VERSION.to_string(),
            sweep: InputFile {
                path: self.spec.file.clone(),
                sha256: self.spec.hash.clone(),
            },
            scenario,
            vehicle: vehicle_file.map(|(p, h)| InputFile {
                path: p.display().to_string(),
                sha256: h.clone(),
            }),
            runs: self.spec.runs,
            axes: self.axis_keys(),
            metrics: self.spec.metrics.clone(),
        }
    }

    /// The design as written in the manifest.
    pub fn design_name(&self) -> String {
        match self.spec.design {
            Design::Factorial => "factorial".into(),
            Design::Random { samples } => format!("random, {samples} samples"),
            Design::LatinHypercube { samples } => format!("latin_hypercube, {samples} samples"),
        }
    }

    /// Name, unit and meaning of every metric this sweep can record: those
    /// of `metrics` for a scenario sweep, the procedure's for a procedure
    /// sweep (which runs the procedure once on the base vehicle).
    pub fn metric_list(
        &self,
        metrics: &dyn MetricSet,
    ) -> Result<Vec<(String, String, String)>, SweepError> {
        match &self.base {
            Base::Scenario(_) => Ok(metrics.list()),
            Base::Procedure(b) => b
                .catalogue()
                .map(|list| {
                    list.iter()
                        .map(|m| (m.name.clone(), m.unit.clone(), m.description.clone()))
                        .collect()
                })
                .map_err(|message| SweepError::Spec {
                    file: self.spec.file.clone(),
                    line: 1,
                    key: "sweep.procedure".into(),
                    message,
                }),
        }
    }

    /// Checks that every metric name is known: to `metrics` for a scenario
    /// sweep, to the procedure's report for a procedure sweep.
    pub fn check_metrics(&self, metrics: &dyn MetricSet) -> Result<(), SweepError> {
        for (i, (name, line)) in self
            .spec
            .metrics
            .iter()
            .zip(&self.spec.metric_lines)
            .enumerate()
        {
            let known = match &self.base {
                Base::Scenario(_) => metrics.check(name),
                Base::Procedure(b) => b.check(name),
            };
            known.map_err(|message| SweepError::Spec {
                file: self.spec.file.clone(),
                line: *line,
                key: format!("sweep.metrics[{}]", i + 1),
                message,
            })?;
        }
        Ok(())
    }

    /// Builds and checks the scenario of each of `runs` (in parallel on
    /// the current pool); the first invalid run is an error naming the
    /// axis, the run and its values.
    pub fn prepare(
        &self,
        runs: &[u64],
        metrics: &dyn MetricSet,
    ) -> Result<Vec<PreparedRun>, SweepError> {
        let keys = self.axis_keys();
        let mut extra: Vec<String> = Vec::new();
        if let Base::Scenario(_) = self.base {
            for m in &self.spec.metrics {
                for c in metrics.columns(m) {
                    if !extra.contains(&c) {
                        extra.push(c);
                    }
                }
            }
        }
        let prepared: Vec<Result<PreparedRun, SweepError>> = runs
            .par_iter()
            .map(|&run| {
                let values = self.plan.values(run);
                let mut input = self
                    .base
                    .input(&self.spec.axes, &values)
                    .map_err(|message| {
                        // Blame the axis whose key the message names.
                        let axis = self
                            .spec
                            .axes
                            .iter()
                            .find(|a| message.contains(&format!("`{}`", a.key)))
                            .or(self.spec.axes.first());
                        SweepError::Axis {
                            file: self.spec.file.clone(),
                            line: axis.map_or(1, |a| a.line),
                            key: axis.map_or_else(String::new, |a| a.key.clone()),
                            what: format!("run {run} ({})", describe(&values, &keys)),
                            message,
                        }
                    })?;
                if let RunInput::Scenario { scenario, .. } = &mut input {
                    for c in &extra {
                        if !scenario.output.columns.contains(c) {
                            scenario.output.columns.push(c.clone());
                        }
                    }
                }
                Ok(PreparedRun { run, values, input })
            })
            .collect();
        prepared.into_iter().collect()
    }

    /// The base scenario's vehicle, compiled once into `slot` (a worker's
    /// own, see [`Sweep::execute`]) or into the sweep's shared one.
    fn base_vehicle(
        &self,
        base: &BaseScenario,
        slot: Option<&VehicleSlot>,
    ) -> Result<Vehicle, String> {
        slot.unwrap_or(&self.vehicle)
            .get_or_init(|| Vehicle::new(base.params.clone()).map_err(|e| e.to_string()))
            .clone()
    }

    fn simulation(
        &self,
        base: &BaseScenario,
        sc: &Scenario,
        params: &Option<VehicleParams>,
        slot: Option<&VehicleSlot>,
    ) -> Result<Simulation<VehiclePlant>, String> {
        if sc.road.rms_cg_acceleration.is_some() {
            // The road level is calibrated against this run's vehicle.
            return simulation_from_scenario(sc).map_err(|e| e.to_string());
        }
        let vehicle = match params {
            None => self.base_vehicle(base, slot)?,
            Some(params) => Vehicle::new(params.clone()).map_err(|e| e.to_string())?,
        };
        let plant = VehiclePlant::new(vehicle);
        let parts = sc.build(&plant.geometry()).map_err(|e| e.to_string())?;
        let x0 = plant.initial_state(parts.initial_speed);
        // The validity monitor of `bondsim run`: a run that leaves physical
        // bounds fails with the cause, and what it counted is a warning.
        let monitor = Box::new(VehicleMonitor::new(sc.sim.integrator, sc.sim.step));
        from_parts(plant, x0, parts)
            .and_then(|sim| sim.with_monitor(monitor))
            .map_err(|e| e.to_string())
    }

    /// The warnings of a run's input alone: its scenario's values and its
    /// vehicle's parameters outside their plausible range, its controller
    /// settings' (a procedure sweep), each on one line.
    fn input_warnings(&self, input: &RunInput) -> Vec<String> {
        let vehicle = |p: &VehicleParams| -> Vec<String> {
            p.warnings()
                .iter()
                .map(|w| one_line(&w.to_string()))
                .collect()
        };
        // In the order of a finished run's warnings.
        match (&self.base, input) {
            (Base::Scenario(b), RunInput::Scenario { scenario, params }) => {
                let mut out: Vec<String> = scenario
                    .warnings()
                    .iter()
                    .map(ToString::to_string)
                    .collect();
                out.extend(vehicle(params.as_ref().unwrap_or(&b.params)));
                out
            }
            (Base::Procedure(b), RunInput::Procedure { params, gains, .. }) => {
                let mut out = vehicle(params.as_ref().unwrap_or(&b.params));
                if let Some(g) = gains {
                    out.extend(g.warnings.iter().cloned());
                }
                out
            }
            _ => Vec::new(),
        }
    }

    /// Runs one prepared run; never panics (a panic becomes the status).
    pub fn run_one(&self, p: &PreparedRun, metrics: &dyn MetricSet, keep_trace: bool) -> RunRecord {
        self.run_one_on(p, metrics, keep_trace, None)
    }

    /// [`Sweep::run_one`], with the base vehicle compiled into `slot`
    /// (`None`: the sweep's shared one).
    fn run_one_on(
        &self,
        p: &PreparedRun,
        metrics: &dyn MetricSet,
        keep_trace: bool,
        slot: Option<&VehicleSlot>,
    ) -> RunRecord {
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            let (values, trace, warnings) = match (&self.base, &p.input) {
                (Base::Scenario(base), RunInput::Scenario { scenario, params }) => {
                    let mut sim = self.simulation(base, scenario, params, slot)?;
                    let trace = sim.run(|_| {}).map_err(|e| e.to_string())?;
                    let values = metrics.evaluate(&self.spec.metrics, scenario, &trace);
                    (values, Some(trace), run_warnings(scenario, &sim))
                }
                (
                    Base::Procedure(base),
                    RunInput::Procedure {
                        params,
                        control,
                        gains,
                    },
                ) => {
                    let params = params.as_ref().unwrap_or(&base.params);
                    let outcome = base.run(params, *control, gains.as_deref())?;
                    let values = self
                        .spec
                        .metrics
                        .iter()
                        .map(|m| metric_of(&outcome.report, m))
                        .collect();
                    (values, None, self.input_warnings(&p.input))
                }
                _ => unreachable!("a run's input is of its sweep's kind"),
            };
            let values: Vec<MetricValue> = values
                .into_iter()
                .map(|m| match m {
                    MetricValue::Value(v) if !v.is_finite() => {
                        MetricValue::NotApplicable(format!("the value is {v}"))
                    }
                    other => other,
                })
                .collect();
            Ok::<_, String>((values, trace, warnings))
        }));
        let (metrics, status, trace, warnings) = match outcome {
            Ok(Ok((m, t, w))) => (m, Ok(()), t.filter(|_| keep_trace), w),
            // A failed run keeps the warnings known without running it
            // (values outside their plausible range), which often say why.
            Ok(Err(e)) => (
                Vec::new(),
                Err(one_line(&format!("error: {e}"))),
                None,
                self.input_warnings(&p.input),
            ),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown cause".into());
                (
                    Vec::new(),
                    Err(one_line(&format!("error: the run panicked: {msg}"))),
                    None,
                    Vec::new(),
                )
            }
        };
        RunRecord {
            run: p.run,
            values: p.values.clone(),
            metrics,
            warnings,
            status,
            trace,
        }
    }

    /// Runs `prepared` on a pool of `jobs` threads (0: one per core),
    /// calling `done` with each record as it finishes (from the worker
    /// threads). Runs not yet started when `stop` is set are skipped.
    pub fn execute(
        &self,
        prepared: &[PreparedRun],
        jobs: usize,
        metrics: &dyn MetricSet,
        keep_traces: bool,
        stop: &AtomicBool,
        done: &(dyn Fn(RunRecord) + Sync),
    ) -> Result<(), SweepError> {
        // 0 stays rayon's default (one per core); at most MAX_JOBS, and no
        // more than the runs.
        let jobs = if jobs == 0 {
            0
        } else {
            workers(jobs, prepared.len())
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| SweepError::Threads(format!("cannot start {jobs} worker threads: {e}")))?;
        // Each worker compiles the base vehicle for itself (about 2 ms, once)
        // instead of all sharing one. With one shared vehicle, two workers
        // used 1.15-1.25x the CPU time per run of one worker (two separate
        // processes: 1.0-1.06x); with one vehicle per worker, 1.00x. The
        // likely cause is false sharing: the shared model's laws and tapes,
        // read at every stage by every worker, lie in the heap of the
        // worker that compiled them, among buffers it writes at every
        // stage. See docs/performance.md.
        let slots: Vec<VehicleSlot> = (0..pool.current_num_threads())
            .map(|_| OnceLock::new())
            .collect();
        pool.install(|| {
            prepared.par_iter().with_max_len(1).for_each(|p| {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let slot = rayon::current_thread_index().and_then(|i| slots.get(i));
                done(self.run_one_on(p, metrics, keep_traces, slot));
            });
        });
        Ok(())
    }

    /// The whole sweep into folder `dir`: checks everything, runs the
    /// shard's missing runs, writes `results.csv` (sorted) and
    /// `manifest.json`. `progress(done, total)` is called after each run.
    pub fn run_into(
        &self,
        dir: &Path,
        options: &RunOptions,
        metrics: &dyn MetricSet,
        stop: &AtomicBool,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<SweepReport, SweepError> {
        if options.traces && matches!(self.base, Base::Procedure(_)) {
            return Err(SweepError::Spec {
                file: self.spec.file.clone(),
                line: 1,
                key: "sweep.procedure".into(),
                message: "--traces: a procedure run is a whole series of test runs and keeps no trace; run `bondsim test` on a run's vehicle for its traces and figures".into(),
            });
        }
        self.check_metrics(metrics)?;
        let shard = options.shard;
        let results = dir.join(RESULTS_FILE);
        let header = self.header();
        check_dir(dir, options)?;

        // What is there already.
        let mut have: BTreeSet<u64> = BTreeSet::new();
        let mut resumed: Option<ResultsTable> = None;
        let identity = self.identity();
        let different = |old: &Manifest| SweepError::Results {
            path: dir.join(MANIFEST_FILE).display().to_string(),
            message: format!(
                "these results are of a different sweep: {} (the folder's first, this run's second); use --force to start afresh",
                crate::merge::difference(&old.sweep, &identity)
            ),
        };
        // An empty table (a task stopped before writing its header) holds
        // no runs: as if absent. A folder with a table, or with only the
        // manifest (a task stopped before its first row), must be this
        // sweep's.
        let empty_table = std::fs::metadata(&results).is_ok_and(|m| m.is_file() && m.len() == 0);
        let old = if options.resume && (results.exists() || dir.join(MANIFEST_FILE).is_file()) {
            let old = Manifest::read(dir)?;
            if old.sweep != identity {
                return Err(different(&old));
            }
            Some(old)
        } else {
            None
        };
        if let Some(old) = old.filter(|_| results.exists() && !empty_table) {
            if old.traces != options.traces {
                return Err(SweepError::Results {
                    path: dir.join(MANIFEST_FILE).display().to_string(),
                    message: if old.traces {
                        "the runs already done kept their traces (--traces): resume with --traces too, or --force to start afresh".into()
                    } else {
                        "the runs already done kept no traces: resume without --traces (then `bondsim run` a row's scenario for its trace), or --force to start afresh".into()
                    },
                });
            }
            if old.shard != shard.to_string() {
                return Err(SweepError::Results {
                    path: dir.join(MANIFEST_FILE).display().to_string(),
                    message: format!("these results are of shard {}, not {shard}", old.shard),
                });
            }
            let table = ResultsTable::read(&results)?;
            if table.header != header {
                return Err(SweepError::Header {
                    path: results.display().to_string(),
                    found: table.header,
                    expected: header,
                    against: None,
                });
            }
            for &run in table.rows.keys() {
                if run >= self.spec.runs || !shard.contains(run) {
                    return Err(SweepError::Results {
                        path: results.display().to_string(),
                        message: format!("run {run} is not a run of shard {shard} of this sweep"),
                    });
                }
            }
            // A kept row's axis values are the sweep's for its run (they
            // depend on the seed and the run only): an edited row or one
            // from another sweep is refused, not kept.
            for (&run, row) in &table.rows {
                let values = self.plan.values(run);
                for (j, (axis, v)) in self.spec.axes.iter().zip(&values).enumerate() {
                    let cell = row.get(1 + j).map_or("", String::as_str);
                    if cell != v.to_string() {
                        return Err(SweepError::Results {
                            path: results.display().to_string(),
                            message: format!(
                                "run {run}'s `{}` is {cell} here, but this sweep gives run {run} {v}: the row was edited or is another sweep's; remove it or use --force",
                                axis.key
                            ),
                        });
                    }
                }
            }
            have = table.rows.keys().copied().collect();
            resumed = Some(table);
        }

        // The runs to do, a chunk at a time: a sweep of 1e8 runs is never
        // held in memory at once (its prepared runs would take 40 GB).
        let todo = || shard.runs(self.spec.runs).filter(|r| !have.contains(r));
        let chunks = || chunked(todo(), PREPARE_CHUNK);
        let shard_runs = shard.runs(self.spec.runs).count() as u64;
        let todo_count = (shard_runs - have.len() as u64) as usize;
        // Never more threads than runs to do (a thread per run of a small
        // sweep costs its start-up and stack for nothing), nor than
        // MAX_JOBS.
        let jobs = workers(
            if options.jobs == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                options.jobs
            },
            todo_count,
        );
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| SweepError::Threads(format!("cannot start {jobs} worker threads: {e}")))?;
        // Every run is checked before the first starts (an invalid one is
        // an error naming it). The first chunk's prepared runs (all of a
        // sweep of up to PREPARE_CHUNK runs) are kept; later chunks are
        // made again below (about 10 us a run, against milliseconds to run
        // it). Ctrl-C stops the checking too.
        let mut first: Option<Vec<PreparedRun>> = None;
        for chunk in chunks() {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let prepared = pool.install(|| self.prepare(&chunk, metrics))?;
            first.get_or_insert(prepared);
        }

        // Everything is checked: only now touch the folder.
        clear_dir(dir, options)?;
        match &resumed {
            // Rewrite without a torn last line before appending.
            Some(table) => table.write_atomic(&results)?,
            None if results.exists() => std::fs::remove_file(&results)
                .map_err(|e| SweepError::io(&results, "cannot remove", e))?,
            None => {}
        }

        let traces_dir = dir.join("traces");
        if options.traces {
            std::fs::create_dir_all(&traces_dir)
                .map_err(|e| SweepError::io(&traces_dir, "cannot create", e))?;
        }
        let units: BTreeMap<String, String> = self
            .metric_list(metrics)?
            .into_iter()
            .filter(|(name, _, _)| self.spec.metrics.contains(name))
            .map(|(name, unit, _)| (name, unit))
            .collect();
        self.write_manifest(
            dir,
            shard,
            (shard_runs, have.len() as u64, 0, false),
            &units,
            options.traces,
        )?;
        let appender = Mutex::new(RowAppender::open(&results, &header)?);
        let write_error: Mutex<Option<SweepError>> = Mutex::new(None);
        let count = AtomicU64::new(have.len() as u64);
        let m = self.spec.metrics.len();
        let done = |rec: RunRecord| {
            let mut result = Ok(());
            if let Some(trace) = &rec.trace {
                let path = trace_path(&traces_dir, rec.run);
                result = trace
                    .write_csv_file(&path)
                    .map_err(|e| SweepError::Results {
                        path: path.display().to_string(),
                        message: e.to_string(),
                    });
            }
            if result.is_ok() {
                result = appender
                    .lock()
                    .map_err(|_| {
                        SweepError::Threads(
                            "a worker thread failed while writing results.csv".into(),
                        )
                    })
                    .and_then(|mut a| a.append(&rec.fields(m)));
            }
            if let Err(e) = result {
                // Stop at the first write error: the disk is full or gone.
                stop.store(true, Ordering::Relaxed);
                if let Ok(mut slot) = write_error.lock() {
                    slot.get_or_insert(e);
                }
                return;
            }
            let n = count.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n, shard_runs);
        };
        for chunk in chunks() {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let prepared = match first.take() {
                Some(p) => p,
                None => pool.install(|| self.prepare(&chunk, metrics))?,
            };
            self.execute(&prepared, jobs, metrics, options.traces, stop, &done)?;
        }
        drop(appender);
        if let Some(e) = write_error.into_inner().ok().flatten() {
            return Err(e);
        }

        let table = ResultsTable::read(&results)?;
        table.write_atomic(&results)?;
        let status = table.header.len() - 1;
        let failed = table.rows.values().filter(|r| r[status] != "ok").count() as u64;
        let completed = table.rows.len() as u64;
        self.write_manifest(
            dir,
            shard,
            (shard_runs, completed, failed, completed == shard_runs),
            &units,
            options.traces,
        )?;
        Ok(SweepReport {
            shard,
            shard_runs,
            resumed: have.len() as u64,
            ran: completed - have.len() as u64,
            failed,
            interrupted: completed < shard_runs,
            threads: jobs,
            table,
        })
    }

    /// `counts`: runs of the shard, runs done, runs failed, complete.
    fn write_manifest(
        &self,
        dir: &Path,
        shard: Shard,
        counts: (u64, u64, u64, bool),
        units: &BTreeMap<String, String>,
        traces: bool,
    ) -> Result<(), SweepError> {
        let (shard_runs, completed, failed, complete) = counts;
        Manifest {
            sweep: self.identity(),
            design: self.design_name(),
            seed: self.spec.seed,
            shard: shard.to_string(),
            shard_runs,
            completed,
            failed,
            complete,
            traces,
            merged_from: Vec::new(),
            units: units.clone(),
        }
        .write(dir)
    }
}

/// `traces/run-NNNNNN.csv`.
pub fn trace_path(dir: &Path, run: u64) -> PathBuf {
    dir.join(format!("run-{run:06}.csv"))
}

/// Checks that `dir` can take the sweep, without changing anything: a
/// folder holding files needs `--force` or (with results) `--resume`.
fn check_dir(dir: &Path, options: &RunOptions) -> Result<(), SweepError> {
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::Results {
            path: dir.display().to_string(),
            message: "exists and is not a folder".into(),
        });
    }
    if !dir.exists() {
        return Ok(());
    }
    let non_empty = std::fs::read_dir(dir)
        .map_err(|e| SweepError::io(dir, "cannot read", e))?
        .next()
        .is_some();
    if !non_empty || options.force {
        return Ok(());
    }
    if options.resume {
        // A table, or a task stopped before its first row (its manifest
        // written, the table not yet): both resume.
        if dir.join(RESULTS_FILE).exists() || dir.join(MANIFEST_FILE).is_file() {
            return Ok(());
        }
        return Err(SweepError::Results {
            path: dir.display().to_string(),
            message: "--resume: no results.csv and no manifest.json of a sweep here to resume (this folder holds other files)".into(),
        });
    }
    Err(SweepError::Results {
        path: dir.display().to_string(),
        message: "the output folder is not empty; pass --resume to continue its sweep or --force to start afresh".into(),
    })
}

/// Creates `dir` if needed; with `--force`, removes the previous sweep's
/// files (results, manifest, summary, figures, traces), nothing else.
fn clear_dir(dir: &Path, options: &RunOptions) -> Result<(), SweepError> {
    if !dir.exists() {
        return std::fs::create_dir_all(dir).map_err(|e| SweepError::io(dir, "cannot create", e));
    }
    if !options.force {
        return Ok(());
    }
    for name in [RESULTS_FILE, MANIFEST_FILE, "summary.md"] {
        let p = dir.join(name);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| SweepError::io(&p, "cannot remove", e))?;
        }
    }
    for name in ["traces", "figures"] {
        let p = dir.join(name);
        if p.is_dir() {
            std::fs::remove_dir_all(&p).map_err(|e| SweepError::io(&p, "cannot remove", e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_every_run_once_in_order() {
        let shard = Shard::new(1, 3, "1/3").unwrap();
        let have: BTreeSet<u64> = [4, 10].into_iter().collect();
        let todo: Vec<u64> = shard.runs(40).filter(|r| !have.contains(r)).collect();
        for size in [1, 2, 5, 100] {
            let chunks: Vec<Vec<u64>> =
                chunked(shard.runs(40).filter(|r| !have.contains(r)), size).collect();
            assert!(chunks.iter().all(|c| !c.is_empty() && c.len() <= size));
            assert_eq!(chunks.concat(), todo, "size {size}");
        }
        assert_eq!(chunked(std::iter::empty(), 4).count(), 0);
    }
}
