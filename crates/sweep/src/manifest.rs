//! `manifest.json`: what a results folder holds: which sweep (file hashes,
//! bondsim version, design), which shard, how many runs.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::SweepError;
use crate::results::write_atomic;

/// The file name of the manifest.
pub const MANIFEST_FILE: &str = "manifest.json";

/// A file that went into the sweep, with its SHA-256.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The path as given.
    pub path: String,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
}

/// What makes two results folders parts of the same sweep.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SweepIdentity {
    /// bondsim version that ran it.
    pub bondsim_version: String,
    /// The sweep file.
    pub sweep: InputFile,
    /// The base scenario.
    pub scenario: InputFile,
    /// The vehicle file the scenario names, if any.
    pub vehicle: Option<InputFile>,
    /// Total number of runs of the sweep (all shards).
    pub runs: u64,
    /// Axis keys, in column order.
    pub axes: Vec<String>,
    /// Metric names, in column order.
    pub metrics: Vec<String>,
}

/// The manifest of one results folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Which sweep.
    pub sweep: SweepIdentity,
    /// The design, e.g. `latin_hypercube` with `samples`, and the seed.
    pub design: String,
    /// Sweep seed.
    pub seed: u64,
    /// The shard this folder holds, `K/N`; `0/1` for a whole sweep.
    pub shard: String,
    /// Runs this folder should hold.
    pub shard_runs: u64,
    /// Runs it holds.
    pub completed: u64,
    /// Of those, runs whose status is an error.
    pub failed: u64,
    /// Whether every run of the shard is present.
    pub complete: bool,
    /// Whether each run's trace is kept in `traces/` (`--traces`); a
    /// `--resume` must ask the same. `false` in folders written before it
    /// was recorded, and in merged folders (`sweep merge` joins the
    /// tables only).
    #[serde(default)]
    pub traces: bool,
    /// Folders this one was merged from (empty unless by `sweep merge`).
    #[serde(default)]
    pub merged_from: Vec<String>,
    /// Unit of each recorded metric, for the figures of `sweep merge`
    /// (empty in folders written before it was kept).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub units: BTreeMap<String, String>,
}

impl Manifest {
    /// Reads `DIR/manifest.json`.
    pub fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(MANIFEST_FILE);
        // A manifest is a few kB; the project's default cap (64 MiB) keeps
        // a huge or special file from being read whole.
        let text =
            crate::results::read_folder_file(&path, bondsim_engine::source::DEFAULT_MAX_BYTES)?;
        serde_json::from_str(&text).map_err(|e| SweepError::Results {
            path: path.display().to_string(),
            message: format!("not a sweep manifest: {e}"),
        })
    }

    /// Writes `DIR/manifest.json` (pretty-printed, atomically).
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let mut text = serde_json::to_string_pretty(self).map_err(|e| SweepError::Results {
            path: dir.join(MANIFEST_FILE).display().to_string(),
            message: e.to_string(),
        })?;
        text.push('\n');
        write_atomic(&dir.join(MANIFEST_FILE), text.as_bytes())
    }
}
