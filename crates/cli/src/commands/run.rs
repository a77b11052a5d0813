//! `bondsim run SCENARIO.toml`: one closed-loop run of the vehicle, written
//! as a CSV trace, PNG plots and a summary on stdout. The output-folder,
//! trace and progress helpers here are shared with `bondsim demo`.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use bondsim_drive::course::Passage;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::{RunSetupError, VehiclePlant, simulation_from_scenario};
use bondsim_sim::runner::{Progress, SimError, Simulation};
use bondsim_sim::trace::Trace;
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use thiserror::Error;

use crate::error::CliError;
use crate::output_dir::{OutputDir, OutputError};
use crate::plot::{self, Chart, PlotError, Series};
use crate::summary::{self, G, STEADY_FROM, Summary, SummaryError};

/// Arguments of `bondsim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML; see scenarios/*.toml for examples).
    pub scenario: PathBuf,
    /// Output folder for trace.csv and the plots (default: `out/<scenario file stem>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the results of an earlier run in the output folder (other
    /// files there are kept and listed in manifest.json).
    #[arg(long)]
    pub force: bool,
    /// Image format of the figures.
    #[arg(long, value_enum, default_value_t = plot::Format::Png)]
    pub figures: plot::Format,
}

/// Why `run` or `demo` failed. Every message names the file or folder.
#[derive(Debug, Error)]
pub enum RunError {
    /// The scenario or the vehicle it names is invalid; the message names
    /// the file, the key and, for syntax errors, the line.
    #[error(transparent)]
    Setup(Box<RunSetupError>),
    /// The simulation stopped (integrator failure, non-finite state).
    #[error("{scenario}: the simulation failed: {source}")]
    Simulation {
        /// The scenario.
        scenario: String,
        /// The cause.
        source: Box<SimError>,
    },
    /// A simulation thread of `demo` panicked.
    #[error("{scenario}: the simulation stopped unexpectedly")]
    Panicked {
        /// The scenario.
        scenario: String,
    },
    /// The output folder cannot be used or a file in it not written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The trace lacks what the summary needs.
    #[error(transparent)]
    Summary(#[from] SummaryError),
}

impl From<RunSetupError> for RunError {
    fn from(e: RunSetupError) -> Self {
        RunError::Setup(Box::new(e))
    }
}

/// The default output folder of a scenario file: `out/<file stem>`.
fn default_out_dir(scenario: &Path) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
    Path::new("out").join(stem)
}

