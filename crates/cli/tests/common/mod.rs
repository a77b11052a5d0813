//! Helpers shared by the CLI's integration tests: where the repository is,
//! how to run the built binary, and how to read what it wrote.
//!
//! Each test file includes this with `mod common;` and uses only some of the
//! helpers, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (two levels above this crate).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The path of a file in `examples/`, as a string for the command line.
pub fn example(name: &str) -> String {
    root().join("examples").join(name).display().to_string()
}

/// Runs the built `bondsim` binary with `args` and waits for it.
///
/// The scheduler variables that select a sweep shard (`SLURM_ARRAY_*`,
/// `JOB_COMPLETION_INDEX`, `BONDSIM_SHARD_COUNT`) are removed, so a test run
/// inside a Slurm or Kubernetes job does not shard the tests' sweeps.
pub fn bondsim(args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bondsim"));
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
        "BONDSIM_SHARD_COUNT",
    ] {
        c.env_remove(v);
    }
    c.args(args).output().expect("the binary runs")
}

/// The process's standard output as text (invalid UTF-8 replaced).
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The process's standard error as text (invalid UTF-8 replaced).
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh, empty folder `PREFIX_NAME` under the target directory.
pub fn scratch_in(prefix: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{prefix}_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A trace CSV (`DIR/trace.csv`) as (header, rows).
pub fn read_trace(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// One column of a trace read by [`read_trace`], by name.
pub fn col(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let j = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[j]).collect()
}

/// A fresh, empty folder under the system temp folder (`bondsim-TAG-`
/// and a random suffix), removed with its contents when dropped, also when
/// the test fails: the `tempfile` crate's guard. WHY: folders named by tag
/// and process id and removed by a test's last line stayed behind for every
/// failed run (about 130 in /tmp after a day of runs).
pub struct TempDir(tempfile::TempDir);

impl TempDir {
    /// Creates `TMP/bondsim-TAG-XXXXXX`.
    pub fn new(tag: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix(&format!("bondsim-{tag}-"))
            .tempdir()
            .expect("a temporary folder");
        Self(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        self.0.path()
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}
