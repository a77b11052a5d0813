//! Simulation results: named columns sampled at the output interval.

use std::io::{Read, Write};
use std::path::Path;

use thiserror::Error;

/// Why a trace could not be written or read.
#[derive(Debug, Error)]
pub enum TraceError {
    /// CSV encoding or decoding failed.
    #[error("CSV error: {0}")]
    Csv(#[from] csv::Error),
    /// The file could not be created or opened.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV row has the wrong number of fields or a non-numeric field.
    #[error("CSV row {row}: {message}")]
    Malformed {
        /// 1-based data row.
        row: usize,
        /// What is wrong.
        message: String,
    },
}

/// A table of named columns (SI units), one row per output sample; the
/// first column is `t` \[s\].
///
/// ```
/// use bondsim_sim::trace::Trace;
/// let mut tr = Trace::new(vec!["t".into(), "u".into()], 2);
/// tr.push_row(&[0.0, 12.5]);
/// tr.push_row(&[0.01, 12.49]);
/// assert_eq!(tr.column("u").unwrap(), vec![12.5, 12.49]);
/// let mut csv = Vec::new();
/// tr.write_csv(&mut csv).unwrap();
/// assert_eq!(String::from_utf8(csv).unwrap(), "t,u\n0.0,12.5\n0.01,12.49\n");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    names: Vec<String>,
    data: Vec<f64>,
}

impl Trace {
    /// Most values reserved up front by [`Trace::new`]: 2^22 (32 MB).
    pub const MAX_RESERVED: usize = 1 << 22;