/// Runs `bondsim run`, writing the summary to `out`.
///
/// The output folder is checked before the simulation starts and filled
/// atomically (see [`crate::output_dir`]): `trace.csv`, its column units in
/// `trace.json`, the figures, `summary.md`, `summary.json` and
/// `manifest.json`.
pub fn run(args: RunArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let label = args.scenario.display().to_string();
    let stem = args
        .scenario
        .file_stem()
        .map_or_else(|| label.clone(), |s| s.to_string_lossy().into_owned());
    let scenario =
        Scenario::from_file(&args.scenario).map_err(|e| RunError::from(RunSetupError::from(e)))?;
    // Values outside their plausible range (each names the file and
    // line), printed before the run: a run they make fail says "see the
    // warnings".
    let scenario_warnings: Vec<String> = scenario
        .warnings()
        .iter()
        .map(ToString::to_string)
        .collect();
    for w in &scenario_warnings {
        eprintln!("warning: {w}");
    }
    let mut sim = simulation_from_scenario(&scenario).map_err(RunError::from)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(&args.scenario));
    let mut folder = OutputDir::prepare(&dir, args.force).map_err(RunError::from)?;

    // The simulation runs alone: a helper thread preparing the figures'
    // pixel buffers meanwhile (their page faults) made the whole run about
    // 2 ms slower on a two-core machine, the simulation slowing by more
    // than the figures gained (docs/performance.md, issue 9 session 7).
    let bar = progress_bar(None, &stem, sim.config().duration);
    let trace = run_simulation(&mut sim, &label, &bar)?;
    bar.finish_and_clear();

    // The figures and the trace files are written by two threads, each
    // taking the next job of the list: the costliest figures first (the
    // two-panel steering figure, the four brake currents), the trace files
    // last, so the threads finish close together.
    let figures = run_figures(&stem, &trace)?;
    let figure_jobs: Vec<(String, PathBuf, &[Chart])> = figures
        .iter()
        .map(|(stem, charts)| {
            let name = format!("{stem}.{}", args.figures.extension());
            let path = folder.path(&name);
            (name, path, charts.as_slice())
        })
        .collect();
    let units = trace_units(sim.plant(), &trace);
    let units_text = trace_units_json(&trace, &units);
    let mut order: Vec<usize> = (0..figure_jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(figure_cost(figure_jobs[i].2)));
    let jobs: Vec<Option<usize>> = order.into_iter().map(Some).chain([None]).collect();
    let results: Vec<Mutex<Option<Result<(), RunError>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let shared = &folder;
    let work = || {
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            let Some(job) = jobs.get(k) else { break };
            let done = match *job {
                Some(i) => {
                    let (_, path, charts) = &figure_jobs[i];
                    plot::draw_stacked(path, charts).map_err(RunError::from)
                }
                None => write_trace_files(shared, &trace, &units_text),
            };
            if let Ok(mut slot) = results[k].lock() {
                *slot = Some(done);
            }
        }
    };
    std::thread::scope(|scope| {
        let worker = scope.spawn(work);
        work();
        let _ = worker.join();
    });
    // The first failure in job order; a job without a result had its
    // thread stop unexpectedly.
    for slot in results {
        let done = slot.into_inner().ok().flatten().unwrap_or_else(|| {
            Err(RunError::Plot(PlotError {
                path: dir.display().to_string(),
                message: "the figure thread stopped unexpectedly".into(),
            }))
        });
        done?;
    }
    folder
        .record("trace.csv", TRACE_CSV_DESCRIPTION)
        .map_err(RunError::from)?;
    folder
        .record("trace.json", TRACE_UNITS_DESCRIPTION)
        .map_err(RunError::from)?;
    for (name, _, charts) in &figure_jobs {
        folder
            .record(name, charts[0].title.as_str())
            .map_err(RunError::from)?;
    }
    let end = trace
        .column("t")
        .and_then(|t| t.last().copied())
        .unwrap_or(0.0);
    let from = if end > STEADY_FROM {
        STEADY_FROM
    } else {
        0.5 * end
    };
    let mut summary = Summary::from_trace(&stem, &trace, from);
    // The scenario's warnings (printed above), then what the run met.
    summary.warnings = scenario_warnings;
    for w in run_warnings(&sim) {
        eprintln!("warning: {label}: {w}");
        summary.warnings.push(w);
    }
    let course = course_passage(&scenario, &sim, &trace)?;
    let rows = std::slice::from_ref(&summary);
    write_summaries(&mut folder, &format!("bondsim run: {label}"), from, rows)?;
    let mut record = serde_json::json!({
        "command": "run",
        "scenario": label,
        "warnings": summary.warnings,
    });
    if let Some((json, _)) = &course {
        record["course"] = json.clone();
    }
    let written = folder.commit(record).map_err(RunError::from)?;

    writeln!(
        out,
        "scenario: {label} ({} s simulated, {} trace rows, {} columns)",
        sim.config().duration,
        trace.len(),
        trace.columns().len()
    )?;
    writeln!(out, "wrote {}: {}", dir.display(), written.join(", "))?;
    if let Some((_, line)) = &course {
        writeln!(out, "{line}")?;
    }
    writeln!(out)?;
    out.write_all(summary::text_table(rows).as_bytes())?;
    Ok(())
}

