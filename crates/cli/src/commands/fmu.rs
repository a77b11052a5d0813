//! `bondsim fmu export`: an FMI 2.0 FMU of a model file or the vehicle.

use std::io::Write;
use std::path::PathBuf;

use bondsim_fmu::description::Interfaces;
use bondsim_fmu::export::{ExportOptions, export, find_library, identifier_from};
use bondsim_fmu::source::{ModelSource, SourceKind};
use clap::{Subcommand, ValueEnum};

use crate::error::CliError;

/// The `fmu` subcommands.
#[derive(Debug, Subcommand)]
pub enum FmuCommand {
    /// Write an FMI 2.0 FMU (Model Exchange, Co-Simulation or both) for a
    /// model file, or for the built-in vehicle when no file is given.
    Export {
        /// The model file (TOML, see docs/model-format.md); the built-in
        /// vehicle when omitted.
        file: Option<PathBuf>,
        /// Vehicle parameter file for the built-in vehicle (default: Table 1).
        #[arg(long, conflicts_with = "file")]
        vehicle: Option<PathBuf>,
        /// The FMU to write; its file stem becomes the model identifier.
        #[arg(long)]
        out: PathBuf,
        /// Which FMI interfaces the FMU offers.
        #[arg(long, value_enum, default_value_t = FmuKind::Both)]
        kind: FmuKind,
        /// The bondsim FMU shared library to pack (default: the one built
        /// with this binary, or $BONDSIM_FMU_LIBRARY).
        #[arg(long)]
        library: Option<PathBuf>,
        /// Stop time of the FMU's default experiment [s] (default: 10 for
        /// the vehicle, 1 for a model file).
        #[arg(long)]
        stop_time: Option<f64>,
        /// Communication step of the default experiment [s].
        #[arg(long, default_value_t = 1e-3)]
        step: f64,
    },
}

/// FMI interfaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FmuKind {
    /// Co-Simulation: the FMU integrates (RK4 or Dormand-Prince).
    Cs,
    /// Model Exchange: the importer integrates the states.
    Me,
    /// Both interfaces in one FMU.
    Both,
}

fn positive(what: &str, x: f64) -> Result<f64, CliError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(CliError::Usage(format!(
            "--{what} {x}: expected a finite number > 0, in seconds"
        )))
    }
}

/// Runs an `fmu` subcommand.
pub fn run(cmd: FmuCommand, out: &mut dyn Write) -> Result<(), CliError> {
    match cmd {
        FmuCommand::Export {
            file,
            vehicle,
            out: path,
            kind,
            library,
            stop_time,
            step,
        } => {
            let source = match &file {
                Some(f) => ModelSource::model_file(f)?,
                None => ModelSource::vehicle(vehicle.as_deref())?,
            };
            let stop = match stop_time {
                Some(s) => positive("stop-time", s)?,
                None if source.kind == SourceKind::Vehicle => 10.0,
                None => 1.0,
            };
            let options = ExportOptions {
                interfaces: Interfaces {
                    model_exchange: kind != FmuKind::Cs,
                    co_simulation: kind != FmuKind::Me,
                },
                identifier: identifier_from(&path),
                stop_time: stop,
                step: positive("step", step)?,
            };
            let library = match library {
                Some(l) => l,
                None => find_library()?,
            };
            export(&source, &options, &library, &path)?;
            let params = source.parameters()?;
            let compiled = source.compile(&params.iter().map(|p| p.value).collect::<Vec<_>>())?;
            let m = &compiled.model;
            let kinds = match kind {
                FmuKind::Cs => "co-simulation",
                FmuKind::Me => "model exchange",
                FmuKind::Both => "model exchange and co-simulation",
            };
            writeln!(
                out,
                "wrote {} (FMI 2.0 {kinds}, model identifier `{}`): {} states, {} inputs, {} outputs, {} parameters",
                path.display(),
                options.identifier,
                m.state_count(),
                m.inputs().len(),
                m.outputs().len(),
                params.len(),
            )?;
            Ok(())
        }
    }
}
