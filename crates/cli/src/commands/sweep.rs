//! `bondsim sweep SWEEP.toml --out DIR`: a parameter sweep or Monte Carlo
//! study on every core (see `bondsim_sweep` and docs/scale-out.md), and
//! `bondsim sweep merge DIR... --out DIR` to join the shards of one.
//!
//! The folder receives `results.csv` (one row per run), `manifest.json`,
//! `summary.md` and `figures/`; with `--traces`, `traces/run-NNNNNN.csv`.
//! Ctrl-C (or SIGTERM, as Slurm and Kubernetes send before killing a
//! task) lets the runs in flight finish, keeps every finished row and
//! exits; `--resume` then does the rest. A second Ctrl-C exits at once
//! (the rows written so far are kept; `--resume` drops a torn last line).

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use bondsim_sweep::manifest::Manifest;
use bondsim_sweep::merge::merge;
use bondsim_sweep::metrics::{DriveMetrics, MetricSet};
use bondsim_sweep::procedure::BaseProcedure;
use bondsim_sweep::results::ResultsTable;
use bondsim_sweep::shard::Shard;
use bondsim_sweep::spec::ProcedureSpec;
use bondsim_sweep::stats::summarize;
use bondsim_sweep::{RunOptions, Sweep};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::commands::run::RunError;
use crate::error::CliError;
use crate::output_dir::{self, OutputDir};
use crate::sweep::figures;

/// Arguments of `bondsim sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `merge`: join the folders of a sharded sweep.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep file (TOML; see examples/sweeps/*.toml).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core; at most 1024, and never more
    /// than the runs to do).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only shard K of N (K from 0 to N-1): runs K, K+N, K+2N, ...
    /// Without it, SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or
    /// JOB_COMPLETION_INDEX (with --shard-count) choose the shard.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Number of shards when the index comes from JOB_COMPLETION_INDEX
    /// (a Kubernetes Indexed Job's `completions`); also BONDSIM_SHARD_COUNT.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// Continue an interrupted sweep: skip the runs already in results.csv.
    #[arg(long)]
    pub resume: bool,
    /// Start afresh in a folder holding an earlier sweep's results.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Also write every run's trace (traces/run-NNNNNN.csv).
    #[arg(long)]
    pub traces: bool,
    /// Skip summary.md's figures (figures/*.png).
    #[arg(long)]
    pub no_figures: bool,
}

/// `bondsim sweep merge`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Join the result folders of the shards of one sweep into one folder:
    /// checks that every run is there exactly once and that all are of
    /// the same sweep, and writes the results.csv one process would have.
    Merge(MergeArgs),
    /// List the metrics a sweep can record: a scenario's, or with
    /// --procedure a test procedure's (it is run once on the vehicle).
    Metrics(MetricsArgs),
}

/// Arguments of `bondsim sweep metrics`.
#[derive(Debug, Args)]
pub struct MetricsArgs {
    /// List the metrics of this test procedure (fmvss126, r140, iso4138, iso7401, ...).
    #[arg(long, value_name = "NAME")]
    pub procedure: Option<String>,
    /// The vehicle to run the procedure on (default Table 1).
    #[arg(long, value_name = "PARAMS.toml", requires = "procedure")]
    pub vehicle: Option<PathBuf>,
    /// The control variant to run the procedure with (default none).
    #[arg(long, value_name = "NAME", requires = "procedure")]
    pub control: Option<String>,
}

/// Arguments of `bondsim sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' output folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The merged folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace the results in a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
}