/// A run on a standard course (`[driver.path] course`): the cones struck
/// (how many, which), the entry and exit, and the largest distance of the
/// cg from the driver's line, as JSON (for `manifest.json`) and as a line
/// of text; `None` without a course.
fn course_passage(
    scenario: &Scenario,
    sim: &Simulation<VehiclePlant>,
    trace: &Trace,
) -> Result<Option<(serde_json::Value, String)>, RunError> {
    let Some(c) = scenario
        .course(&sim.plant().geometry())
        .map_err(|e| RunError::from(RunSetupError::from(e)))?
    else {
        return Ok(None);
    };
    let col = |n: &str| trace.column(n).unwrap_or_default();
    let (t, x, y, psi) = (col("t"), col("x"), col("y"), col("psi"));
    let p = Passage::judge(&c.layout, &c.line, &c.footprint, &x, &y, &psi);
    let at = |i: Option<usize>| i.and_then(|i| t.get(i).copied());
    let name = c.layout.course.name();
    let cones: Vec<serde_json::Value> = p
        .struck
        .iter()
        .map(|&(k, i)| {
            let cone = &c.layout.cones[k];
            serde_json::json!({"index": k, "section": cone.section, "side": cone.side,
                "x_m": cone.x, "y_m": cone.y, "first_struck_s": t.get(i).copied()})
        })
        .collect();
    let json = serde_json::json!({
        "course": name,
        "vehicle_width_m": c.layout.vehicle_width,
        "entry_line_x_m": c.line.lead_in,
        "entry_s": at(p.entry),
        "exit_s": at(p.exit),
        "cones_struck": p.cones_struck.len(),
        "struck_cones": cones,
        "max_path_error_m": p.max_path_error,
        "missed_lanes": p.missed.iter().map(|m| serde_json::json!({"section": m.section,
            "first_outside_s": t.get(m.sample).copied(), "max_outside_m": m.outside})).collect::<Vec<_>>(),
        "clean": p.clean(),
    });
    let f = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("at {v:.2} s"));
    let which = if p.cones_struck.is_empty() {
        String::new()
    } else {
        let list: Vec<String> = p
            .struck
            .iter()
            .map(|&(k, _)| {
                let cone = &c.layout.cones[k];
                format!("{k} (section {}, {:?})", cone.section, cone.side).to_lowercase()
            })
            .collect();
        format!(": {}", list.join(", "))
    };
    let missed = if p.missed.is_empty() {
        String::new()
    } else {
        let list: Vec<String> = p
            .missed
            .iter()
            .map(|m| format!("lane {} (cg up to {:.2} m outside)", m.section, m.outside))
            .collect();
        format!("; missed {}", list.join(", "))
    };
    let line = format!(
        "course {name}: {} of {} cones struck{which}{missed}; entered {}, left {}; largest distance of the cg from the driver's line {:.3} m",
        p.cones_struck.len(),
        c.layout.cones.len(),
        f(at(p.entry)),
        f(at(p.exit)),
        p.max_path_error
    );
    Ok(Some((json, line)))
}

/// A rough cost of drawing `charts`, to start the costliest figures first:
/// the panels and the points of their series.
fn figure_cost(charts: &[Chart]) -> usize {
    charts
        .iter()
        .map(|c| 20_000 + c.series.iter().map(|s| s.x.len()).sum::<usize>())
        .sum()
}

/// Writes `trace.csv` and `trace.json` (its column units, `units_text`)
/// into `folder` without recording them (from either drawing thread).
fn write_trace_files(folder: &OutputDir, trace: &Trace, units_text: &str) -> Result<(), RunError> {
    folder.create_unrecorded("trace.csv", |w| trace.write_csv(w))?;
    folder.write_unrecorded("trace.json", units_text.as_bytes())?;
    Ok(())
}

