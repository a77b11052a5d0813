//! `bondsim`: the command-line tool.
//!
//! A thin layer over the library crates: argument parsing (clap) and
//! printing. Each subcommand group lives in its own file under `commands/`.
//!
//! ```text
//! bondsim model info [FILE.toml] [--json]   states, inputs, outputs, causality
//! bondsim model equations [FILE.toml] [--latex]
//! bondsim model graph [FILE.toml]           Graphviz DOT on stdout
//! bondsim model rust [FILE.toml]            the compiled tapes as Rust source
//! bondsim model linearize [FILE.toml] [--speed U] [--at NAME=VALUE] [--json] [--out DIR --bode IN:OUT]
//!   (without FILE: the built-in vehicle; --vehicle PARAMS.toml to change it)
//! bondsim run SCENARIO.toml [--out DIR] [--force]   trace.csv, plots, summary
//! bondsim simulate MODEL.toml [--run RUN.toml] [--out DIR] [--force]
//!   [--duration S] [--integrator rk4|dopri5|implicit] [--step S] [--interval S]
//!   [--input NAME=VALUE ...] [--init STATE=VALUE ...]   any model: trace, energy, plots
//! bondsim demo [--out DIR] [--force]        the paper's Figs. 8-14 and a summary
//! bondsim sweep SWEEP.toml --out DIR [--jobs N] [--shard K/N] [--resume] [--force] [--traces]
//! bondsim sweep merge DIR... --out DIR      join the shards of a sweep
//! bondsim test PROCEDURE [--vehicle P.toml] [--control none,steer,brake] [--out DIR]
//! bondsim fmu export [FILE.toml | --vehicle PARAMS.toml] --out NAME.fmu [--kind cs|me|both]
//! ```
//!
//! Errors are printed to stderr as `error: FILE:LINE:COLUMN: ITEM: WHAT`
//! and the exit status is 1 (2 for a command-line usage error).

mod bode;
mod commands;
mod error;
mod output_dir;
mod plot;
mod summary;
mod sweep;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::CliError;

/// Bond-graph modelling and simulation.
#[derive(Debug, Parser)]
#[command(name = "bondsim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Inspect a bond-graph model file: states, equations, graph.
    #[command(subcommand)]
    Model(commands::model::ModelCommand),
    /// Run a scenario file: trace CSV, PNG plots and a summary.
    Run(commands::run::RunArgs),
    /// Simulate any bond-graph model file: trace CSV with energy and power
    /// balance, units, plots.
    Simulate(commands::simulate::SimulateArgs),
    /// Run the paper's three demonstration cases and draw its Figs. 8-14.
    Demo(commands::demo::DemoArgs),
    /// Run a parameter sweep or Monte Carlo study (results.csv, summary, figures),
    /// or merge the shards of one (`sweep merge`).
    Sweep(commands::sweep::SweepArgs),
    /// Run a standard vehicle-safety test (fmvss126, r140, ...): report.md, report.json, figures.
    Test(commands::test::TestArgs),
    /// Export FMI 2.0 FMUs (Model Exchange and Co-Simulation).
    #[command(subcommand)]
    Fmu(commands::fmu::FmuCommand),
}

fn run(cli: Cli, out: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Model(cmd) => commands::model::run(cmd, out),
        Command::Run(args) => commands::run::run(args, out),
        Command::Simulate(args) => commands::simulate::run(args, out),
        Command::Demo(args) => commands::demo::run(args, out),
        Command::Sweep(args) => commands::sweep::run(args, out),
        Command::Test(args) => commands::test::run(args, out),
        Command::Fmu(cmd) => commands::fmu::run(cmd, out),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = run(cli, &mut out).and_then(|()| out.flush().map_err(CliError::from));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`bondsim model graph f.toml | head`) is not an error.
        Err(CliError::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
