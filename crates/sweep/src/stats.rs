//! Statistics of a results table: per metric the mean, standard deviation
//! and percentiles (or the pass rate of a pass/fail metric), and
//! `summary.md`.
//!
//! Computed from `results.csv` as written (the cells read back give the
//! same bits), so a merged sweep and a single-process one have the same
//! summary.

use crate::results::{ResultsTable, WARNINGS_COLUMN, split_warnings};

/// The percentiles reported, in percent.
pub const PERCENTILES: [f64; 5] = [5.0, 25.0, 50.0, 75.0, 95.0];

/// The statistics of one metric over the runs where it has a value.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricStats {
    /// A numeric metric.
    Numeric {
        /// Number of values.
        n: usize,
        /// Mean.
        mean: f64,
        /// Sample standard deviation (n - 1); 0 for one value (shown as `-`).
        std: f64,
        /// Smallest value.
        min: f64,
        /// [`PERCENTILES`], linear interpolation between order statistics
        /// (numpy's default).
        percentiles: [f64; 5],
        /// Largest value.
        max: f64,
    },
    /// A pass/fail metric.
    PassFail {
        /// Number of verdicts.
        n: usize,
        /// Number of passes.
        passed: usize,
    },
    /// No run gave a value.
    Empty,
}

/// The summary of one metric.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSummary {
    /// The metric.
    pub name: String,
    /// Its statistics.
    pub stats: MetricStats,
    /// Runs that succeeded but where the metric does not apply.
    pub not_applicable: usize,
}

/// The summary of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSummary {
    /// Rows.
    pub runs: usize,
    /// Rows with status `ok`.
    pub ok: usize,
    /// The first failures (run, message), at most 10.
    pub failures: Vec<(u64, String)>,
    /// Rows that failed.
    pub failed: usize,
    /// Per metric.
    pub metrics: Vec<MetricSummary>,
    /// Rows whose `warnings` cell is not empty.
    pub warned: usize,
    /// The most frequent warnings (text, rows that have it), at most 10,
    /// most frequent first (ties in text order).
    pub warnings: Vec<(String, usize)>,
}

/// Percentile `q` (0-100) of sorted `v`, linear between order statistics.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q / 100.0;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The numeric values of column `name` over the rows with status `ok`
/// (`None` where the cell is empty or not a number), with each row's run.
pub fn numeric_column(table: &ResultsTable, name: &str) -> Vec<(u64, Option<f64>)> {
    let (Some(j), Some(s)) = (table.column_index(name), table.column_index("status")) else {
        return Vec::new();
    };
    table
        .rows
        .iter()
        .filter(|(_, r)| r[s] == "ok")
        .map(|(run, r)| (*run, r[j].parse::<f64>().ok()))
        .collect()
}

/// The verdicts of pass/fail column `name` over the rows with status `ok`
/// (`None` where the cell is not `pass` or `fail`).
pub fn pass_column(table: &ResultsTable, name: &str) -> Vec<(u64, Option<bool>)> {
    let (Some(j), Some(s)) = (table.column_index(name), table.column_index("status")) else {
        return Vec::new();
    };
    table
        .rows
        .iter()
        .filter(|(_, r)| r[s] == "ok")
        .map(|(run, r)| {
            (
                *run,
                match r[j].as_str() {
                    "pass" => Some(true),
                    "fail" => Some(false),
                    _ => None,
                },
            )
        })
        .collect()
}

/// Whether column `name` holds pass/fail verdicts (every non-empty ok cell
/// is `pass` or `fail`, and there is at least one).
pub fn is_pass_fail(table: &ResultsTable, name: &str) -> bool {
    let (Some(j), Some(s)) = (table.column_index(name), table.column_index("status")) else {
        return false;
    };
    let mut any = false;
    for r in table.rows.values().filter(|r| r[s] == "ok") {
        match r[j].as_str() {
            "" => {}
            "pass" | "fail" => any = true,
            _ => return false,
        }
    }
    any
}