/// Runs `bondsim sweep`.
pub fn run(args: SweepArgs, out: &mut dyn Write) -> Result<(), CliError> {
    match args.command {
        Some(SweepCommand::Merge(m)) => return run_merge(m, out),
        Some(SweepCommand::Metrics(m)) => {
            let list = match &m.procedure {
                None => DriveMetrics.list(),
                Some(name) => {
                    let spec = ProcedureSpec {
                        name: name.clone(),
                        line: 1,
                        vehicle: m.vehicle.clone(),
                        control: m.control.clone().unwrap_or_else(|| "none".into()),
                        control_line: 1,
                    };
                    let base = BaseProcedure::load(&spec, "--procedure")?;
                    base.catalogue()
                        .map_err(|e| CliError::Usage(format!("--procedure {name}: {e}")))?
                        .iter()
                        .map(|m| (m.name.clone(), m.unit.clone(), m.description.clone()))
                        .collect()
                }
            };
            for (name, unit, what) in list {
                writeln!(out, "{name:<28} [{unit}] {what}")?;
            }
            return Ok(());
        }
        None => {}
    }
    let (Some(file), Some(dir)) = (args.sweep, args.out) else {
        return Err(CliError::Usage(
            "usage: bondsim sweep SWEEP.toml --out DIR".into(),
        ));
    };
    let shard = match &args.shard {
        Some(s) => s.parse::<Shard>()?,
        None => Shard::from_env(|k| std::env::var(k).ok(), args.shard_count)?.unwrap_or_default(),
    };
    let jobs = args.jobs.unwrap_or(0);
    if args.jobs == Some(0) {
        return Err(CliError::Usage(
            "--jobs: expected at least 1 worker thread, found 0".into(),
        ));
    }
    if jobs > bondsim_sweep::runner::MAX_JOBS {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        return Err(CliError::Usage(format!(
            "--jobs: expected at most {} worker threads (this machine has {cores} cores; a run is CPU-bound, so more threads than cores only share them), found {jobs}",
            bondsim_sweep::runner::MAX_JOBS
        )));
    }
    let sweep = Sweep::load(&file)?;
    let metrics = DriveMetrics;
    sweep.check_metrics(&metrics)?;
    // A sweep writes its folder in place (each row as its run finishes, so
    // that an interrupted sweep can be resumed), so the folder must take
    // files before the first run; what an earlier run there wrote is read
    // now, before `--force` clears it, to remove its stale files at the end.
    OutputDir::probe(&dir).map_err(RunError::from)?;
    let earlier = output_dir::previous_files(&dir);

    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // A second signal while stopping exits at once.
        let _ = signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&stop));
        let _ = signal_hook::flag::register(sig, Arc::clone(&stop));
    }

    let shard_runs = shard.runs(sweep.spec.runs).count() as u64;
    let bar = progress(shard_runs, &file, shard);
    let started = Instant::now();
    let options = RunOptions {
        jobs,
        shard,
        resume: args.resume,
        force: args.force,
        traces: args.traces,
    };
    let report = sweep.run_into(&dir, &options, &metrics, &stop, &|done, _| {
        bar.set_position(done)
    })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();

    let intro = summary_intro(&sweep, &options);
    let units = sweep
        .metric_list(&metrics)?
        .into_iter()
        .map(|(name, unit, _)| (name, unit))
        .collect();
    let figs = if args.no_figures {
        write_summary_only(&dir, &report.table, &sweep.spec.metrics, &intro)?;
        Vec::new()
    } else {
        write_summary(
            &dir,
            &report.table,
            &sweep.axis_keys(),
            &sweep.spec.metrics,
            &intro,
            &units,
        )?
    };
    finish_folder(&dir, &earlier)?;
    writeln!(
        out,
        "sweep: {} ({}{}; shard {shard}: {})",
        file.display(),
        plural(sweep.spec.runs, "run"),
        match sweep.spec.design {
            bondsim_sweep::spec::Design::Factorial => ", full factorial".to_string(),
            _ => format!(", {}", sweep.design_name()),
        },
        plural(report.shard_runs, "run")
    )?;
    if report.shard_runs == 0 {
        // A scheduler array wider than the sweep: fine, but say so.
        writeln!(
            out,
            "note: shard {shard} has no runs: the sweep has {}, so shards {}/{} and above are empty",
            plural(sweep.spec.runs, "run"),
            sweep.spec.runs,
            shard.count
        )?;
    }
    let rate = if wall > 0.0 {
        report.ran as f64 / wall
    } else {
        0.0
    };
    writeln!(
        out,
        "ran {} in {wall:.1} s ({rate:.0} runs/s on {}){}; {} failed",
        plural(report.ran, "run"),
        plural(report.threads as u64, "thread"),
        if report.resumed > 0 {
            format!(", {} already done", report.resumed)
        } else {
            String::new()
        },
        report.failed
    )?;
    writeln!(
        out,
        "wrote {}: results.csv, manifest.json, summary.md{}",
        dir.display(),
        if figs.is_empty() {
            String::new()
        } else {
            format!(", {} figures in figures/", figs.len())
        }
    )?;
    if report.interrupted || stop.load(Ordering::Relaxed) {
        return Err(CliError::Interrupted(format!(
            "{} of {} runs of shard {shard} are in {}; run the same command with --resume to finish",
            report.table.rows.len(),
            report.shard_runs,
            dir.join("results.csv").display()
        )));
    }
    Ok(())
}

