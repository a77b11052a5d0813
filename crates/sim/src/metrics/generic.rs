//! Metrics on any trace column, knowing no signal name in advance.

use super::{Metric, MetricInfo, MetricValue};
use crate::trace::Trace;

fn info(name: &str, unit: &str, description: &str) -> MetricInfo {
    MetricInfo {
        name: name.to_string(),
        unit: unit.to_string(),
        description: description.to_string(),
    }
}

/// The column `column`, or why it cannot be used.
fn column(trace: &Trace, column: &str) -> Result<Vec<f64>, MetricValue> {
    let v = trace.column(column).ok_or_else(|| {
        MetricValue::not_applicable(format!("the trace has no column `{column}`"))
    })?;
    if v.is_empty() {
        return Err(MetricValue::not_applicable("the trace has no rows"));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(MetricValue::not_applicable(format!(
            "column `{column}` is not finite in row {}",
            i + 1
        )));
    }
    Ok(v)
}

/// The values of `column` in rows with `t >= from`.
fn window(trace: &Trace, col: &str, from: f64) -> Result<Vec<f64>, MetricValue> {
    let t = column(trace, "t")?;
    let v = column(trace, col)?;
    let w: Vec<f64> = t
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= from)
        .map(|(_, v)| v)
        .collect();
    if w.is_empty() {
        return Err(MetricValue::not_applicable(format!(
            "no trace row at t >= {from} s (the run ends at {} s)",
            t.last().copied().unwrap_or(0.0)
        )));
    }
    Ok(w)
}

/// Value of a column in the last row.
#[derive(Debug, Clone)]
pub struct Final {
    info: MetricInfo,
    column: String,
}

impl Final {
    /// The last value of `column`, in `unit`.
    pub fn new(name: &str, column: &str, unit: &str, description: &str) -> Self {
        Self {
            info: info(name, unit, description),
            column: column.to_string(),
        }
    }
}

impl Metric for Final {
    fn info(&self) -> &MetricInfo {
        &self.info
    }
    fn evaluate(&self, trace: &Trace) -> MetricValue {
        match column(trace, &self.column) {
            Ok(v) => MetricValue::Value(v[v.len() - 1]),
            Err(na) => na,
        }
    }
}

/// Largest `|value|` of a column over the whole run, times `scale`.
#[derive(Debug, Clone)]
pub struct MaxAbs {
    info: MetricInfo,
    column: String,
    scale: f64,
}

impl MaxAbs {
    /// The peak of `|column|` times `scale` (e.g. 180/pi for degrees), in `unit`.
    pub fn new(name: &str, column: &str, scale: f64, unit: &str, description: &str) -> Self {
        Self {
            info: info(name, unit, description),
            column: column.to_string(),
            scale,
        }
    }
}

impl Metric for MaxAbs {
    fn info(&self) -> &MetricInfo {
        &self.info
    }
    fn evaluate(&self, trace: &Trace) -> MetricValue {
        match column(trace, &self.column) {
            Ok(v) => MetricValue::Value(self.scale * v.iter().fold(0.0f64, |a, b| a.max(b.abs()))),
            Err(na) => na,
        }
    }
}

/// Which statistic of a window [`WindowStat`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stat {
    /// Arithmetic mean of the samples.
    Mean,
    /// Smallest sample.
    Min,
    /// Largest sample.
    Max,
}

/// Mean, minimum or maximum of a column over the rows with `t >= from`,
/// times `scale`.
#[derive(Debug, Clone)]
pub struct WindowStat {
    info: MetricInfo,
    column: String,
    stat: Stat,
    from: f64,
    scale: f64,
}

impl WindowStat {
    /// `stat` of `column` over `t >= from` \[s\], times `scale`, in `unit`.
    pub fn new(
        name: &str,
        column: &str,
        stat: Stat,
        from: f64,
        scale: f64,
        unit: &str,
        description: &str,
    ) -> Self {
        Self {
            info: info(name, unit, description),
            column: column.to_string(),
            stat,
            from,
            scale,
        }
    }
}

impl Metric for WindowStat {
    fn info(&self) -> &MetricInfo {
        &self.info
    }
    fn evaluate(&self, trace: &Trace) -> MetricValue {
        let w = match window(trace, &self.column, self.from) {
            Ok(w) => w,
            Err(na) => return na,
        };
        let v = match self.stat {
            Stat::Mean => w.iter().sum::<f64>() / w.len() as f64,
            Stat::Min => w.iter().copied().fold(f64::INFINITY, f64::min),
            Stat::Max => w.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        };
        MetricValue::finite_or(self.scale * v, || {
            "the window's statistic overflowed".into()
        })
    }
}

/// Mean of one column divided by the mean of another over `t >= from`.
///
/// Not applicable when the denominator's mean is smaller in magnitude than
/// `min_denominator`, or when the denominator is not steady: when its
/// samples spread (max - min) by more than `max_spread` times its mean's
/// magnitude (a ratio of means of oscillating signals means nothing).
#[derive(Debug, Clone)]
pub struct RatioOfMeans {
    info: MetricInfo,
    numerator: String,
    denominator: String,
    from: f64,
    min_denominator: f64,
    max_spread: f64,
}

impl RatioOfMeans {
    /// `mean(numerator) / mean(denominator)` over `t >= from` \[s\].
    /// `min_denominator` is in the denominator's unit (>= 0); `max_spread`
    /// is a fraction (e.g. 0.5).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        numerator: &str,
        denominator: &str,
        from: f64,
        min_denominator: f64,
        max_spread: f64,
        unit: &str,
        description: &str,
    ) -> Self {
        Self {
            info: info(name, unit, description),
            numerator: numerator.to_string(),
            denominator: denominator.to_string(),
            from,
            min_denominator,
            max_spread,
        }
    }
}

impl Metric for RatioOfMeans {
    fn info(&self) -> &MetricInfo {
        &self.info
    }
    fn evaluate(&self, trace: &Trace) -> MetricValue {
        let (num, den) = match (
            window(trace, &self.numerator, self.from),
            window(trace, &self.denominator, self.from),
        ) {
            (Ok(n), Ok(d)) => (n, d),
            (Err(na), _) | (_, Err(na)) => return na,
        };
        let mn = num.iter().sum::<f64>() / num.len() as f64;
        let md = den.iter().sum::<f64>() / den.len() as f64;
        if md.abs() <= self.min_denominator || !md.is_finite() {
            return MetricValue::not_applicable(format!(
                "the mean of `{}` over t >= {} s is {md:.3e}, below {:.1e} in magnitude (e.g. a straight run)",
                self.denominator, self.from, self.min_denominator
            ));
        }
        let lo = den.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = den.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi - lo > self.max_spread * md.abs() {
            return MetricValue::not_applicable(format!(
                "`{}` is not steady over t >= {} s (range {lo:.3e} .. {hi:.3e} about a mean of {md:.3e})",
                self.denominator, self.from
            ));
        }
        MetricValue::finite_or(mn / md, || "the ratio overflowed".into())
    }
}
