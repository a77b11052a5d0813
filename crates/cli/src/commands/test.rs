//! `bondsim test PROCEDURE`: a standard vehicle-safety test
//! (`bondsim_safety`), written as `report.md`, `report.json` and figures
//! with the criterion instants marked.
//!
//! PROCEDURE is a procedure's name (`fmvss126`, `r140`, ...) or a test
//! file (TOML) naming one:
//!
//! ```toml
//! [test]
//! procedure = "fmvss126"          # required
//! vehicle = "rear_heavy.toml"     # optional, relative to this file
//! control = ["none", "steer"]     # optional; default all three
//!
//! [control.steer]                 # optional: the steering PI's settings,
//! ki = 500.0                      # the keys of a scenario's [control.steer]
//! ```

use std::path::{Path, PathBuf};

use bondsim_drive::controller::{BrakeYawParams, SteerYawParams};
use bondsim_drive::scenario::Scenario;
use bondsim_safety::report::Figure;
use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_vehicle::params::VehicleParams;
use clap::Args;
use serde::Deserialize;
use thiserror::Error;

use crate::error::CliError;
use crate::output_dir::{OutputDir, OutputError};
use crate::plot::{self, Chart, Series, case_color};

/// Arguments of `bondsim test`.
#[derive(Debug, Args)]
pub struct TestArgs {
    /// The procedure (fmvss126, r140, iso3888-1, iso3888-2, iso4138, iso7401) or a test file (TOML).
    pub procedure: String,
    /// Vehicle parameter file (same layout as vehicle/default.toml); default Table 1.
    #[arg(long, value_name = "PARAMS.toml")]
    pub vehicle: Option<PathBuf>,
    /// Control variants to run, side by side (default: none, steer, brake).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub control: Vec<String>,
    /// Output folder (default `out/test-<procedure>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the results of an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
    /// Image format of the figures.
    #[arg(long, value_enum, default_value_t = plot::Format::Png)]
    pub figures: plot::Format,
}