/// Summarises `table` for the metric columns `metrics`.
///
/// ```
/// use bondsim_sweep::results::ResultsTable;
/// use bondsim_sweep::stats::{MetricStats, summarize};
/// let mut t = ResultsTable { header: vec!["run".into(), "m".into(), "status".into()], ..Default::default() };
/// for (i, v) in [1.0, 2.0, 3.0, 4.0].iter().enumerate() {
///     t.rows.insert(i as u64, vec![i.to_string(), v.to_string(), "ok".into()]);
/// }
/// t.rows.insert(4, vec!["4".into(), "".into(), "error: diverged".into()]);
/// let s = summarize(&t, &["m".into()]);
/// assert_eq!((s.ok, s.failed), (4, 1));
/// let MetricStats::Numeric { mean, std, percentiles, .. } = s.metrics[0].stats else { panic!() };
/// assert_eq!(mean, 2.5);
/// assert!((std - 1.2909944487358056).abs() < 1e-15);
/// assert_eq!(percentiles[2], 2.5);
/// ```
pub fn summarize(table: &ResultsTable, metrics: &[String]) -> SweepSummary {
    let s = table.column_index("status").unwrap_or(0);
    let ok = table.rows.values().filter(|r| r[s] == "ok").count();
    let failures: Vec<(u64, String)> = table
        .rows
        .iter()
        .filter(|(_, r)| r[s] != "ok")
        .take(10)
        .map(|(run, r)| (*run, r[s].clone()))
        .collect();
    let mut out = Vec::new();
    for name in metrics {
        if is_pass_fail(table, name) {
            let col = pass_column(table, name);
            let n = col.iter().filter(|(_, v)| v.is_some()).count();
            let passed = col.iter().filter(|(_, v)| *v == Some(true)).count();
            out.push(MetricSummary {
                name: name.clone(),
                stats: MetricStats::PassFail { n, passed },
                not_applicable: col.len() - n,
            });
            continue;
        }
        let col = numeric_column(table, name);
        let mut v: Vec<f64> = col.iter().filter_map(|(_, v)| *v).collect();
        let na = col.len() - v.len();
        v.sort_by(f64::total_cmp);
        let stats = if v.is_empty() {
            MetricStats::Empty
        } else {
            let n = v.len();
            let mean = v.iter().sum::<f64>() / n as f64;
            let std = if n > 1 {
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                0.0
            };
            MetricStats::Numeric {
                n,
                mean,
                std,
                min: v[0],
                percentiles: PERCENTILES.map(|q| percentile(&v, q)),
                max: v[n - 1],
            }
        };
        out.push(MetricSummary {
            name: name.clone(),
            stats,
            not_applicable: na,
        });
    }
    let (warned, warnings) = match table.column_index(WARNINGS_COLUMN) {
        Some(w) => {
            let mut count: std::collections::BTreeMap<&str, usize> = Default::default();
            let mut warned = 0;
            for r in table.rows.values() {
                let cell = split_warnings(&r[w]);
                warned += usize::from(!cell.is_empty());
                let distinct: std::collections::BTreeSet<&str> = cell.into_iter().collect();
                for text in distinct {
                    *count.entry(text).or_default() += 1;
                }
            }
            let mut list: Vec<(String, usize)> =
                count.into_iter().map(|(t, n)| (t.to_string(), n)).collect();
            list.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
            list.truncate(10);
            (warned, list)
        }
        // A table written before the column existed.
        None => (0, Vec::new()),
    };
    SweepSummary {
        runs: table.rows.len(),
        ok,
        failed: table.rows.len() - ok,
        failures,
        metrics: out,
        warned,
        warnings,
    }
}

/// A number for a table cell: 4 significant digits.
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

