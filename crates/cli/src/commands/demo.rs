//! `bondsim demo`: the demonstration of Margolis & Shim (2001), section 4.
//!
//! Runs the four scenarios shipped in `scenarios/` (embedded in the
//! binary, so it works from any working directory): the car without yaw
//! control, with PI yaw control through the steering motor, with PI yaw
//! control through differential braking in the paper's reading (reference
//! at the initial speed, which loses the car as it slows: Figs. 12-13), and
//! our improvement of the latter (reference at the measured speed). Writes
//! one CSV trace per case, the paper's Figs. 8-14 and a figure of the
//! improvement as PNG, and a summary table (stdout, `summary.md`,
//! `summary.json`). The runs go in parallel threads; each is deterministic
//! and the output does not depend on their timing.

use std::io::Write;
use std::path::{Path, PathBuf};

use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::{RunSetupError, simulation_from_scenario};
use bondsim_sim::trace::Trace;
use clap::Args;
use indicatif::MultiProgress;

use super::run::{
    RunError, column, progress_bar, run_simulation, run_warnings, trace_units, write_summaries,
    write_trace, write_trace_units,
};
use crate::error::CliError;
use crate::output_dir::OutputDir;
use crate::plot::{self, Chart, Series, case_color};
use crate::summary::{self, G, STEADY_FROM, Summary};

/// Arguments of `bondsim demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder for the traces, figures and summary.
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    pub out: PathBuf,
    /// Replace the results of an earlier run in the output folder (other
    /// files there are kept and listed in manifest.json).
    #[arg(long)]
    pub force: bool,
    /// Image format of the figures.
    #[arg(long, value_enum, default_value_t = plot::Format::Png)]
    pub figures: plot::Format,
}

/// One demonstration case: its name (also the CSV's stem) and scenario.
struct Case {
    name: &'static str,
    file: &'static str,
    text: &'static str,
}

/// What a case's thread returns: its trace, the units of its columns, its
/// warnings.
type CaseRun = (Trace, Vec<String>, Vec<String>);

/// The shipped scenarios, in the paper's order, then our improvement.
const CASES: [Case; 4] = [
    Case {
        name: "uncontrolled",
        file: "uncontrolled.toml",
        text: include_str!("../../../../scenarios/uncontrolled.toml"),
    },
    Case {
        name: "steer_control",
        file: "steer_control.toml",
        text: include_str!("../../../../scenarios/steer_control.toml"),
    },
    Case {
        name: "brake_control",
        file: "brake_control.toml",
        text: include_str!("../../../../scenarios/brake_control.toml"),
    },
    Case {
        name: "brake_control_measured",
        file: "brake_control_measured.toml",
        text: include_str!("../../../../scenarios/brake_control_measured.toml"),
    },
];

/// The embedded scenario of `case`. Its source is set to the file's place
/// in the workspace, so a relative `[vehicle] file` would resolve there.
fn scenario(case: &Case) -> Result<Scenario, RunError> {
    let label = format!("scenarios/{} (built in)", case.file);
    let mut sc = Scenario::parse_str(case.text, &label)
        .map_err(|e| RunError::from(RunSetupError::from(e)))?;
    sc.source = Some(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(case.file),
    );
    Ok(sc)
}

