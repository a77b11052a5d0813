//! Tables of a signal against time, read from CSV, linearly interpolated.

use std::path::Path;

use thiserror::Error;

/// Why a table could not be read. Every message names the file, and where
/// it applies the row (the line number in the file, header = line 1) and
/// the column (by name and 1-based position).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TableError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        message: String,
    },
    /// A named column is not in the header.
    #[error("{file}: no column `{column}` in the header (columns: {available})")]
    MissingColumn {
        /// The file.
        file: String,
        /// The column asked for.
        column: String,
        /// The header's names, comma separated.
        available: String,
    },
    /// A field is not a finite number, a row is short, or times do not
    /// increase.
    #[error("{file}: row {row}, column {column}: {message}")]
    Bad {
        /// The file.
        file: String,
        /// Line number in the file (the header is line 1).
        row: u64,
        /// Column name and 1-based position, e.g. `` `force` (2) ``.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A column asked for is named twice in the header: which one is meant
    /// is not clear (before, the first was taken silently).
    #[error(
        "{file}: column `{column}` appears {count} times in the header (at {positions}); rename the others"
    )]
    DuplicateColumn {
        /// The file.
        file: String,
        /// The name.
        column: String,
        /// How often it appears.
        count: usize,
        /// Its 1-based positions, comma separated.
        positions: String,
    },
    /// No data rows.
    #[error("{file}: no data rows (expected a header line and at least one row)")]
    Empty {
        /// The file.
        file: String,
    },
}

/// A signal given at times `t_0 < t_1 < ... < t_n`: linear between them,
/// `v_0` before `t_0` and `v_n` after `t_n`.
///
/// ```
/// use bondsim_sim::table::Table;
/// let tab = Table::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 0.0], "doc").unwrap();
/// assert_eq!(tab.value(0.5, 0.5), 1.0);
/// assert_eq!(tab.value(2.0, 2.0), 1.0);
/// assert_eq!(tab.value(-1.0, -1.0), 0.0);
/// assert_eq!(tab.value(9.0, 9.0), 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    t: Vec<f64>,
    v: Vec<f64>,
}

impl Table {
    /// A table from its columns; `origin` names it in errors. Times must be
    /// finite and strictly increasing, values finite, lengths equal and
    /// at least 1.
    pub fn new(t: Vec<f64>, v: Vec<f64>, origin: &str) -> Result<Self, TableError> {
        if t.is_empty() || t.len() != v.len() {
            return Err(TableError::Empty {
                file: origin.to_string(),
            });
        }
        for k in 0..t.len() {
            let bad = |column: &str, message: String| TableError::Bad {
                file: origin.to_string(),
                row: k as u64 + 1,
                column: column.to_string(),
                message,
            };
            if !t[k].is_finite() {
                return Err(bad("t", format!("time {} is not finite", t[k])));
            }
            if !v[k].is_finite() {
                return Err(bad("value", format!("value {} is not finite", v[k])));
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(bad(
                    "t",
                    format!(
                        "time {} does not increase (previous row: {})",
                        t[k],
                        t[k - 1]
                    ),
                ));
            }
        }
        Ok(Self { t, v })
    }