    /// An empty trace with room for `rows` rows, reserved up to
    /// [`Trace::MAX_RESERVED`] values; a longer trace grows as rows come
    /// (so an absurd `rows` never allocates up front).
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        let data = Vec::with_capacity(rows.saturating_mul(names.len()).min(Self::MAX_RESERVED));
        Self { names, data }
    }

    /// Appends a row; ignored unless it has one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        if row.len() == self.names.len() {
            self.data.extend_from_slice(row);
        }
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.names.len()).unwrap_or(0)
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i`, in the order of [`Trace::columns`].
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        let n = self.names.len();
        self.data.get(i * n..(i + 1) * n)
    }

    /// A copy of the column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.names.iter().position(|n| n == name)?;
        let n = self.names.len();
        Some(self.data.iter().skip(j).step_by(n).copied().collect())
    }

    /// The raw row-major data.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Writes a header row of column names, then one row per sample.
    /// Floats are written in the shortest form that reads back exactly.
    ///
    /// The header goes through the `csv` writer (names may need quoting);
    /// the rows are formatted here with `ryu`, as `csv` formats an `f64`
    /// (its serializer calls `ryu::Buffer::format`; no float text ever
    /// needs quoting): the same bytes without csv's per-field serde and
    /// quoting checks, 14.8 M -> 9.4 M instructions for the demo
    /// scenario's trace (docs/performance.md, issue 9 session 5).
    pub fn write_csv<W: Write>(&self, mut w: W) -> Result<(), TraceError> {
        let io = |e: std::io::Error| TraceError::Csv(e.into());
        let mut head = csv::Writer::from_writer(Vec::new());
        head.write_record(&self.names)?;
        let head = head
            .into_inner()
            .map_err(|e| TraceError::Csv(e.into_error().into()))?;
        w.write_all(&head).map_err(io)?;
        let n = self.names.len();
        if n > 0 {
            const BLOCK: usize = 1 << 16;
            let mut buf: Vec<u8> = Vec::with_capacity(BLOCK + 32 * n);
            let mut text = ryu::Buffer::new();
            for row in self.data.chunks(n) {
                for (k, &v) in row.iter().enumerate() {
                    if k > 0 {
                        buf.push(b',');
                    }
                    buf.extend_from_slice(text.format(v).as_bytes());
                }
                buf.push(b'\n');
                if buf.len() >= BLOCK {
                    w.write_all(&buf).map_err(io)?;
                    buf.clear();
                }
            }
            w.write_all(&buf).map_err(io)?;
        }
        w.flush().map_err(io)?;
        Ok(())
    }

    /// Writes the CSV to a file.
    pub fn write_csv_file(&self, path: &Path) -> Result<(), TraceError> {
        let f = std::fs::File::create(path).map_err(|source| TraceError::Io {
            path: path.display().to_string(),
            source,
        })?;
        self.write_csv(std::io::BufWriter::new(f))
    }

    /// Reads a CSV written by [`Trace::write_csv`].
    pub fn read_csv<R: Read>(r: R) -> Result<Self, TraceError> {
        let mut rd = csv::Reader::from_reader(r);
        let names: Vec<String> = rd.headers()?.iter().map(str::to_string).collect();
        let mut tr = Trace::new(names, 0);
        for (k, rec) in rd.records().enumerate() {
            let rec = rec?;
            if rec.len() != tr.names.len() {
                return Err(TraceError::Malformed {
                    row: k + 1,
                    message: format!("{} fields, expected {}", rec.len(), tr.names.len()),
                });
            }
            for f in rec.iter() {
                let v: f64 = f.trim().parse().map_err(|_| TraceError::Malformed {
                    row: k + 1,
                    message: format!("`{f}` is not a number"),
                })?;
                tr.data.push(v);
            }
        }
        Ok(tr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_exactly() {
        let mut tr = Trace::new(vec!["t".into(), "a".into(), "b".into()], 3);
        for k in 0..3 {
            let t = k as f64 * 0.1;
            tr.push_row(&[t, (t * 7.3).sin() / 3.0, -1e-300 * t]);
        }
        tr.push_row(&[1.0]); // wrong length: ignored
        assert_eq!(tr.len(), 3);
        let mut buf = Vec::new();
        tr.write_csv(&mut buf).unwrap();
        let back = Trace::read_csv(buf.as_slice()).unwrap();
        assert_eq!(back, tr);
        assert_eq!(tr.row(1).unwrap()[0], 0.1);
        assert!(tr.row(3).is_none());
        assert!(tr.column("zzz").is_none());
    }

    /// The rows are formatted as csv's serde writer formats them (the
    /// golden traces compare these bytes).
    #[test]
    fn csv_bytes_match_the_csv_crate() {
        let names: Vec<String> = ["t", "odd,name", "q\"uote", "x"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut tr = Trace::new(names.clone(), 4);
        let specials = [
            0.0,
            -0.0,
            1e-7,
            -2.5e300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            123456789.0,
            0.1 + 0.2,
            1e16,
        ];
        for c in specials.chunks(4) {
            tr.push_row(c);
        }
        for k in 0..3000 {
            let t = k as f64 * 0.01;
            tr.push_row(&[t, (t * 7.3).sin() / 3.0, -1e-300 * t, (k as f64).exp2()]);
        }
        let mut want = csv::Writer::from_writer(Vec::new());
        want.write_record(&names).unwrap();
        for row in tr.data().chunks(4) {
            want.serialize(row).unwrap();
        }
        let want = want.into_inner().unwrap();
        let mut got = Vec::new();
        tr.write_csv(&mut got).unwrap();
        assert_eq!(
            String::from_utf8(got).unwrap(),
            String::from_utf8(want).unwrap()
        );
        let mut empty = Vec::new();
        Trace::new(Vec::new(), 0).write_csv(&mut empty).unwrap();
        let mut want = csv::Writer::from_writer(Vec::new());
        want.write_record(Vec::<String>::new()).unwrap();
        assert_eq!(empty, want.into_inner().unwrap());
    }

    #[test]
    fn malformed_csv_is_an_error() {
        assert!(Trace::read_csv("t,u\n0,1\n1\n".as_bytes()).is_err());
        assert!(Trace::read_csv("t,u\n0,x\n".as_bytes()).is_err());
        let e = Trace::new(vec!["t".into()], 0)
            .write_csv_file(Path::new("/nonexistent-dir/x.csv"))
            .unwrap_err();
        assert!(e.to_string().contains("nonexistent-dir"));
    }
}
