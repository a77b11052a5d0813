//! Run files: how to simulate a bond-graph model (`bondsim simulate
//! MODEL.toml --run RUN.toml`).
//!
//! ```toml
//! [sim]
//! duration = 3.0          # s, default 10
//! integrator = "dopri5"   # "rk4", "dopri5" (default) or "implicit"
//! step = 1e-3             # s: RK4 step, or first trial step of the adaptive methods
//! rtol = 1e-8             # adaptive methods, default 1e-6
//! atol = 1e-10            # adaptive methods, default 1e-8
//! max_step = 0.01         # s, adaptive methods, default none
//! tick = 0.01             # s: where integration is restarted; default output.interval
//!
//! [initial]               # state = value in the state's unit; unnamed states start at 0
//! "C.q" = 0.0
//!
//! [inputs]                # input = source; undriven inputs are 0
//! voltage = 12.0          # a constant
//! force = { kind = "step", at = 0.5, before = 0.0, after = 100.0 }
//! speed = { kind = "ramp", start = 0.0, duration = 2.0, from = 0.0, to = 10.0 }
//! torque = { kind = "sine", amplitude = 1.0, frequency = 2.0, phase = 0.0, offset = 0.0, start = 0.0 }
//! road = { kind = "table", file = "road.csv", column = "v", time_column = "t" }
//!
//! [output]
//! interval = 0.01         # s between trace rows, default 0.01
//! columns = ["t", "i"]    # default: t, states, outputs, H, dH_dt, P_sources, P_dissipated, power_residual
//! plot = ["i", "v_C"]     # signals drawn in signals.png; default: the outputs
//! ```
//!
//! A table file is read relative to the run file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use bondsim_engine::Model;
use bondsim_ode::{IntegratorKind, IntegratorSettings};
use serde::Deserialize;
use thiserror::Error;

use crate::controller::Controller;
use crate::feed::Feed;
use crate::model_plant::{ENERGY_COLUMNS, ModelPlant};
use crate::runner::{OutputSpec, SensorSuite, SimConfig, SimError, Simulation};
use crate::source::{Source, Sources};
use crate::table::{Table, TableError};

/// Why a run file could not be read or applied to a model.
#[derive(Debug, Error)]
pub enum RunFileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        message: String,
    },
    /// TOML syntax, an unknown key or a value of the wrong type; the message
    /// gives the line, column and key.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value out of range, or a name the model does not have.
    #[error("{file}: `{key}`: expected {expected}, found {found}")]
    Invalid {
        /// The file (or `command line`).
        file: String,
        /// Dotted key, e.g. `inputs.voltage.at`.
        key: String,
        /// What a valid value looks like.
        expected: String,
        /// What was found.
        found: String,
    },
    /// An input table could not be read.
    #[error("{origin}: {source}")]
    Table {
        /// The run file and key naming the table.
        origin: String,
        /// The cause (file, row, column).
        source: TableError,
    },
    /// The closed loop could not be set up.
    #[error("{origin}: {source}")]
    Sim {
        /// The run file (or `command line`).
        origin: String,
        /// The cause.
        source: Box<SimError>,
    },
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    sim: RawSim,
    #[serde(default)]
    initial: BTreeMap<String, f64>,
    #[serde(default)]
    inputs: toml::Table,
    #[serde(default)]
    output: RawOutput,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSim {
    duration: Option<f64>,
    integrator: Option<String>,
    step: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_step: Option<f64>,
    max_steps: Option<usize>,
    tick: Option<f64>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    interval: Option<f64>,
    columns: Option<Vec<String>>,
    plot: Option<Vec<String>>,
}

/// Everything a run of a model needs besides the model: the settings of a
/// run file (or their defaults), to which command-line flags may be applied
/// before [`RunSpec::simulation`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Simulated time \[s\]. Default 10.
    pub duration: f64,
    /// Integration method and settings. Default: Dormand-Prince 5(4),
    /// `rtol` 1e-6, `atol` 1e-8, first step 1e-3 s.
    pub integrator: IntegratorSettings,
    /// Restart interval of the integration \[s\]; default: the output
    /// interval. Source breakpoints are honoured regardless.
    pub tick: Option<f64>,
    /// Seed (reserved for noisy sensors). Default 0.
    pub seed: u64,
    /// Time between trace rows \[s\]. Default 0.01.
    pub interval: f64,
    /// Trace columns; `None`: [`RunSpec::default_columns`].
    pub columns: Option<Vec<String>>,
    /// Signals to plot; `None`: the model's outputs.
    pub plot: Option<Vec<String>>,
    /// Initial values by state name; other states start at 0.
    pub initial: BTreeMap<String, f64>,
    /// Sources by input name; other inputs are 0.
    pub inputs: BTreeMap<String, Source>,
    /// Where the settings came from, for messages (a file, or `defaults`).
    pub origin: String,
}

