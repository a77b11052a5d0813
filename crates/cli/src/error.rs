//! The errors of the command-line tool.

use bondsim_engine::FormatError;
use thiserror::Error;

/// Why a command failed. Displayed after `error: ` on stderr.
#[derive(Debug, Error)]
pub enum CliError {
    /// The vehicle parameter file is invalid (the message names the file,
    /// key and line).
    #[error(transparent)]
    VehicleParams(#[from] bondsim_vehicle::params::ParamsError),
    /// The built-in vehicle could not be built from these parameters.
    #[error(transparent)]
    Vehicle(Box<bondsim_vehicle::VehicleError>),
    /// The model file is unreadable, malformed, or does not compile. The
    /// message names the file, the item and the line.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// Writing to stdout failed.
    #[error("cannot write the output: {0}")]
    Output(#[from] std::io::Error),
    /// A `run` or `demo` command failed; the message names the scenario,
    /// key, folder or file.
    #[error(transparent)]
    Run(#[from] crate::commands::run::RunError),
    /// A sweep file, its scenario, a shard or a merge is invalid; the
    /// message names the file, line and key, or the folder.
    #[error(transparent)]
    Sweep(#[from] bondsim_sweep::SweepError),
    /// A command-line argument is invalid.
    #[error("{0}")]
    Usage(String),
    /// A sweep was stopped by Ctrl-C or SIGTERM; its finished runs are kept.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// A `simulate` command's run settings are invalid; the message names
    /// the run file or flag and the key.
    #[error(transparent)]
    Simulate(#[from] crate::commands::simulate::SimulateError),
    /// A `test` command failed; the message names the procedure, file or folder.
    #[error(transparent)]
    Test(Box<crate::commands::test::TestError>),
    /// `model linearize` failed: a bad argument, a model not
    /// differentiable at the operating point, or an output file.
    #[error(transparent)]
    Linearize(#[from] crate::commands::linearize::LinearizeCommandError),
    /// An FMU could not be exported (the message names the file or the
    /// model's problem).
    #[error(transparent)]
    Fmu(#[from] bondsim_fmu::FmuError),
    /// Encoding JSON failed.
    #[error("cannot encode the JSON output: {0}")]
    Json(#[from] serde_json::Error),
}

impl From<bondsim_vehicle::VehicleError> for CliError {
    fn from(e: bondsim_vehicle::VehicleError) -> Self {
        CliError::Vehicle(Box::new(e))
    }
}
