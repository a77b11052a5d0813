//! `results.csv`: one row per run, `run`, the axis values, the metrics and
//! `status` (`ok` or the error message), sorted by run.
//!
//! Rows are appended as runs finish (so an interrupted sweep keeps them)
//! and the file is rewritten sorted by run when the sweep stops, through a
//! temporary file and a rename, so it is never half-written. The same runs
//! give the same bytes whichever thread count, shard or merge made them.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::SweepError;

/// The file name of the results table.
pub const RESULTS_FILE: &str = "results.csv";

/// Largest `results.csv` read back (`--resume`, `sweep merge`) \[bytes\]:
/// 1 GiB, a million runs of 1 kB rows. WHY a cap: the table is read into
/// memory whole; a bigger file (or `/dev/zero` put in its place) is
/// refused with a message instead of exhausting memory.
pub const RESULTS_MAX_BYTES: u64 = 1 << 30;

/// Reads a results-folder file (`results.csv`, `manifest.json`) as text
/// through the project's guarded reader
/// ([`bondsim_engine::source::read_text`]): a regular file of at most
/// `max_bytes`, UTF-8; a folder, a device, a FIFO or a bigger file is an
/// error naming the path.
pub fn read_folder_file(path: &Path, max_bytes: u64) -> Result<String, SweepError> {
    bondsim_engine::source::read_text(path, max_bytes).map_err(|e| SweepError::Results {
        path: path.display().to_string(),
        message: format!("cannot read: {}", e.reason()),
    })
}

/// Column names of a sweep's table: `run`, the axes, the metrics,
/// `warnings`, `status`.
pub fn header(axes: &[String], metrics: &[String]) -> Vec<String> {
    let mut h = vec!["run".to_string()];
    h.extend(axes.iter().cloned());
    h.extend(metrics.iter().cloned());
    h.push(WARNINGS_COLUMN.into());
    h.push("status".into());
    h
}

/// The column of a run's warnings (values outside their plausible range,
/// conditions the validity monitor counted), joined by
/// [`WARNING_SEPARATOR`]; empty for a run without.
pub const WARNINGS_COLUMN: &str = "warnings";

/// What separates two warnings in the `warnings` cell.
pub const WARNING_SEPARATOR: &str = " | ";

/// The warnings of a `warnings` cell, one a string.
pub fn split_warnings(cell: &str) -> Vec<&str> {
    if cell.is_empty() {
        Vec::new()
    } else {
        cell.split(WARNING_SEPARATOR).collect()
    }
}

/// Encodes one CSV record (with its newline) exactly as the table holds it.
pub fn encode(fields: &[String]) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing to memory cannot fail.
    let _ = w.write_record(fields);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// A results table in memory: its header and, by run, each row's fields.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResultsTable {
    /// Column names, `run` first and `status` last.
    pub header: Vec<String>,
    /// Rows by run index.
    pub rows: BTreeMap<u64, Vec<String>>,
}

impl ResultsTable {
    /// Reads `path`. A last line without its newline (the process was
    /// killed while writing it) is dropped; a run present twice with
    /// different contents is an error, twice with the same is one row.
    pub fn read(path: &Path) -> Result<Self, SweepError> {
        let label = path.display().to_string();
        let text = read_folder_file(path, RESULTS_MAX_BYTES)?;
        let complete = match text.rfind('\n') {
            Some(i) => &text[..=i],
            None => "",
        };
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(complete.as_bytes());
        let header: Vec<String> = rd
            .headers()
            .map_err(|e| SweepError::Results {
                path: label.clone(),
                message: format!("cannot read the header: {e}"),
            })?
            .iter()
            .map(str::to_string)
            .collect();
        if header.first().map(String::as_str) != Some("run")
            || header.last().map(String::as_str) != Some("status")
        {
            return Err(SweepError::Results {
                path: label,
                message: "not a sweep results table (expected `run` first and `status` last in the header)".into(),
            });
        }
        let mut rows = BTreeMap::new();
        for (i, rec) in rd.records().enumerate() {
            let line = i + 2;
            let rec = rec.map_err(|e| SweepError::Results {
                path: label.clone(),
                message: format!("line {line}: {e}"),
            })?;
            let fields: Vec<String> = rec.iter().map(str::to_string).collect();
            let run: u64 = fields[0].parse().map_err(|_| SweepError::Results {
                path: label.clone(),
                message: format!("line {line}: run `{}` is not a run index", fields[0]),
            })?;
            if let Some(prev) = rows.insert(run, fields.clone())
                && prev != fields
            {
                return Err(SweepError::Results {
                    path: label.clone(),
                    message: format!("line {line}: run {run} appears twice with different results"),
                });
            }
        }
        Ok(Self { header, rows })
    }

    /// The whole table as the bytes of `results.csv`, sorted by run.
    pub fn to_csv(&self) -> String {
        let mut out = encode(&self.header);
        for fields in self.rows.values() {
            out.push_str(&encode(fields));
        }
        out
    }

    /// Writes the table to `path` through a temporary file and a rename.
    pub fn write_atomic(&self, path: &Path) -> Result<(), SweepError> {
        write_atomic(path, self.to_csv().as_bytes())
    }

    /// Index of column `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Writes `bytes` to `path` through `path.tmp` and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| SweepError::io(&tmp, "cannot write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| SweepError::io(path, "cannot replace", e))
}

/// Appends rows to `results.csv` as runs finish, each flushed at once.
#[derive(Debug)]
pub struct RowAppender {
    path: PathBuf,
    out: BufWriter<File>,
}

impl RowAppender {
    /// Opens `path` for appending; writes `header` first if the file is new
    /// or empty.
    pub fn open(path: &Path, header: &[String]) -> Result<Self, SweepError> {
        let fresh = std::fs::metadata(path).map_or(true, |m| m.len() == 0);
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| SweepError::io(path, "cannot open", e))?;
        let mut me = Self {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        };
        if fresh {
            me.append(header)?;
        }
        Ok(me)
    }

    /// Appends one row and flushes it.
    pub fn append(&mut self, fields: &[String]) -> Result<(), SweepError> {
        let line = encode(fields);
        self.out
            .write_all(line.as_bytes())
            .and_then(|()| self.out.flush())
            .map_err(|e| SweepError::io(&self.path, "cannot write", e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_round_trips_and_partial_lines_are_dropped() {
        let dir = std::env::temp_dir().join(format!("bondsim-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(RESULTS_FILE);
        let _ = std::fs::remove_file(&path);
        let h = header(&["initial.speed".into()], &["final_speed".into()]);
        let mut app = RowAppender::open(&path, &h).unwrap();
        let r1 = vec![
            "1".into(),
            "12.5".into(),
            "".into(),
            "".into(),
            "error: a, \"quoted\"\nmessage".into(),
        ];
        let r0 = vec![
            "0".into(),
            "10.0".into(),
            "9.5".into(),
            "a | b".into(),
            "ok".into(),
        ];
        app.append(&r1).unwrap();
        app.append(&r0).unwrap();
        drop(app);
        // A torn last line.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"2,13.0,1,").unwrap();
        drop(f);
        let t = ResultsTable::read(&path).unwrap();
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[&1], r1);
        let csv = t.to_csv();
        assert!(
            csv.starts_with(
                "run,initial.speed,final_speed,warnings,status\n0,10.0,9.5,a | b,ok\n1,"
            ),
            "{csv}"
        );
        t.write_atomic(&path).unwrap();
        assert_eq!(ResultsTable::read(&path).unwrap(), t);
        assert_eq!(split_warnings(&t.rows[&0][3]), ["a", "b"]);
        assert!(split_warnings("").is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
