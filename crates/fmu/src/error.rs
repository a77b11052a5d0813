//! The error type of the FMU crate: one message per failed call, which the
//! C entry points hand to the importer's logger before returning
//! `fmi2Error`.

use thiserror::Error;

/// Why an export or an FMI call failed.
#[derive(Debug, Error)]
pub enum FmuError {
    /// The model file could not be read, parsed or compiled.
    #[error(transparent)]
    Model(#[from] bondsim_engine::FormatError),
    /// The vehicle parameters are invalid or the vehicle could not be built.
    #[error(transparent)]
    Vehicle(#[from] bondsim_vehicle::VehicleError),
    /// The vehicle parameter file is invalid.
    #[error(transparent)]
    VehicleParams(#[from] bondsim_vehicle::params::ParamsError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// Writing the zip archive failed.
    #[error("{path}: writing the FMU archive: {message}")]
    Archive {
        /// The archive.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The FMU's resources are missing or inconsistent.
    #[error("FMU resources {location}: {message}")]
    Resources {
        /// The resource location the importer passed.
        location: String,
        /// What is wrong.
        message: String,
    },
    /// A call the FMI 2.0 state machine does not allow now.
    #[error("{function} is not allowed {phase}")]
    OutOfOrder {
        /// The FMI function.
        function: &'static str,
        /// The instance's phase, e.g. "before fmi2EnterInitializationMode".
        phase: &'static str,
    },
    /// A value reference the model description does not define, or one
    /// of the wrong type for the call.
    #[error("{function}: unknown value reference {vr} (this FMU has {count} variables)")]
    UnknownReference {
        /// The FMI function.
        function: &'static str,
        /// The value reference.
        vr: u32,
        /// How many variables there are.
        count: usize,
    },
    /// A bad argument: a NaN input, a negative step, a wrong vector size,
    /// a variable that may not be set now.
    #[error("{function}: {message}")]
    BadArgument {
        /// The FMI function.
        function: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Integration failed inside fmi2DoStep.
    #[error("fmi2DoStep at t = {t} s: {message}")]
    Integration {
        /// Communication point at which the step started \[s\].
        t: f64,
        /// The integrator's message.
        message: String,
    },
    /// A parameter change altered the model's variables.
    #[error(
        "the parameter values change the model's structure ({what}); the FMU's variables were exported for the start values"
    )]
    Structure {
        /// What changed.
        what: String,
    },
    /// The instance failed earlier and must be reset or freed.
    #[error(
        "{function}: the instance is in the error state after an earlier error; call fmi2Reset or fmi2FreeInstance"
    )]
    Failed {
        /// The FMI function.
        function: &'static str,
    },
}

impl FmuError {
    pub(crate) fn bad(function: &'static str, message: impl Into<String>) -> Self {
        FmuError::BadArgument {
            function,
            message: message.into(),
        }
    }
}
