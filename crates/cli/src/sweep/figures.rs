//! The figures of a sweep, drawn from its `results.csv` in the shared
//! style of [`crate::plot`]:
//!
//! * `hist_<metric>.png`: the histogram of each numeric metric (outline of
//!   the bars; `ceil(sqrt(n))` equal bins, 5 to 50), its mean dashed;
//! * `<metric>_vs_<axis>.png`: the metric against each axis: the runs are
//!   grouped by the axis value (one group a level when the axis has at
//!   most 20 distinct values, else 10 groups of equal run counts), and the
//!   mean and the 5th and 95th percentiles of each group are drawn at the
//!   group's mean axis value;
//! * `pass_rate_<metric>_vs_<axis>.png`: for a pass/fail metric, the pass
//!   rate of each group.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use bondsim_sweep::results::ResultsTable;
use bondsim_sweep::stats::{is_pass_fail, numeric_column, pass_column, percentile};

use crate::plot::{self, Chart, PlotError, Series};

/// Groups with more distinct axis values than this are binned.
const MAX_LEVELS: usize = 20;
/// Number of bins of a continuous axis.
const BINS: usize = 10;

fn file_part(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// The axis value of each ok run as a number: numbers as they are; text
/// levels as their index in order of first appearance (returned as
/// labels).
fn axis_numbers(table: &ResultsTable, axis: &str) -> (BTreeMap<u64, f64>, Vec<String>) {
    let (Some(j), Some(s)) = (table.column_index(axis), table.column_index("status")) else {
        return (BTreeMap::new(), Vec::new());
    };
    let mut labels: Vec<String> = Vec::new();
    let numeric = table
        .rows
        .values()
        .all(|r| r[s] != "ok" || r[j].parse::<f64>().is_ok());
    let mut out = BTreeMap::new();
    for (run, r) in table.rows.iter().filter(|(_, r)| r[s] == "ok") {
        let v = if numeric {
            r[j].parse::<f64>().unwrap_or(f64::NAN)
        } else {
            let i = labels.iter().position(|l| *l == r[j]).unwrap_or_else(|| {
                labels.push(r[j].clone());
                labels.len() - 1
            });
            i as f64
        };
        out.insert(*run, v);
    }
    (out, labels)
}

/// Groups of runs by axis value: (mean axis value, runs).
fn groups(axis: &BTreeMap<u64, f64>) -> Vec<(f64, Vec<u64>)> {
    let mut pairs: Vec<(f64, u64)> = axis.iter().map(|(r, v)| (*v, *r)).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut distinct: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    distinct.dedup();
    let mut out: Vec<(f64, Vec<u64>)> = Vec::new();
    if distinct.len() <= MAX_LEVELS {
        for (v, r) in pairs {
            match out.last_mut() {
                Some((lv, runs)) if *lv == v => runs.push(r),
                _ => out.push((v, vec![r])),
            }
        }
    } else {
        let n = pairs.len();
        for b in 0..BINS {
            let chunk = &pairs[b * n / BINS..(b + 1) * n / BINS];
            if chunk.is_empty() {
                continue;
            }
            let mean = chunk.iter().map(|p| p.0).sum::<f64>() / chunk.len() as f64;
            out.push((mean, chunk.iter().map(|p| p.1).collect()));
        }
    }
    out
}

/// Draws every figure into `dir` (created); returns the files written.
pub fn draw_all(
    dir: &Path,
    table: &ResultsTable,
    axes: &[String],
    metrics: &[String],
    units: &BTreeMap<String, String>,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let mut written = Vec::new();
    let mut emit = |name: String, chart: Chart| -> Result<(), PlotError> {
        if chart.series.iter().all(|s| s.x.len() < 2) {
            return Ok(());
        }
        let path = dir.join(name);
        plot::draw(&path, &chart)?;
        written.push(path);
        Ok(())
    };
    for m in metrics {
        let label = match units.get(m) {
            Some(u) => format!("{m} [{u}]"),
            None => m.clone(),
        };
        let pass_fail = is_pass_fail(table, m);
        if !pass_fail {
            let values: BTreeMap<u64, f64> = numeric_column(table, m)
                .into_iter()
                .filter_map(|(r, v)| v.map(|v| (r, v)))
                .collect();
            if values.len() >= 2 {
                emit(
                    format!("hist_{}.png", file_part(m)),
                    histogram(m, &label, &values),
                )?;
            }
            for a in axes {
                let (ax, labels) = axis_numbers(table, a);
                if let Some(chart) = metric_vs_axis(m, &label, a, &values, &ax, &labels) {
                    emit(format!("{}_vs_{}.png", file_part(m), file_part(a)), chart)?;
                }
            }
        } else {
            let verdicts: BTreeMap<u64, bool> = pass_column(table, m)
                .into_iter()
                .filter_map(|(r, v)| v.map(|v| (r, v)))
                .collect();
            for a in axes {
                let (ax, labels) = axis_numbers(table, a);
                if let Some(chart) = pass_rate_vs_axis(m, a, &verdicts, &ax, &labels) {
                    emit(
                        format!("pass_rate_{}_vs_{}.png", file_part(m), file_part(a)),
                        chart,
                    )?;
                }
            }
        }
    }
    Ok(written)
}

fn histogram(name: &str, label: &str, values: &BTreeMap<u64, f64>) -> Chart {
    let mut v: Vec<f64> = values.values().copied().collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let (lo, hi) = (v[0], v[n - 1]);
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 50);
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0usize; bins];
    for x in &v {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    // The outline of the bars.
    let (mut xs, mut ys) = (vec![lo], vec![0.0]);
    for (b, c) in counts.iter().enumerate() {
        let left = lo + b as f64 * width;
        xs.extend([left, left + width]);
        ys.extend([*c as f64, *c as f64]);
    }
    xs.push(lo + bins as f64 * width);
    ys.push(0.0);
    let mean = v.iter().sum::<f64>() / n as f64;
    let top = counts.iter().copied().max().unwrap_or(0) as f64;
    Chart::new(
        format!("Distribution of {name} over {n} runs"),
        label.to_string(),
        format!("runs per bin (bin width {width:.3e})"),
    )
    .with(Series::new(format!("{name}, {bins} bins"), xs, ys))
    .with(Series::reference(
        format!("mean {mean:.4}"),
        vec![mean, mean],
        vec![0.0, top],
    ))
}

