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
    /// A `results.csv` read back (by `--resume` or `sweep merge`) has other
    /// columns than the table it is to be joined with: written by another
    /// bondsim (the `warnings` column came in after the first sweeps).
    #[error("{path}: {}", header_message(path, found, expected, against.as_deref()))]
    Header {
        /// The `results.csv` read back.
        path: String,
        /// Its columns.
        found: Vec<String>,
        /// The columns it should have.
        expected: Vec<String>,
        /// `None` on `--resume` (the columns are this sweep's); on `sweep
        /// merge` the first folder's `results.csv`, whose columns they are.
        against: Option<String>,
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

/// The message of [`SweepError::Header`] for the table `path`: which
/// columns are missing, which are extra, both headers, the likely cause
/// and what to do.
fn header_message(
    path: &str,
    found: &[String],
    expected: &[String],
    against: Option<&str>,
) -> String {
    use crate::results::WARNINGS_COLUMN;
    let quoted = |cols: &[&String]| {
        cols.iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let missing: Vec<&String> = expected.iter().filter(|c| !found.contains(c)).collect();
    let extra: Vec<&String> = found.iter().filter(|c| !expected.contains(c)).collect();
    let mut diff = Vec::new();
    if !missing.is_empty() {
        diff.push(format!("it lacks {}", quoted(&missing)));
    }
    if !extra.is_empty() {
        diff.push(format!("it has {} in addition", quoted(&extra)));
    }
    if diff.is_empty() {
        diff.push("its columns are in another order".into());
    }
    let lacks_warnings = missing.iter().any(|c| c.as_str() == WARNINGS_COLUMN);
    let older =
        format!("an older bondsim, from before results.csv had its `{WARNINGS_COLUMN}` column");
    let (whose, cause) = match against {
        None if lacks_warnings => (
            "this sweep writes".to_string(),
            format!("The folder was probably written by {older}"),
        ),
        None => (
            "this sweep writes".to_string(),
            "The folder was probably written by another bondsim version".to_string(),
        ),
        Some(first) => {
            let cause = if lacks_warnings {
                format!("{path} was probably written by {older}")
            } else if extra.iter().any(|c| c.as_str() == WARNINGS_COLUMN) {
                format!("{first} was probably written by {older}")
            } else {
                "The two folders were probably written by different bondsim versions".to_string()
            };
            (format!("{first} has"), cause)
        }
    };
    let todo = match against {
        None => {
            "use --force to start afresh in this folder (its rows are replaced), or run the sweep into a new folder (--out NEW_DIR)"
        }
        Some(_) => {
            "run the older folder's shard again with this bondsim (`bondsim sweep FILE --shard K/N --out DIR --force`), then merge"
        }
    };
    format!(
        "the header does not have the expected columns: {}. It has: {}; {whose}: {}. {cause}; {todo}.",
        diff.join(" and "),
        found.join(", "),
        expected.join(", ")
    )
}

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
