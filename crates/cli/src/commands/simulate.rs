//! `bondsim simulate MODEL.toml`: any bond-graph model file, simulated.
//!
//! The model's inputs are driven by sources (constants from `--input`, or
//! any source of a run file), its states start from `--init` values (zero
//! otherwise). Writes `trace.csv` (`t`, the states, the outputs, then the
//! energy columns `H`, `dH_dt`, `P_sources`, `P_dissipated`,
//! `power_residual`), the units in `trace.json`, `signals.png` (the chosen
//! signals, one panel each), `energy.png` (stored energy and the
//! power-balance residual) and `manifest.json`.

use std::io::Write;
use std::path::{Path, PathBuf};

use bondsim_engine::ModelFile;
use bondsim_sim::ode::IntegratorKind;
use bondsim_sim::run_file::{RunFileError, RunSpec};
use bondsim_sim::source::Source;
use bondsim_sim::trace::Trace;
use clap::Args;
use thiserror::Error;

use super::run::{RunError, progress_bar, write_trace, write_trace_units};
use crate::error::CliError;
use crate::output_dir::OutputDir;
use crate::plot::{self, Chart, Series};

/// Arguments of `bondsim simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The model file (TOML; see examples/*.toml and docs/model-format.md).
    pub model: PathBuf,
    /// Output folder (default: `out/<model file stem>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the results of an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
    /// A run file: input sources, initial states, tolerances, trace columns
    /// and plotted signals (docs/model-format.md, "Run files"). Flags given
    /// as well override it.
    #[arg(long = "run", value_name = "RUN.toml")]
    pub run_file: Option<PathBuf>,
    /// Simulated time [s] (default 10, or the run file's).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Integration method (default dopri5, or the run file's).
    #[arg(long, value_parser = ["rk4", "dopri5", "implicit"])]
    pub integrator: Option<String>,
    /// RK4 step, or first trial step of the adaptive methods [s] (default 1e-3).
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Time between trace rows [s] (default 0.01).
    #[arg(long, value_name = "S")]
    pub interval: Option<f64>,
    /// A constant input, NAME=VALUE in the input's unit; repeatable.
    /// Inputs not given (here or in the run file) are 0.
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub inputs: Vec<String>,
    /// An initial state, STATE=VALUE in the state's unit (e.g. `C.q=0.001`);
    /// repeatable. States not given start at 0.
    #[arg(long = "init", value_name = "STATE=VALUE")]
    pub inits: Vec<String>,
    /// Image format of the figures.
    #[arg(long, value_enum, default_value_t = plot::Format::Png)]
    pub figures: plot::Format,
}

/// Why `bondsim simulate` failed.
#[derive(Debug, Error)]
pub enum SimulateError {
    /// The run file, or a flag, is invalid; the message names the file (or
    /// the flag), the key and what was expected.
    #[error(transparent)]
    RunFile(#[from] RunFileError),
    /// A `NAME=VALUE` flag is malformed.
    #[error("{flag} `{value}`: expected {expected}")]
    Flag {
        /// The flag (`--input`, `--init`, `--duration`, ...).
        flag: &'static str,
        /// What was given.
        value: String,
        /// What a valid value looks like.
        expected: &'static str,
    },
    /// A signal chosen for plotting is not in the trace.
    #[error("{origin}: `output.plot`: `{name}` is not a trace column (columns: {available})")]
    PlotSignal {
        /// The run file (or `defaults`).
        origin: String,
        /// The signal.
        name: String,
        /// The trace's columns.
        available: String,
    },
}

/// `NAME=VALUE` with a finite number.
fn name_value(flag: &'static str, s: &str) -> Result<(String, f64), SimulateError> {
    let bad = || SimulateError::Flag {
        flag,
        value: s.to_string(),
        expected: "NAME=VALUE with a finite number, e.g. voltage=12",
    };
    let (name, value) = s.split_once('=').ok_or_else(bad)?;
    let name = name.trim();
    let v: f64 = value.trim().parse().map_err(|_| bad())?;
    if name.is_empty() || !v.is_finite() {
        return Err(bad());
    }
    Ok((name.to_string(), v))
}

fn finite_flag(flag: &'static str, v: f64) -> Result<f64, SimulateError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimulateError::Flag {
            flag,
            value: v.to_string(),
            expected: "a finite number > 0, in s",
        })
    }
}

