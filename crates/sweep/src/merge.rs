//! `sweep merge`: the shards' folders into one, checked for completeness.
//!
//! Every folder must hold the same sweep (the same identity in its
//! manifest: file hashes, bondsim version, axes, metrics, run count).
//! Every run must appear exactly once; missing and duplicate runs are
//! listed. The merged `results.csv` is the table a single process would
//! have written, byte for byte: rows are kept verbatim and sorted by run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::SweepError;
use crate::manifest::{MANIFEST_FILE, Manifest, SweepIdentity};
use crate::results::{RESULTS_FILE, ResultsTable};

/// What [`merge`] did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The merged manifest.
    pub manifest: Manifest,
    /// The merged table.
    pub table: ResultsTable,
}

/// Runs in `set` as compact ranges: `0-3, 7, 9-10`, at most `limit` items.
pub fn ranges(runs: &[u64], limit: usize) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < runs.len() {
        let start = runs[i];
        let mut end = start;
        while i + 1 < runs.len() && runs[i + 1] == end + 1 {
            i += 1;
            end = runs[i];
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    let n = parts.len();
    if n > limit {
        parts.truncate(limit);
        parts.push(format!("... ({} more ranges)", n - limit));
    }
    parts.join(", ")
}

/// The first field where two identities differ, for the message.
pub(crate) fn difference(x: &SweepIdentity, y: &SweepIdentity) -> String {
    if x.sweep.sha256 != y.sweep.sha256 {
        format!(
            "the sweep files differ ({} vs {})",
            x.sweep.path, y.sweep.path
        )
    } else if x.scenario.sha256 != y.scenario.sha256 {
        format!(
            "the base scenarios differ ({} vs {})",
            x.scenario.path, y.scenario.path
        )
    } else if x.vehicle != y.vehicle {
        "the vehicle files differ".into()
    } else if x.bondsim_version != y.bondsim_version {
        format!(
            "made by different bondsim versions ({} vs {})",
            x.bondsim_version, y.bondsim_version
        )
    } else {
        "the axes, metrics or run counts differ".into()
    }
}

/// Merges the shard folders `dirs` into `out` (created; if it exists it
/// must be empty unless `force`). Writes `results.csv` and `manifest.json`.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<MergeReport, SweepError> {
    if dirs.is_empty() {
        return Err(SweepError::Merge("no shard folders given".into()));
    }
    let mut first: Option<(PathBuf, Manifest, Vec<String>)> = None;
    // run -> (folder, fields)
    let mut rows: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    let mut from: BTreeMap<u64, usize> = BTreeMap::new();
    let mut duplicates: Vec<u64> = Vec::new();
    let mut dup_example: Option<(u64, usize, usize)> = None;
    // Shards whose own manifest says they stopped early: their task can be
    // run again with --resume.
    let mut unfinished: Vec<String> = Vec::new();
    for (d, dir) in dirs.iter().enumerate() {
        let manifest = Manifest::read(dir)?;
        if !manifest.complete {
            unfinished.push(format!(
                "shard {} in {} holds {} of its {} runs",
                manifest.shard,
                dir.display(),
                manifest.completed,
                manifest.shard_runs
            ));
        }
        let table = ResultsTable::read(&dir.join(RESULTS_FILE))?;
        match &first {
            None => first = Some((dir.clone(), manifest.clone(), table.header.clone())),
            Some((dir0, m0, h0)) => {
                if m0.sweep != manifest.sweep {
                    return Err(SweepError::Merge(format!(
                        "{} and {} hold different sweeps: {}; refusing to merge",
                        dir0.display(),
                        dir.display(),
                        difference(&m0.sweep, &manifest.sweep)
                    )));
                }
                if *h0 != table.header {
                    return Err(SweepError::Header {
                        path: dir.join(RESULTS_FILE).display().to_string(),
                        found: table.header,
                        expected: h0.clone(),
                        against: Some(dir0.join(RESULTS_FILE).display().to_string()),
                    });
                }
            }
        }
        let total = manifest.sweep.runs;
        for (run, fields) in table.rows {
            if run >= total {
                return Err(SweepError::Merge(format!(
                    "{}: run {run} is beyond the sweep's {total} runs",
                    dir.display()
                )));
            }
            if let Some(&prev) = from.get(&run) {
                duplicates.push(run);
                dup_example.get_or_insert((run, prev, d));
                continue;
            }
            from.insert(run, d);
            rows.insert(run, fields);
        }
    }
    let (_, m0, header) = first.expect("at least one folder");
    let total = m0.sweep.runs;
    let mut problems = Vec::new();
    if !duplicates.is_empty() {
        duplicates.sort_unstable();
        duplicates.dedup();
        let (run, a, b) = dup_example.expect("a duplicate");
        problems.push(format!(
            "{} duplicate run(s): {} (run {run} is in both {} and {})",
            duplicates.len(),
            ranges(&duplicates, 20),
            dirs[a].display(),
            dirs[b].display()
        ));
    }
    let missing: Vec<u64> = (0..total).filter(|r| !rows.contains_key(r)).collect();
    if !missing.is_empty() {
        problems.push(format!(
            "{} of {total} runs missing: {}",
            missing.len(),
            ranges(&missing, 20)
        ));
        if !unfinished.is_empty() {
            problems.push(format!(
                "unfinished: {} (run the same command again with --resume to finish)",
                unfinished.join(", ")
            ));
        }
    }
    if !problems.is_empty() {
        return Err(SweepError::Merge(problems.join("; ")));
    }

    for dir in dirs {
        if same_dir(dir, out) {
            return Err(SweepError::Merge(format!(
                "the output folder {} is one of the shard folders",
                out.display()
            )));
        }
    }
    if out.exists() {
        let non_empty = std::fs::read_dir(out)
            .map_err(|e| SweepError::io(out, "cannot read", e))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(SweepError::Merge(format!(
                "the output folder {} is not empty; pass --force to replace its results",
                out.display()
            )));
        }
    } else {
        std::fs::create_dir_all(out).map_err(|e| SweepError::io(out, "cannot create", e))?;
    }
    let table = ResultsTable { header, rows };
    table.write_atomic(&out.join(RESULTS_FILE))?;
    let status = table.header.len() - 1;
    let failed = table.rows.values().filter(|r| r[status] != "ok").count() as u64;
    let manifest = Manifest {
        shard: "0/1".into(),
        shard_runs: total,
        completed: total,
        failed,
        complete: true,
        traces: false,
        merged_from: dirs.iter().map(|d| d.display().to_string()).collect(),
        ..m0
    };
    manifest.write(out)?;
    let _ = MANIFEST_FILE;
    Ok(MergeReport { manifest, table })
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_compact() {
        assert_eq!(ranges(&[0, 1, 2, 3, 7, 9, 10], 20), "0-3, 7, 9-10");
        assert_eq!(ranges(&[1, 3, 5], 2), "1, 3, ... (1 more ranges)");
        assert_eq!(ranges(&[], 2), "");
    }
}