/// The warnings of a finished run: vehicle parameters outside their
/// plausible range, then the conditions its validity monitor counted (the
/// scenario's own values outside their range: [`Scenario::warnings`]).
pub fn run_warnings(sim: &Simulation<VehiclePlant>) -> Vec<String> {
    bondsim_drive::vehicle_plant::vehicle_run_warnings(sim)
}

/// Writes `summary.md` and `summary.json` for `rows` (steady-state window
/// from `from` s).
pub fn write_summaries(
    folder: &mut OutputDir,
    title: &str,
    from: f64,
    rows: &[Summary],
) -> Result<(), RunError> {
    let md = summary::markdown(title, rows);
    folder.write("summary.md", "summary table (markdown)", md.as_bytes())?;
    let json = serde_json::json!({
        "steady_from_s": from,
        "g_m_per_s2": G,
        "cases": rows,
    });
    let mut text = serde_json::to_string_pretty(&json).unwrap_or_default();
    text.push('\n');
    folder.write("summary.json", "summary (JSON)", text.as_bytes())?;
    Ok(())
}

/// A progress bar for a run of `duration` simulated seconds, drawn on
/// stderr only when stderr is a terminal; added to `multi` if given.
pub fn progress_bar(multi: Option<&MultiProgress>, label: &str, duration: f64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let len = (duration * 1000.0).round().max(1.0) as u64;
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}%  t = {msg}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(label.to_string());
    match multi {
        Some(m) => m.add(bar),
        None => bar,
    }
}

/// Runs `sim`, advancing `bar` in simulated milliseconds.
pub fn run_simulation(
    sim: &mut Simulation<VehiclePlant>,
    label: &str,
    bar: &ProgressBar,
) -> Result<Trace, RunError> {
    let visible = !bar.is_hidden();
    sim.run(|p: Progress| {
        if visible {
            bar.set_position((p.t * 1000.0).round() as u64);
            bar.set_message(format!("{:.1} s", p.t));
        }
    })
    .map_err(|source| RunError::Simulation {
        scenario: label.to_string(),
        source: Box::new(source),
    })
}

/// The manifest's description of a trace CSV.
const TRACE_CSV_DESCRIPTION: &str = "trace: one row per output sample, SI units";

/// The manifest's description of a trace's units file.
const TRACE_UNITS_DESCRIPTION: &str = "units of the trace columns";

/// Writes `trace` as CSV (header row, SI units) as `name`.
pub fn write_trace(folder: &mut OutputDir, name: &str, trace: &Trace) -> Result<(), RunError> {
    folder
        .create(name, TRACE_CSV_DESCRIPTION, |w| trace.write_csv(w))
        .map_err(RunError::from)
}

/// The unit of trace column `name` of a run of `plant`: the runner's own
/// columns, then the vehicle model's outputs and inputs; `measured_<x>`
/// has the unit of `<x>`. "1" for a dimensionless column.
pub fn column_unit(plant: &VehiclePlant, name: &str) -> String {
    let name = name.strip_prefix("measured_").unwrap_or(name);
    let unit = match name {
        "t" => "s".to_string(),
        "yaw_rate_ref" | "handwheel_rate" => "rad/s".into(),
        "driver_delta" | "handwheel_angle" => "rad".into(),
        _ => {
            let model = plant.vehicle().model();
            model
                .outputs()
                .iter()
                .chain(model.inputs())
                .find(|s| s.name == name)
                .map_or_else(String::new, |s| s.unit.clone())
        }
    };
    if unit.is_empty() { "1".into() } else { unit }
}

/// The unit of every column of `trace`, in order.
pub fn trace_units(plant: &VehiclePlant, trace: &Trace) -> Vec<String> {
    trace
        .columns()
        .iter()
        .map(|c| column_unit(plant, c))
        .collect()
}

/// Writes the sidecar `name` (JSON) giving each column of the trace CSV its
/// unit, so the CSV header can stay plain names.
pub fn write_trace_units(
    folder: &mut OutputDir,
    name: &str,
    trace: &Trace,
    units: &[String],
) -> Result<(), RunError> {
    let text = trace_units_json(trace, units);
    folder
        .write(name, TRACE_UNITS_DESCRIPTION, text.as_bytes())
        .map_err(RunError::from)
}