impl SweepSummary {
    /// `summary.md`: a title, `intro` lines, the metric table, the pass
    /// rates and the first failures.
    pub fn markdown(&self, title: &str, intro: &[String]) -> String {
        let mut s = format!("# {title}\n\n");
        for l in intro {
            s.push_str(l);
            s.push('\n');
        }
        s.push_str(&format!(
            "\nRuns: {} ({} ok, {} failed); {} with warnings.\n\n",
            self.runs, self.ok, self.failed, self.warned
        ));
        let numeric: Vec<&MetricSummary> = self
            .metrics
            .iter()
            .filter(|m| !matches!(m.stats, MetricStats::PassFail { .. }))
            .collect();
        if !numeric.is_empty() {
            s.push_str(
                "| metric | n | mean | std | min | p5 | p25 | p50 | p75 | p95 | max | n/a |\n",
            );
            s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
            for m in numeric {
                match &m.stats {
                    MetricStats::Numeric {
                        n,
                        mean,
                        std,
                        min,
                        percentiles,
                        max,
                    } => {
                        let p: Vec<String> = percentiles.iter().map(|v| num(*v)).collect();
                        s.push_str(&format!(
                            "| {} | {n} | {} | {} | {} | {} | {} | {} |\n",
                            m.name,
                            num(*mean),
                            // One value has no spread to estimate.
                            if *n > 1 { num(*std) } else { "-".to_string() },
                            num(*min),
                            p.join(" | "),
                            num(*max),
                            m.not_applicable
                        ));
                    }
                    _ => s.push_str(&format!(
                        "| {} | 0 | | | | | | | | | | {} |\n",
                        m.name, m.not_applicable
                    )),
                }
            }
            s.push_str("\nStandard deviation with n - 1; percentiles interpolate linearly between order statistics; n/a: runs where the metric does not apply.\n");
        }
        let pf: Vec<&MetricSummary> = self
            .metrics
            .iter()
            .filter(|m| matches!(m.stats, MetricStats::PassFail { .. }))
            .collect();
        if !pf.is_empty() {
            s.push_str(
                "\n| criterion | n | passed | pass rate | n/a |\n|---|---:|---:|---:|---:|\n",
            );
            for m in pf {
                if let MetricStats::PassFail { n, passed } = m.stats {
                    let rate = if n > 0 {
                        format!("{:.1} %", 100.0 * passed as f64 / n as f64)
                    } else {
                        "-".into()
                    };
                    s.push_str(&format!(
                        "| {} | {n} | {passed} | {rate} | {} |\n",
                        m.name, m.not_applicable
                    ));
                }
            }
        }
        if !self.warnings.is_empty() {
            s.push_str(&format!(
                "\nWarnings ({} runs; the `warnings` column of results.csv has each run's; most frequent first):\n\n| runs | warning |\n|---:|---|\n",
                self.warned
            ));
            for (text, n) in &self.warnings {
                s.push_str(&format!("| {n} | {} |\n", text.replace('|', "\\|")));
            }
        }
        if !self.failures.is_empty() {
            s.push_str("\nFirst failed runs:\n\n");
            for (run, msg) in &self.failures {
                s.push_str(&format!("- run {run}: {msg}\n"));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_match_numpy() {
        // numpy.percentile([1, 2, 3, 4, 10], [5, 25, 50, 75, 95])
        // = [1.2, 2.0, 3.0, 4.0, 8.8]
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        let p: Vec<f64> = PERCENTILES.iter().map(|q| percentile(&v, *q)).collect();
        for (a, b) in p.iter().zip([1.2, 2.0, 3.0, 4.0, 8.8]) {
            assert!((a - b).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn pass_fail_columns_give_a_rate() {
        let mut t = ResultsTable {
            header: vec!["run".into(), "ok_lane".into(), "status".into()],
            ..Default::default()
        };
        for (i, v) in ["pass", "fail", "pass", ""].iter().enumerate() {
            t.rows
                .insert(i as u64, vec![i.to_string(), v.to_string(), "ok".into()]);
        }
        let s = summarize(&t, &["ok_lane".into()]);
        assert_eq!(
            s.metrics[0].stats,
            MetricStats::PassFail { n: 3, passed: 2 }
        );
        assert_eq!(s.metrics[0].not_applicable, 1);
        assert!(s.markdown("x", &[]).contains("66.7 %"));
        assert_eq!(s.warned, 0);
    }

    #[test]
    fn warnings_are_counted_by_run() {
        let mut t = ResultsTable {
            header: vec!["run".into(), "warnings".into(), "status".into()],
            ..Default::default()
        };
        for (i, w) in ["", "a | b", "b", "b | b", "c"].iter().enumerate() {
            t.rows
                .insert(i as u64, vec![i.to_string(), w.to_string(), "ok".into()]);
        }
        let s = summarize(&t, &[]);
        assert_eq!(s.warned, 4);
        assert_eq!(
            s.warnings,
            [
                ("b".to_string(), 3),
                ("a".to_string(), 1),
                ("c".to_string(), 1)
            ]
        );
        let md = s.markdown("x", &[]);
        assert!(md.contains("5 ok, 0 failed); 4 with warnings."), "{md}");
        assert!(md.contains("| 3 | b |"), "{md}");
    }

    #[test]
    fn one_value_has_no_spread() {
        let mut t = ResultsTable {
            header: vec!["run".into(), "m".into(), "status".into()],
            ..Default::default()
        };
        t.rows
            .insert(0, vec!["0".into(), "2.5".into(), "ok".into()]);
        let md = summarize(&t, &["m".into()]).markdown("x", &[]);
        assert!(md.contains("| m | 1 | 2.500 | - | 2.500 |"), "{md}");
    }
}