impl Default for RunSpec {
    fn default() -> Self {
        Self {
            duration: 10.0,
            integrator: IntegratorSettings {
                kind: IntegratorKind::Dopri5,
                ..IntegratorSettings::default()
            },
            tick: None,
            seed: 0,
            interval: 0.01,
            columns: None,
            plot: None,
            initial: BTreeMap::new(),
            inputs: BTreeMap::new(),
            origin: "defaults".into(),
        }
    }
}

impl RunSpec {
    /// Reads a run file.
    pub fn from_file(path: &Path) -> Result<Self, RunFileError> {
        let file = path.display().to_string();
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| RunFileError::Io {
                    file: file.clone(),
                    message: e.reason(),
                })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse_str(&text, &file, &dir)
    }

    /// Parses run-file text; `file` names it in errors, `dir` is where table
    /// files are looked for.
    pub fn parse_str(text: &str, file: &str, dir: &Path) -> Result<Self, RunFileError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| RunFileError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let d = RunSpec::default();
        let invalid = |key: &str, expected: &str, found: String| RunFileError::Invalid {
            file: file.to_string(),
            key: key.to_string(),
            expected: expected.to_string(),
            found,
        };
        let kind = match raw.sim.integrator.as_deref() {
            None => d.integrator.kind,
            Some(name) => IntegratorKind::from_name(name).ok_or_else(|| {
                invalid(
                    "sim.integrator",
                    "one of \"rk4\", \"dopri5\", \"implicit\"",
                    format!("\"{name}\""),
                )
            })?,
        };
        let mut inputs = BTreeMap::new();
        for (name, value) in &raw.inputs {
            let key = format!("inputs.{name}");
            let src = source_from_toml(value, &key, file, dir)?;
            inputs.insert(name.clone(), src);
        }
        let spec = RunSpec {
            duration: raw.sim.duration.unwrap_or(d.duration),
            integrator: IntegratorSettings {
                kind,
                step: raw.sim.step.unwrap_or(d.integrator.step),
                rtol: raw.sim.rtol.unwrap_or(d.integrator.rtol),
                atol: raw.sim.atol.unwrap_or(d.integrator.atol),
                max_step: raw.sim.max_step.unwrap_or(d.integrator.max_step),
                max_steps: raw.sim.max_steps.unwrap_or(d.integrator.max_steps),
            },
            tick: raw.sim.tick,
            seed: raw.sim.seed.unwrap_or(0),
            interval: raw.output.interval.unwrap_or(d.interval),
            columns: raw.output.columns,
            plot: raw.output.plot,
            initial: raw.initial,
            inputs,
            origin: file.to_string(),
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Checks the settings that do not depend on the model.
    pub fn validate(&self) -> Result<(), RunFileError> {
        let invalid = |key: &str, expected: &str, found: String| RunFileError::Invalid {
            file: self.origin.clone(),
            key: key.to_string(),
            expected: expected.to_string(),
            found,
        };
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid(
                "sim.duration",
                "a finite number > 0, in s",
                self.duration.to_string(),
            ));
        }
        if let Err(e) = self.integrator.validate() {
            return Err(invalid(&format!("sim.{}", e.key), e.expected, e.found));
        }
        if !(self.interval.is_finite() && self.interval > 0.0) {
            return Err(invalid(
                "output.interval",
                "a finite number > 0, in s",
                self.interval.to_string(),
            ));
        }
        if let Some(tick) = self.tick
            && !(tick.is_finite() && tick > 0.0)
        {
            return Err(invalid(
                "sim.tick",
                "a finite number > 0, in s",
                tick.to_string(),
            ));
        }
        for (name, v) in &self.initial {
            if !v.is_finite() {
                return Err(invalid(
                    &format!("initial.{name}"),
                    "a finite number",
                    v.to_string(),
                ));
            }
        }
        for (name, s) in &self.inputs {
            s.validate()
                .map_err(|e| invalid(&format!("inputs.{name}.{}", e.key), e.expected, e.found))?;
        }
        Ok(())
    }

    /// The default trace columns for `model`: `t`, the states, the outputs
    /// (an output named like a state is that state and is listed once),
    /// then [`ENERGY_COLUMNS`].
    pub fn default_columns(model: &Model) -> Vec<String> {
        let states = model.state_names();
        let mut cols = vec!["t".to_string()];
        cols.extend(states.iter().cloned());
        for o in model.outputs() {
            if !cols.contains(&o.name) {
                cols.push(o.name.clone());
            }
        }
        for e in ENERGY_COLUMNS {
            if !cols.iter().any(|c| c == e) {
                cols.push(e.to_string());
            }
        }
        cols
    }

    /// The closed loop of `model` under these settings: every named state
    /// and input checked against the model.
    pub fn simulation(&self, model: Model) -> Result<Simulation<ModelPlant>, RunFileError> {
        self.validate()?;
        let invalid = |key: String, expected: String, found: String| RunFileError::Invalid {
            file: self.origin.clone(),
            key,
            expected,
            found,
        };
        let names = model.state_names();
        let mut x0 = vec![0.0; names.len()];
        for (name, v) in &self.initial {
            let j = names.iter().position(|n| n == name).ok_or_else(|| {
                invalid(
                    format!("initial.{name}"),
                    format!("a state of the model ({})", list(&names)),
                    format!("`{name}`"),
                )
            })?;
            x0[j] = *v;
        }
        let input_names: Vec<String> = model.inputs().iter().map(|s| s.name.clone()).collect();
        let mut sources = Sources::new();
        for (name, s) in &self.inputs {
            if !input_names.contains(name) {
                return Err(invalid(
                    format!("inputs.{name}"),
                    format!("an input of the model ({})", list(&input_names)),
                    format!("`{name}`"),
                ));
            }
            sources
                .insert(name.clone(), s.clone())
                .map_err(|e| invalid(e.key, e.expected.to_string(), e.found))?;
        }
        // A name given twice is one column (as in scenario files).
        let mut columns: Vec<String> = Vec::new();
        for c in self
            .columns
            .clone()
            .unwrap_or_else(|| Self::default_columns(&model))
        {
            if !columns.contains(&c) {
                columns.push(c);
            }
        }
        let config = SimConfig {
            duration: self.duration,
            tick: self.tick.unwrap_or(self.interval),
            integrator: self.integrator,
            output: OutputSpec {
                interval: self.interval,
                columns,
            },
            seed: self.seed,
        };
        // The size limits, named by the file's keys: a plausible duration
        // with too many ticks is a tick too small (which defaults to the
        // output interval); before, `output.interval = 1e-300` was reported
        // as `duration` = 10.
        crate::runner::check_size(&config, 0).map_err(|e| {
            let key = match e.key.as_str() {
                "duration" if self.duration <= 1e5 => {
                    let (key, value) = match self.tick {
                        Some(t) => ("sim.tick", t),
                        None => ("output.interval", self.interval),
                    };
                    return invalid(
                        key.to_string(),
                        "a control tick of at least sim.duration / 1e8 (the tick defaults to output.interval)".to_string(),
                        crate::error::short_number(value.to_string()),
                    );
                }
                k if k.starts_with("output") => k.to_string(),
                k => format!("sim.{k}"),
            };
            invalid(key, e.expected.to_string(), e.found)
        })?;
        let feeds: Vec<Box<dyn Feed>> = if sources.is_empty() {
            Vec::new()
        } else {
            vec![Box::new(sources)]
        };
        let controllers: Vec<Box<dyn Controller>> = Vec::new();
        Simulation::new(
            ModelPlant::new(model),
            x0,
            config,
            controllers,
            SensorSuite::new(),
            feeds,
        )
        .map_err(|source| RunFileError::Sim {
            origin: self.origin.clone(),
            source: Box::new(source),
        })
    }
}