/// The text of a trace's units file (see [`write_trace_units`]).
fn trace_units_json(trace: &Trace, units: &[String]) -> String {
    let columns: Vec<_> = trace
        .columns()
        .iter()
        .zip(units)
        .enumerate()
        .map(|(i, (c, u))| serde_json::json!({"index": i, "name": c, "unit": u}))
        .collect();
    let doc = serde_json::json!({
        "rows": trace.len(),
        "columns": columns,
        "note": "SI units; angles in rad; unit \"1\" = dimensionless",
    });
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// The trace column `name`, or an error naming the run.
pub fn column(case: &str, trace: &Trace, name: &str) -> Result<Vec<f64>, RunError> {
    trace.column(name).ok_or_else(|| {
        RunError::Summary(SummaryError::MissingColumn {
            case: case.to_string(),
            column: name.to_string(),
        })
    })
}

/// The figures of one run: file name and the panels stacked in it.
fn run_figures(case: &str, trace: &Trace) -> Result<Vec<(&'static str, Vec<Chart>)>, RunError> {
    let c = |name: &str| column(case, trace, name);
    let scale = |v: Vec<f64>, k: f64| v.into_iter().map(|x| x * k).collect::<Vec<_>>();
    let t = c("t")?;
    let time = "time t [s]";
    let current = "current [A]";

    let yaw = Chart::new(format!("Yaw rate: {case}"), time, "yaw rate r [rad/s]")
        .with(Series::new("yaw rate r", t.clone(), c("yaw_rate")?))
        .with(Series::reference(
            "neutral-steer reference U δ / L",
            t.clone(),
            c("yaw_rate_ref")?,
        ));
    let ay = Chart::new(
        format!("Lateral acceleration: {case}"),
        time,
        "lateral acceleration a_y [g]",
    )
    .with(Series::new("a_y", t.clone(), scale(c("ay")?, 1.0 / G)));
    let deg = 180.0 / std::f64::consts::PI;
    let steer_angle = Chart::new(
        format!("Road-wheel steer angle: {case}"),
        time,
        "steer angle δ [deg]",
    )
    .with(Series::new(
        "steer angle δ",
        t.clone(),
        scale(c("delta")?, deg),
    ))
    .with(Series::reference(
        "driver's command (steering gear × hand-wheel angle)",
        t.clone(),
        scale(c("driver_delta")?, deg),
    ));
    let steer_current =
        Chart::new(format!("Steering-motor current: {case}"), time, current).with(Series::new(
            "steering-motor current",
            t.clone(),
            c("steer_motor_current")?,
        ));
    let mut brakes = Chart::new(format!("Brake-motor currents: {case}"), time, current);
    for (corner, label) in [
        ("fl", "front left"),
        ("fr", "front right"),
        ("rl", "rear left"),
        ("rr", "rear right"),
    ] {
        brakes = brakes.with(Series::new(
            label,
            t.clone(),
            c(&format!("brake_current_{corner}"))?,
        ));
    }
    let speed = Chart::new(
        format!("Forward speed: {case}"),
        time,
        "forward speed u [m/s]",
    )
    .with(Series::new("u", t.clone(), c("u")?));
    let mut path = Chart::new(
        format!("Trajectory of the centre of gravity: {case}"),
        "x [m]",
        "y [m]",
    )
    .with(Series::new("cg path", c("x")?, c("y")?));
    path.equal_aspect = true;

    Ok(vec![
        ("yaw_rate", vec![yaw]),
        ("lateral_acceleration", vec![ay]),
        ("steering", vec![steer_angle, steer_current]),
        ("brake_currents", vec![brakes]),
        ("speed", vec![speed]),
        ("trajectory", vec![path]),
    ])
}