fn axis_label(axis: &str, labels: &[String]) -> String {
    if labels.is_empty() {
        axis.to_string()
    } else {
        let l: Vec<String> = labels
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{i} = {s}"))
            .collect();
        format!("{axis} ({})", l.join(", "))
    }
}

fn metric_vs_axis(
    metric: &str,
    label: &str,
    axis: &str,
    values: &BTreeMap<u64, f64>,
    ax: &BTreeMap<u64, f64>,
    labels: &[String],
) -> Option<Chart> {
    let g = groups(ax);
    if g.len() < 2 {
        return None;
    }
    let (mut x, mut mean, mut p5, mut p95) = (vec![], vec![], vec![], vec![]);
    for (xv, runs) in &g {
        let mut v: Vec<f64> = runs.iter().filter_map(|r| values.get(r).copied()).collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        x.push(*xv);
        mean.push(v.iter().sum::<f64>() / v.len() as f64);
        p5.push(percentile(&v, 5.0));
        p95.push(percentile(&v, 95.0));
    }
    let per = values.len() / g.len().max(1);
    Some(
        Chart::new(
            format!(
                "{metric} against {axis} ({} groups, about {per} runs each)",
                g.len()
            ),
            axis_label(axis, labels),
            label.to_string(),
        )
        .with(Series::new("mean of the group", x.clone(), mean))
        .with(Series::reference(
            "5th percentile of the group",
            x.clone(),
            p5,
        ))
        .with(Series::reference("95th percentile of the group", x, p95)),
    )
}

fn pass_rate_vs_axis(
    metric: &str,
    axis: &str,
    verdicts: &BTreeMap<u64, bool>,
    ax: &BTreeMap<u64, f64>,
    labels: &[String],
) -> Option<Chart> {
    let g = groups(ax);
    if g.len() < 2 {
        return None;
    }
    let (mut x, mut rate) = (vec![], vec![]);
    for (xv, runs) in &g {
        let v: Vec<bool> = runs
            .iter()
            .filter_map(|r| verdicts.get(r).copied())
            .collect();
        if v.is_empty() {
            continue;
        }
        x.push(*xv);
        rate.push(100.0 * v.iter().filter(|p| **p).count() as f64 / v.len() as f64);
    }
    Some(
        Chart::new(
            format!("Pass rate of {metric} against {axis}"),
            axis_label(axis, labels),
            "pass rate [%]",
        )
        .with(Series::new("pass rate of the group", x, rate)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_by_level_or_by_equal_counts() {
        let few: BTreeMap<u64, f64> = (0..12).map(|i| (i, (i % 3) as f64)).collect();
        let g = groups(&few);
        assert_eq!(g.len(), 3);
        assert!(g.iter().all(|(_, r)| r.len() == 4));
        let many: BTreeMap<u64, f64> = (0..100).map(|i| (i, i as f64 * 0.37)).collect();
        let g = groups(&many);
        assert_eq!(g.len(), BINS);
        assert!(g.iter().all(|(_, r)| r.len() == 10));
        // Group means increase.
        assert!(g.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