/// Why `bondsim test` failed.
#[derive(Debug, Error)]
pub enum TestError {
    /// The procedure, control, vehicle or test file is invalid.
    #[error(transparent)]
    Safety(#[from] bondsim_safety::SafetyError),
    /// The vehicle file is invalid.
    #[error(transparent)]
    Vehicle(#[from] bondsim_vehicle::params::ParamsError),
    /// A controller setting of the test file is invalid (the message names
    /// the file, the key and its line).
    #[error(transparent)]
    Controls(#[from] bondsim_drive::scenario::ScenarioError),
    /// The test file is invalid.
    #[error("{file}: {message}")]
    File {
        /// The test file.
        file: String,
        /// What is wrong (key, line).
        message: String,
    },
    /// The output folder.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestFile {
    test: TestSection,
    /// `[control.steer]`, `[control.brake]`: checked by
    /// `Scenario::yaw_controls_of`.
    #[serde(default)]
    #[allow(dead_code)]
    control: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestSection {
    procedure: String,
    vehicle: Option<PathBuf>,
    #[serde(default)]
    control: Vec<String>,
}

/// Runs the command.
pub fn run(args: TestArgs, out: &mut dyn std::io::Write) -> Result<(), CliError> {
    run_inner(args, out).map_err(|e| CliError::Test(Box::new(e)))
}

fn run_inner(args: TestArgs, out: &mut dyn std::io::Write) -> Result<(), TestError> {
    let mut gains = (SteerYawParams::default(), BrakeYawParams::default());
    let (name, mut vehicle, mut controls) = if args.procedure.ends_with(".toml") {
        let file = Path::new(&args.procedure);
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(file, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| TestError::File {
                    file: args.procedure.clone(),
                    message: format!("cannot read the test file: {}", e.reason()),
                })?;
        let tf: TestFile = toml::from_str(&text).map_err(|e| TestError::File {
            file: args.procedure.clone(),
            // Each line cut to a readable length: the parser quotes the
            // offending line, which may be megabytes long.
            message: e
                .to_string()
                .trim()
                .lines()
                .map(|l| bondsim_engine::source::short(l).into_owned())
                .collect::<Vec<_>>()
                .join("\n"),
        })?;
        let (steer, brake, warnings) = Scenario::yaw_controls_of(&text, &args.procedure)?;
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        gains = (steer, brake);
        let dir = file.parent().unwrap_or(Path::new("."));
        (
            tf.test.procedure,
            tf.test.vehicle.map(|v| dir.join(v)),
            tf.test.control,
        )
    } else {
        (args.procedure.clone(), None, Vec::new())
    };
    if args.vehicle.is_some() {
        vehicle = args.vehicle.clone();
    }
    if !args.control.is_empty() {
        controls = args.control.clone();
    }
    let procedure = Procedure::from_name(&name)?;
    let controls: Vec<Control> = controls
        .iter()
        .map(|c| Control::from_name(c))
        .collect::<Result<_, _>>()?;
    let (params, label) = match &vehicle {
        Some(p) => (VehicleParams::from_file(p)?, p.display().to_string()),
        None => (
            VehicleParams::default(),
            "Table 1 (vehicle/default.toml)".to_string(),
        ),
    };
    let target = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/test-{}", procedure.name())));
    let mut folder = OutputDir::prepare(&target, args.force)?;
    let mut setup = TestSetup::new(params, controls);
    setup.vehicle_label = label;
    (setup.steer, setup.brake) = gains;
    let report = procedure.run(&setup)?;

    let ext = args.figures.extension();
    for f in &report.figures {
        let file = format!("{}.{ext}", f.file);
        plot::draw(&folder.path(&file), &chart(f))?;
        folder.record(&file, &f.title)?;
    }
    let mut md = report.markdown();
    if ext != "png" {
        md = md.replace(".png)", &format!(".{ext})"));
    }
    folder.write(
        "report.md",
        "the report: verdicts, criteria side by side, runs",
        md.as_bytes(),
    )?;
    let mut json = serde_json::to_string_pretty(&report.json()).unwrap_or_default();
    json.push('\n');
    folder.write(
        "report.json",
        "every measured value and criterion (limit, margin, pass)",
        json.as_bytes(),
    )?;
    let written = folder.commit(serde_json::json!({
        "command": "test",
        "procedure": procedure.name(),
        "vehicle": setup.vehicle_label,
        "controls": setup.controls.iter().map(|c| c.name()).collect::<Vec<_>>(),
    }))?;
    let w = |e: std::io::Error| {
        TestError::Output(OutputError::Write {
            path: "stdout".into(),
            message: e.to_string(),
        })
    };
    writeln!(out, "{}: {}", report.title, report.verdict_sentence()).map_err(w)?;
    for v in &report.variants {
        if let Some(why) = &v.could_not_run {
            writeln!(out, "  {}: could not be run: {why}", v.control.label()).map_err(w)?;
        }
    }
    writeln!(out, "wrote {}: {}", target.display(), written.join(", ")).map_err(w)?;
    Ok(())
}

/// A figure of the report as a chart; each criterion instant is a dashed
/// vertical line over the curves' range, labelled.
fn chart(f: &Figure) -> Chart {
    let mut c = Chart::new(&f.title, &f.x_label, &f.y_label);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, s) in f.series.iter().enumerate() {
        for &v in &s.y {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let colour = case_color(s.group.unwrap_or(k));
        let series = if s.points {
            let p = Series::points(&s.label, s.x.clone(), s.y.clone());
            if s.group.is_some() {
                p.color(colour)
            } else {
                p
            }
        } else if s.label.starts_with("limit") {
            Series::reference(&s.label, s.x.clone(), s.y.clone())
        } else {
            Series::new(&s.label, s.x.clone(), s.y.clone()).color(colour)
        };
        c = c.with(series);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (-1.0, 1.0);
    }
    for m in &f.markers {
        c = c.with(
            Series::reference(
                format!("{} ({})", m.label, bondsim_safety::report::fmt(m.y)),
                vec![m.x, m.x],
                vec![lo, hi],
            )
            .color(case_color(m.group)),
        );
    }
    c
}