/// Lists the sweep's files in its manifest and removes the files an
/// earlier bondsim run in the folder wrote (`earlier`) that this sweep did
/// not; files bondsim did not write are kept and listed as such.
fn finish_folder(dir: &Path, earlier: &[String]) -> Result<Vec<String>, CliError> {
    let ours = |n: &str| {
        matches!(n, "results.csv" | "summary.md")
            || n.starts_with("figures/")
            || n.starts_with("traces/")
    };
    let describe = |n: &str| {
        match n {
            "results.csv" => "one row per run: run index, axis values, metrics, status",
            "summary.md" => "statistics of every metric, and the figures",
            _ if n.starts_with("figures/") => "a figure of the summary",
            _ => "the trace of one run, SI units",
        }
        .to_string()
    };
    output_dir::finish_in_place(dir, earlier, &ours, &describe)
        .map_err(|e| CliError::Run(RunError::from(e)))
}

fn summary_intro(sweep: &Sweep, options: &RunOptions) -> Vec<String> {
    let mut l = vec![
        format!(
            "Sweep file: `{}` (SHA-256 {}).",
            sweep.spec.file,
            &sweep.spec.hash[..16]
        ),
        sweep.base.describe(),
        format!(
            "Design: {}, seed {}; {} runs in all; this folder: shard {}.",
            sweep.design_name(),
            sweep.spec.seed,
            sweep.spec.runs,
            options.shard
        ),
        String::new(),
        "Axes:".to_string(),
    ];
    for a in &sweep.spec.axes {
        l.push(format!("- `{}` (line {})", a.key, a.line));
    }
    l
}

fn write_summary_only(
    dir: &Path,
    table: &ResultsTable,
    metrics: &[String],
    intro: &[String],
) -> Result<(), CliError> {
    let md = summarize(table, metrics).markdown("Sweep summary", intro);
    bondsim_sweep::results::write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(())
}

/// Writes summary.md and the figures; returns the figure files.
fn write_summary(
    dir: &Path,
    table: &ResultsTable,
    axes: &[String],
    metrics: &[String],
    intro: &[String],
    units: &BTreeMap<String, String>,
) -> Result<Vec<PathBuf>, CliError> {
    let figs = figures::draw_all(&dir.join("figures"), table, axes, metrics, units)
        .map_err(crate::commands::run::RunError::from)?;
    let mut intro = intro.to_vec();
    if !figs.is_empty() {
        intro.push(String::new());
        intro.push("Figures:".into());
        for f in &figs {
            if let Some(name) = f.file_name() {
                let name = name.to_string_lossy();
                intro.push(format!("- [{name}](figures/{name})"));
            }
        }
    }
    write_summary_only(dir, table, metrics, &intro)?;
    Ok(figs)
}

fn progress(total: u64, file: &Path, shard: Shard) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} runs  {per_sec}  elapsed {elapsed}  ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let stem = file
        .file_stem()
        .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
    bar.set_prefix(if shard.count > 1 {
        format!("{stem} {shard}")
    } else {
        stem
    });
    bar
}

fn run_merge(args: MergeArgs, out: &mut dyn Write) -> Result<(), CliError> {
    OutputDir::probe(&args.out).map_err(RunError::from)?;
    let earlier = output_dir::previous_files(&args.out);
    let report = merge(&args.dirs, &args.out, args.force)?;
    let m: &Manifest = &report.manifest;
    let intro = vec![
        format!(
            "Sweep file: `{}` (SHA-256 {}).",
            m.sweep.sweep.path,
            &m.sweep.sweep.sha256[..16]
        ),
        if m.sweep.scenario.path.starts_with("procedure ") {
            format!("Test {}.", m.sweep.scenario.path)
        } else {
            format!("Base scenario: `{}`.", m.sweep.scenario.path)
        },
        format!(
            "Design: {}, seed {}; {}, merged from {}.",
            m.design,
            m.seed,
            plural(m.sweep.runs, "run"),
            plural(m.merged_from.len() as u64, "folder")
        ),
    ];
    let figs = if args.no_figures {
        write_summary_only(&args.out, &report.table, &m.sweep.metrics, &intro)?;
        Vec::new()
    } else {
        write_summary(
            &args.out,
            &report.table,
            &m.sweep.axes,
            &m.sweep.metrics,
            &intro,
            &if m.units.is_empty() {
                DriveMetrics
                    .list()
                    .into_iter()
                    .map(|(name, unit, _)| (name, unit))
                    .collect()
            } else {
                m.units.clone()
            },
        )?
    };
    finish_folder(&args.out, &earlier)?;
    writeln!(
        out,
        "merged {}: {} ({} failed) into {}: results.csv, manifest.json, summary.md, {} figures",
        plural(args.dirs.len() as u64, "folder"),
        plural(m.completed, "run"),
        m.failed,
        args.out.display(),
        figs.len()
    )?;
    Ok(())
}

/// `1 run`, `2 runs`.
fn plural(n: u64, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}