    /// Reads column `value_column` against column `time_column` (default:
    /// the first column) of the CSV file `path`. The file has a header line;
    /// lines starting with `#` are comments; fields may be padded with
    /// spaces.
    pub fn from_csv_file(
        path: &Path,
        time_column: Option<&str>,
        value_column: &str,
    ) -> Result<Self, TableError> {
        let file = path.display().to_string();
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| TableError::Io {
                    file: file.clone(),
                    message: e.reason(),
                })?;
        Self::from_csv_str(&text, &file, time_column, value_column)
    }

    /// [`Table::from_csv_file`] on text; `file` names it in errors.
    pub fn from_csv_str(
        text: &str,
        file: &str,
        time_column: Option<&str>,
        value_column: &str,
    ) -> Result<Self, TableError> {
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let io = |e: csv::Error| TableError::Io {
            file: file.to_string(),
            message: e.to_string(),
        };
        let header: Vec<String> = rd
            .headers()
            .map_err(io)?
            .iter()
            .map(str::to_string)
            .collect();
        let find = |name: &str| {
            let at: Vec<usize> = (0..header.len()).filter(|&i| header[i] == name).collect();
            if at.len() > 1 {
                return Err(TableError::DuplicateColumn {
                    file: file.to_string(),
                    column: name.to_string(),
                    count: at.len(),
                    positions: at
                        .iter()
                        .map(|i| (i + 1).to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            at.first()
                .copied()
                .ok_or_else(|| TableError::MissingColumn {
                    file: file.to_string(),
                    column: name.to_string(),
                    available: if header.is_empty() {
                        "none".into()
                    } else {
                        header.join(", ")
                    },
                })
        };
        let ti = match time_column {
            Some(name) => find(name)?,
            None if header.is_empty() => {
                return Err(TableError::Empty {
                    file: file.to_string(),
                });
            }
            None => 0,
        };
        let vi = find(value_column)?;
        let label = |i: usize| format!("`{}` ({})", header[i], i + 1);
        let (mut t, mut v) = (Vec::new(), Vec::new());
        let mut prev: Option<f64> = None;
        for rec in rd.records() {
            let rec = rec.map_err(io)?;
            let row = rec.position().map_or(0, |p| p.line());
            let field = |i: usize| -> Result<f64, TableError> {
                let bad = |message: String| TableError::Bad {
                    file: file.to_string(),
                    row,
                    column: label(i),
                    message,
                };
                let s = rec
                    .get(i)
                    .ok_or_else(|| bad(format!("missing: the row has {} fields", rec.len())))?;
                let x: f64 = s
                    .parse()
                    .map_err(|_| bad(format!("`{s}` is not a number")))?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(bad(format!("`{s}` is not finite")))
                }
            };
            let tk = field(ti)?;
            let vk = field(vi)?;
            if let Some(p) = prev
                && tk <= p
            {
                return Err(TableError::Bad {
                    file: file.to_string(),
                    row,
                    column: label(ti),
                    message: format!(
                        "time {tk} does not increase (previous row: {p}); times must be strictly increasing"
                    ),
                });
            }
            prev = Some(tk);
            t.push(tk);
            v.push(vk);
        }
        if t.is_empty() {
            return Err(TableError::Empty {
                file: file.to_string(),
            });
        }
        Ok(Self { t, v })
    }

    /// The times \[s\], strictly increasing.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The values.
    pub fn values(&self) -> &[f64] {
        &self.v
    }

    /// The interpolated value at `t` \[s\] (continuous, so `_piece` does not
    /// matter). Allocation-free, `O(log n)`.
    #[inline]
    pub fn value(&self, t: f64, _piece: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return self.v[0];
        }
        if t >= self.t[n - 1] {
            return self.v[n - 1];
        }
        // First index with t_k > t; 1 <= k <= n - 1 here.
        let k = self.t.partition_point(|&tk| tk <= t);
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        let (v0, v1) = (self.v[k - 1], self.v[k]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_interpolates() {
        let text = "# a comment\ntime, force\n0, 0\n1, 10\n 2 , 10\n";
        let tab = Table::from_csv_str(text, "f.csv", None, "force").unwrap();
        assert_eq!(tab.times(), &[0.0, 1.0, 2.0]);
        assert_eq!(tab.value(0.25, 0.25), 2.5);
        assert_eq!(tab.value(1.5, 1.5), 10.0);
        assert_eq!(tab.value(5.0, 5.0), 10.0);
        let by_name = Table::from_csv_str(text, "f.csv", Some("time"), "force").unwrap();
        assert_eq!(by_name, tab);
    }

    #[test]
    fn errors_name_file_row_and_column() {
        let e = Table::from_csv_str("t,x\n0,1\n1,abc\n", "in.csv", None, "x").unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("in.csv") && m.contains("row 3") && m.contains("`x` (2)"),
            "{m}"
        );
        assert!(m.contains("`abc` is not a number"), "{m}");
        let e = Table::from_csv_str("t,x\n0,1\n0,2\n", "in.csv", None, "x").unwrap_err();
        assert!(e.to_string().contains("row 3, column `t` (1)"), "{e}");
        let e = Table::from_csv_str("t,x\n0,1\n1,inf\n", "in.csv", None, "x").unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let e = Table::from_csv_str("t,x\n0,1\n1\n", "in.csv", None, "x").unwrap_err();
        assert!(
            e.to_string().contains("row 3") && e.to_string().contains("missing"),
            "{e}"
        );
        let e = Table::from_csv_str("t,x\n0,1\n", "in.csv", None, "y").unwrap_err();
        assert!(matches!(e, TableError::MissingColumn { .. }), "{e}");
        assert!(e.to_string().contains("columns: t, x"), "{e}");
        let e = Table::from_csv_str("t,x\n", "in.csv", None, "x").unwrap_err();
        assert!(matches!(e, TableError::Empty { .. }), "{e}");
        let e = Table::from_csv_file(Path::new("/nonexistent/t.csv"), None, "x").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/t.csv"), "{e}");
    }

    #[test]
    fn a_column_named_twice_is_an_error() {
        let e = Table::from_csv_str("t,x,x\n0,1,2\n1,1,2\n", "d.csv", None, "x").unwrap_err();
        assert_eq!(
            e.to_string(),
            "d.csv: column `x` appears 2 times in the header (at 2, 3); rename the others"
        );
        let e = Table::from_csv_str("t,t,x\n0,1,2\n1,2,2\n", "d.csv", Some("t"), "x").unwrap_err();
        assert!(e.to_string().contains("column `t` appears 2 times"), "{e}");
        // An unused duplicate does not matter.
        assert!(Table::from_csv_str("t,y,y,x\n0,1,2,3\n", "d.csv", None, "x").is_ok());
    }

    #[test]
    fn new_checks_its_columns() {
        assert!(Table::new(vec![0.0, 0.0], vec![1.0, 2.0], "x").is_err());
        assert!(Table::new(vec![0.0, f64::NAN], vec![1.0, 2.0], "x").is_err());
        assert!(Table::new(vec![], vec![], "x").is_err());
        let one = Table::new(vec![1.0], vec![3.0], "x").unwrap();
        assert_eq!(one.value(0.0, 0.0), 3.0);
        assert_eq!(one.value(2.0, 2.0), 3.0);
    }
}