/// The run settings: the run file's (or the defaults), then the flags.
fn spec(args: &SimulateArgs) -> Result<RunSpec, SimulateError> {
    let mut spec = match &args.run_file {
        Some(p) => RunSpec::from_file(p)?,
        None => RunSpec::default(),
    };
    if let Some(d) = args.duration {
        spec.duration = finite_flag("--duration", d)?;
    }
    if let Some(k) = &args.integrator {
        // clap restricts the value to the three names.
        spec.integrator.kind = IntegratorKind::from_name(k).unwrap_or_default();
    }
    if let Some(h) = args.step {
        spec.integrator.step = finite_flag("--step", h)?;
    }
    if let Some(i) = args.interval {
        spec.interval = finite_flag("--interval", i)?;
        // A tick from the run file that no longer divides the interval
        // would be an error; the flag sets both.
        spec.tick = None;
    }
    for s in &args.inputs {
        let (name, v) = name_value("--input", s)?;
        spec.inputs.insert(name, Source::Constant(v));
    }
    for s in &args.inits {
        let (name, v) = name_value("--init", s)?;
        spec.initial.insert(name, v);
    }
    if args.run_file.is_some()
        && (args.duration.is_some()
            || args.integrator.is_some()
            || args.step.is_some()
            || args.interval.is_some()
            || !args.inputs.is_empty()
            || !args.inits.is_empty())
    {
        spec.origin = format!("{} (with command-line flags)", spec.origin);
    } else if args.run_file.is_none() {
        spec.origin = "command line".into();
    }
    Ok(spec)
}

fn default_out_dir(model: &Path) -> PathBuf {
    let stem = model
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned());
    Path::new("out").join(stem)
}