fn list(names: &[String]) -> String {
    crate::error::list(names)
}

/// A [`Source`] from a run file's `inputs.<name>` value.
fn source_from_toml(
    value: &toml::Value,
    key: &str,
    file: &str,
    dir: &Path,
) -> Result<Source, RunFileError> {
    let invalid = |key: String, expected: &str, found: String| RunFileError::Invalid {
        file: file.to_string(),
        key,
        expected: expected.to_string(),
        found,
    };
    let table = match value {
        toml::Value::Float(v) => return Ok(Source::Constant(*v)),
        toml::Value::Integer(v) => return Ok(Source::Constant(*v as f64)),
        toml::Value::Table(t) => t,
        other => {
            return Err(invalid(
                key.to_string(),
                "a number (a constant) or a table with `kind`",
                other.type_str().to_string(),
            ));
        }
    };
    let kind = match table.get("kind") {
        Some(toml::Value::String(k)) => k.as_str(),
        Some(other) => {
            return Err(invalid(
                format!("{key}.kind"),
                "a string",
                other.type_str().into(),
            ));
        }
        None => {
            return Err(invalid(
                format!("{key}.kind"),
                "one of \"constant\", \"step\", \"ramp\", \"sine\", \"table\"",
                "nothing".into(),
            ));
        }
    };
    let allowed: &[&str] = match kind {
        "constant" => &["kind", "value"],
        "step" => &["kind", "at", "before", "after"],
        "ramp" => &["kind", "start", "duration", "from", "to"],
        "sine" => &["kind", "amplitude", "frequency", "phase", "offset", "start"],
        "table" => &["kind", "file", "column", "time_column"],
        other => {
            return Err(invalid(
                format!("{key}.kind"),
                "one of \"constant\", \"step\", \"ramp\", \"sine\", \"table\"",
                format!("\"{other}\""),
            ));
        }
    };
    if let Some(extra) = table.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(invalid(
            format!("{key}.{extra}"),
            &format!(
                "one of the keys of a `{kind}` source: {}",
                allowed.join(", ")
            ),
            format!("`{extra}`"),
        ));
    }
    let num = |name: &str, default: Option<f64>| -> Result<f64, RunFileError> {
        match table.get(name) {
            Some(toml::Value::Float(v)) => Ok(*v),
            Some(toml::Value::Integer(v)) => Ok(*v as f64),
            Some(other) => Err(invalid(
                format!("{key}.{name}"),
                "a number",
                other.type_str().into(),
            )),
            None => default
                .ok_or_else(|| invalid(format!("{key}.{name}"), "a number", "nothing".into())),
        }
    };
    let text = |name: &str| -> Result<Option<String>, RunFileError> {
        match table.get(name) {
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(other) => Err(invalid(
                format!("{key}.{name}"),
                "a string",
                other.type_str().into(),
            )),
            None => Ok(None),
        }
    };
    let src = match kind {
        "constant" => Source::Constant(num("value", None)?),
        "step" => Source::Step {
            at: num("at", None)?,
            before: num("before", Some(0.0))?,
            after: num("after", None)?,
        },
        "ramp" => Source::Ramp {
            start: num("start", Some(0.0))?,
            duration: num("duration", None)?,
            from: num("from", Some(0.0))?,
            to: num("to", None)?,
        },
        "sine" => Source::Sine {
            amplitude: num("amplitude", None)?,
            frequency: num("frequency", None)?,
            phase: num("phase", Some(0.0))?,
            offset: num("offset", Some(0.0))?,
            start: num("start", Some(0.0))?,
        },
        _ => {
            let Some(rel) = text("file")? else {
                return Err(invalid(
                    format!("{key}.file"),
                    "a CSV file name (relative to the run file)",
                    "nothing".into(),
                ));
            };
            let Some(column) = text("column")? else {
                return Err(invalid(
                    format!("{key}.column"),
                    "the name of the value column in the CSV header",
                    "nothing".into(),
                ));
            };
            let time_column = text("time_column")?;
            let path: PathBuf = dir.join(&rel);
            let tab =
                Table::from_csv_file(&path, time_column.as_deref(), &column).map_err(|source| {
                    RunFileError::Table {
                        origin: format!("{file}: `{key}`"),
                        source,
                    }
                })?;
            Source::Table(tab)
        }
    };
    src.validate()
        .map_err(|e| invalid(format!("{key}.{}", e.key), e.expected, e.found))?;
    Ok(src)
}