/// Runs `bondsim demo`, writing the summary table to `out`.
pub fn run(args: DemoArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let scenarios = CASES.iter().map(scenario).collect::<Result<Vec<_>, _>>()?;
    let dir = args.out;
    let mut folder = OutputDir::prepare(&dir, args.force).map_err(RunError::from)?;

    let multi = MultiProgress::new();
    let traces: Vec<Result<CaseRun, RunError>> = std::thread::scope(|s| {
        let handles: Vec<_> = CASES
            .iter()
            .zip(&scenarios)
            .map(|(case, sc)| {
                let multi = &multi;
                s.spawn(move || -> Result<CaseRun, RunError> {
                    let mut sim = simulation_from_scenario(sc)?;
                    let bar = progress_bar(Some(multi), case.name, sim.config().duration);
                    let trace = run_simulation(&mut sim, case.file, &bar);
                    bar.finish();
                    let trace = trace?;
                    let units = trace_units(sim.plant(), &trace);
                    let mut warnings: Vec<String> =
                        sc.warnings().iter().map(ToString::to_string).collect();
                    warnings.extend(run_warnings(&sim));
                    Ok((trace, units, warnings))
                })
            })
            .collect();
        handles
            .into_iter()
            .zip(&CASES)
            .map(|(h, case)| {
                h.join().unwrap_or_else(|_| {
                    Err(RunError::Panicked {
                        scenario: format!("scenarios/{}", case.file),
                    })
                })
            })
            .collect()
    });
    let _ = multi.clear();
    let mut traces_units = Vec::new();
    let mut warnings = Vec::new();
    for r in traces {
        let (trace, unit, warn) = r?;
        traces_units.push((trace, unit));
        warnings.push(warn);
    }
    let (traces, units): (Vec<Trace>, Vec<Vec<String>>) = traces_units.into_iter().unzip();

    for ((case, trace), unit) in CASES.iter().zip(&traces).zip(&units) {
        write_trace(&mut folder, &format!("{}.csv", case.name), trace)?;
        write_trace_units(&mut folder, &format!("{}.json", case.name), trace, unit)?;
    }
    for (stem, chart) in figures(&traces)? {
        let file = format!("{stem}.{}", args.figures.extension());
        plot::draw(&folder.path(&file), &chart).map_err(RunError::from)?;
        folder.record(&file, &chart.title).map_err(RunError::from)?;
    }
    let rows = CASES
        .iter()
        .zip(&traces)
        .zip(warnings)
        .map(|((case, trace), warnings)| {
            for w in &warnings {
                eprintln!("warning: {}: {w}", case.name);
            }
            Summary {
                warnings,
                ..Summary::from_trace(case.name, trace, STEADY_FROM)
            }
        })
        .collect::<Vec<_>>();
    write_summaries(
        &mut folder,
        "bondsim demo: Margolis & Shim (2001), section 4",
        STEADY_FROM,
        &rows,
    )?;
    let files: Vec<&str> = CASES.iter().map(|c| c.file).collect();
    let written = folder
        .commit(serde_json::json!({
            "command": "demo",
            "scenarios": files.iter().map(|f| format!("scenarios/{f} (built in)")).collect::<Vec<_>>(),
        }))
        .map_err(RunError::from)?;

    writeln!(out, "demo: scenarios {} (built in)", files.join(", "))?;
    writeln!(out)?;
    out.write_all(summary::text_table(&rows).as_bytes())?;
    writeln!(out)?;
    writeln!(out, "wrote {}: {}", dir.display(), written.join(", "))?;
    Ok(())
}

