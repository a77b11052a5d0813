//! Why a sweep could not be read, planned, run or merged.

use thiserror::Error;

/// Every error of this crate. Messages name the file and, where there is
/// one, the line and the key.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A file could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// What was attempted ("cannot read", "cannot write", ...).
        action: &'static str,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key or wrong type in the sweep file; the
    /// parser's message gives line, column and key.
    #[error("{file}: {message}")]
    Parse {
        /// The sweep file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value of the sweep file is invalid.
    #[error("{file}:{line}: `{key}`: {message}")]
    Spec {
        /// The sweep file.
        file: String,
        /// 1-based line of the offending value.
        line: usize,
        /// Dotted key, e.g. `sweep.axis[2].distribution.std`.
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The value an axis gives to a run is rejected by the scenario's or the
    /// vehicle's own checks (or the key does not exist there).
    #[error("{file}:{line}: axis `{key}`: {what}: {message}")]
    Axis {
        /// The sweep file.
        file: String,
        /// 1-based line of the axis' `key`.
        line: usize,
        /// The axis key (a dotted scenario path).
        key: String,
        /// Which value: "value 3 of 4 (-1.5)", "run 17 (-0.2)".
        what: String,
        /// The scenario parser's message.
        message: String,
    },
    /// The base scenario is invalid as it stands.
    #[error("{0}")]
    Scenario(String),
    /// A shard specification is invalid.
    #[error("shard {spec}: {message}")]
    Shard {
        /// The specification as given (`5/4`, `SLURM_ARRAY_TASK_ID=7`).
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// A results table or manifest is malformed or does not fit the sweep.
    #[error("{path}: {message}")]
    Results {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The worker threads could not be started or failed.
    #[error("{0}")]
    Threads(String),
    /// Shards cannot be merged.
    #[error("merge: {0}")]
    Merge(String),
}

impl SweepError {
    pub(crate) fn io(path: &std::path::Path, action: &'static str, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            action,
            source,
        }
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