/// Runs `bondsim simulate`.
pub fn run(args: SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let file = ModelFile::load(&args.model)?;
    let model = file.compile()?;
    let label = file.origin.clone();
    let spec = spec(&args).map_err(CliError::from)?;
    let mut sim = spec
        .simulation(model.clone())
        .map_err(|e| CliError::from(SimulateError::from(e)))?;
    // Default: the outputs the trace has (with `output.columns` written,
    // those of its columns; every column but `t` if it has no output).
    // Before, `columns = ["t", "C.q"]` failed on `output.plot`, a key the
    // file did not write.
    let plot_names: Vec<String> = spec.plot.clone().unwrap_or_else(|| {
        let cols = sim.column_names();
        let outputs: Vec<String> = model
            .outputs()
            .iter()
            .map(|s| s.name.clone())
            .filter(|n| cols.contains(n))
            .collect();
        if outputs.is_empty() {
            cols.iter().filter(|c| *c != "t").cloned().collect()
        } else {
            outputs
        }
    });
    for name in &plot_names {
        if !sim.column_names().contains(name) {
            return Err(SimulateError::PlotSignal {
                origin: spec.origin.clone(),
                name: name.clone(),
                available: sim.column_names().join(", "),
            }
            .into());
        }
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out_dir(&args.model));
    let mut folder = OutputDir::prepare(&dir, args.force).map_err(RunError::from)?;

    let stem = args
        .model
        .file_stem()
        .map_or_else(|| label.clone(), |s| s.to_string_lossy().into_owned());
    let bar = progress_bar(None, &stem, spec.duration);
    let visible = !bar.is_hidden();
    let trace = sim
        .run(|p| {
            if visible {
                bar.set_position((p.t * 1000.0).round() as u64);
            }
        })
        .map_err(|source| {
            // The initial values come from the run file or `--init`: name
            // where, with the key.
            let scenario = match &source {
                bondsim_sim::runner::SimError::NonFiniteStart(e) => match &e.culprit {
                    Some((state, _)) => {
                        format!("{label} (`initial.{state}` from {})", spec.origin)
                    }
                    None => format!("{label} (initial values from {})", spec.origin),
                },
                _ => label.clone(),
            };
            RunError::Simulation {
                scenario,
                source: Box::new(source),
            }
        })?;
    bar.finish_and_clear();

    write_trace(&mut folder, "trace.csv", &trace)?;
    let units: Vec<String> = sim
        .column_units()
        .iter()
        .map(|u| if u.is_empty() { "1".into() } else { u.clone() })
        .collect();
    write_trace_units(&mut folder, "trace.json", &trace, &units)?;
    let unit_of = |name: &str| {
        trace
            .columns()
            .iter()
            .position(|c| c == name)
            .map_or("1", |i| units[i].as_str())
    };
    let ext = args.figures.extension();
    let t = trace.column("t").unwrap_or_default();
    if !plot_names.is_empty() {
        let charts: Vec<Chart> = plot_names
            .iter()
            .map(|n| {
                Chart::new(
                    format!("{n}: {stem}"),
                    "time t [s]",
                    format!("{n} [{}]", unit_of(n)),
                )
                .with(Series::new(n.as_str(), t.clone(), column(&trace, n)))
            })
            .collect();
        let name = format!("signals.{ext}");
        plot::draw_stacked(&folder.path(&name), &charts).map_err(RunError::from)?;
        folder
            .record(&name, "the chosen signals against time")
            .map_err(RunError::from)?;
    }
    let residual = trace.column("power_residual");
    if let (Some(h), Some(r)) = (trace.column("H"), residual.as_ref()) {
        // The residual is rounding noise (1e-15 W and below) for a correct
        // model: draw it in a power of ten that keeps the tick labels short.
        let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let exp = if worst > 0.0 {
            worst.log10().floor() as i32
        } else {
            0
        };
        let scale = 10f64.powi(-exp);
        let scaled: Vec<f64> = r.iter().map(|v| v * scale).collect();
        let unit = if exp == 0 {
            "W".to_string()
        } else {
            format!("1e{exp} W")
        };
        let charts = [
            Chart::new(
                format!("Stored energy: {stem}"),
                "time t [s]",
                "stored energy H [J]",
            )
            .with(Series::new("H", t.clone(), h)),
            Chart::new(
                format!("Power balance: {stem}"),
                "time t [s]",
                format!("dH/dt - P_sources + P_dissipated [{unit}]"),
            )
            .with(Series::new("power-balance residual", t.clone(), scaled)),
        ];
        let name = format!("energy.{ext}");
        plot::draw_stacked(&folder.path(&name), &charts).map_err(RunError::from)?;
        folder
            .record(&name, "stored energy and the power-balance residual")
            .map_err(RunError::from)?;
    }
    let written = folder
        .commit(serde_json::json!({
            "command": "simulate",
            "model": label,
            "run": args.run_file.as_ref().map(|p| p.display().to_string()),
            "duration": spec.duration,
            "integrator": spec.integrator.kind.name(),
        }))
        .map_err(RunError::from)?;

    let stats = sim.integrator_stats();
    writeln!(
        out,
        "model: {label} ({} states, {} inputs, {} outputs)",
        model.state_count(),
        model.inputs().len(),
        model.outputs().len()
    )?;
    writeln!(
        out,
        "simulated {} s with {} ({} steps accepted, {} rejected, {} evaluations); {} trace rows, {} columns",
        spec.duration,
        spec.integrator.kind.name(),
        stats.accepted,
        stats.rejected,
        stats.rhs_evals,
        trace.len(),
        trace.columns().len()
    )?;
    for i in model.inputs() {
        if !spec.inputs.contains_key(&i.name) {
            writeln!(
                out,
                "note: input `{}` is not driven (0 {}); give it with --input {}=VALUE or in the run file",
                i.name, i.unit, i.name
            )?;
        }
    }
    if let Some(r) = residual {
        // `f64::max` skips NaN: before, a residual that was NaN at every
        // row (an energy that overflowed) printed as a balance of 0 W.
        match r.iter().position(|v| !v.is_finite()) {
            Some(i) => writeln!(
                out,
                "power balance: not finite from t = {} s (the stored energy H or a power exceeds the floating-point range; see trace.csv)",
                t.get(i).copied().unwrap_or(f64::NAN)
            )?,
            None => {
                let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                writeln!(
                    out,
                    "power balance: max |dH/dt - P_sources + P_dissipated| = {worst:.3e} W"
                )?;
            }
        }
    }
    if let Some(last) = trace.row(trace.len().saturating_sub(1)) {
        writeln!(out, "at t = {} s:", last[0])?;
        for (c, v) in trace.columns().iter().zip(last).skip(1) {
            writeln!(out, "  {c:<24} {v:>14.6e} {}", unit_of(c))?;
        }
    }
    writeln!(out, "wrote {}: {}", dir.display(), written.join(", "))?;
    Ok(())
}

fn column(trace: &Trace, name: &str) -> Vec<f64> {
    trace.column(name).unwrap_or_default()
}