/// Figs. 8-14 of the paper from the traces of [`CASES`], in order, then
/// Figs. 15-16 (ours): the brake controller with the reference at the
/// measured speed.
fn figures(traces: &[Trace]) -> Result<Vec<(&'static str, Chart)>, RunError> {
    let c = |k: usize, name: &str| column(CASES[k].name, &traces[k], name);
    let (unc, steer, brake, measured) = (0, 1, 2, 3);
    let time = "time t [s]";
    let yaw = "yaw rate r [rad/s]";
    let current = "current [A]";
    let reference = "neutral-steer reference U δ / L";
    let t = |k: usize| c(k, "t");

    let fig08 = Chart::new("Fig. 8: yaw rate without yaw control", time, yaw)
        .with(Series::new("uncontrolled", t(unc)?, c(unc, "yaw_rate")?).color(case_color(unc)))
        .with(Series::reference(
            reference,
            t(unc)?,
            c(unc, "yaw_rate_ref")?,
        ));
    let ay_g = c(unc, "ay")?.into_iter().map(|a| a / G).collect();
    let fig09 = Chart::new(
        "Fig. 9: lateral acceleration without yaw control",
        time,
        "lateral acceleration a_y [g]",
    )
    .with(Series::new("uncontrolled", t(unc)?, ay_g).color(case_color(unc)));
    let fig10 = Chart::new("Fig. 10: yaw rate with the steering controller", time, yaw)
        .with(
            Series::new("steering control", t(steer)?, c(steer, "yaw_rate")?)
                .color(case_color(steer)),
        )
        .with(Series::reference(
            reference,
            t(steer)?,
            c(steer, "yaw_rate_ref")?,
        ))
        .with(Series::new("uncontrolled", t(unc)?, c(unc, "yaw_rate")?).color(case_color(unc)));
    let fig11 = Chart::new("Fig. 11: steering-motor current", time, current).with(
        Series::new(
            "steering control",
            t(steer)?,
            c(steer, "steer_motor_current")?,
        )
        .color(case_color(steer)),
    );
    let fig12 = Chart::new("Fig. 12: yaw rate with the brake controller", time, yaw)
        .with(
            Series::new("brake control", t(brake)?, c(brake, "yaw_rate")?).color(case_color(brake)),
        )
        .with(Series::reference(
            "its reference U0 δ / L, U0 = initial speed",
            t(brake)?,
            c(brake, "yaw_rate_ref")?,
        ))
        .with(Series::new("uncontrolled", t(unc)?, c(unc, "yaw_rate")?).color(case_color(unc)));
    let fig13 = Chart::new("Fig. 13: left-rear brake-motor current", time, current).with(
        Series::new("brake control", t(brake)?, c(brake, "brake_current_rl")?)
            .color(case_color(brake)),
    );
    let fig14 = Chart::new(
        "Fig. 14: forward speed under steering and brake control",
        time,
        "forward speed u [m/s]",
    )
    .with(Series::new("steering control", t(steer)?, c(steer, "u")?).color(case_color(steer)))
    .with(Series::new("brake control", t(brake)?, c(brake, "u")?).color(case_color(brake)))
    .with(
        Series::new(
            "brake control, reference at measured speed",
            t(measured)?,
            c(measured, "u")?,
        )
        .color(case_color(measured)),
    );
    let fig15 = Chart::new(
        "Fig. 15 (ours): brake controller with the reference at the measured speed",
        time,
        yaw,
    )
    .with(
        Series::new(
            "brake control, reference u δ / L",
            t(measured)?,
            c(measured, "yaw_rate")?,
        )
        .color(case_color(measured)),
    )
    .with(Series::reference(
        "its reference u δ / L, u measured",
        t(measured)?,
        c(measured, "yaw_rate_ref")?,
    ))
    .with(
        Series::new(
            "brake control, reference U0 δ / L",
            t(brake)?,
            c(brake, "yaw_rate")?,
        )
        .color(case_color(brake)),
    );
    let fig16 = Chart::new(
        "Fig. 16 (ours): left-rear brake current, reference at the measured speed",
        time,
        current,
    )
    .with(
        Series::new(
            "brake control, reference u δ / L",
            t(measured)?,
            c(measured, "brake_current_rl")?,
        )
        .color(case_color(measured)),
    );

    Ok(vec![
        ("fig08_yaw_uncontrolled", fig08),
        ("fig09_lateral_acceleration", fig09),
        ("fig10_yaw_steer_control", fig10),
        ("fig11_steer_motor_current", fig11),
        ("fig12_yaw_brake_control", fig12),
        ("fig13_brake_current_rl", fig13),
        ("fig14_forward_speed", fig14),
        ("fig15_yaw_brake_measured_reference", fig15),
        ("fig16_brake_current_rl_measured_reference", fig16),
    ])
}
