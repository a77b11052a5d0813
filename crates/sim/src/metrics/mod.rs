//! Metrics of a trace, by name.
//!
//! A *metric* turns a [`Trace`] into one number with a unit, or says why it
//! does not apply to that run ([`MetricValue::NotApplicable`]); it never
//! returns NaN or an infinity. A [`MetricSet`] holds metrics under unique
//! names, lists them with units and descriptions, and evaluates one by
//! name, so the CLI summary, batch runs and bindings share one definition
//! of, for example, `yaw_ratio` (the vehicle drive's catalogue is
//! `bondsim_drive::metrics`).
//!
//! | module | what |
//! |---|---|
//! | [`signal`] | functions on sampled signals (value at a time, peaks, response times, linear fits) used by metrics and test procedures |
//! | [`generic`] | metrics on any column: final value, peak of the absolute value, mean/min/max over a window, ratio of two means |
//!
//! ```
//! use bondsim_sim::metrics::{MetricSet, MetricValue, generic::Final};
//! use bondsim_sim::trace::Trace;
//! let mut tr = Trace::new(vec!["t".into(), "u".into()], 2);
//! tr.push_row(&[0.0, 12.5]);
//! tr.push_row(&[1.0, 12.0]);
//! let mut set = MetricSet::new();
//! set.insert(Final::new("final_speed", "u", "m/s", "forward speed at the end")).unwrap();
//! assert_eq!(set.evaluate("final_speed", &tr).unwrap(), MetricValue::Value(12.0));
//! assert!(set.evaluate("nope", &tr).is_err());
//! ```

pub mod generic;
pub mod signal;

use serde::Serialize;
use thiserror::Error;

use crate::trace::Trace;

/// The result of evaluating a metric on a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum MetricValue {
    /// A finite value, in the metric's unit.
    Value(f64),
    /// The metric does not apply to this run (a column is missing, the
    /// window is empty, a reference is zero, ...); `reason` says which.
    NotApplicable {
        /// Why, in words.
        reason: String,
    },
}

impl MetricValue {
    /// `Value(v)` if `v` is finite, otherwise `NotApplicable` with `reason`.
    pub fn finite_or(v: f64, reason: impl FnOnce() -> String) -> Self {
        if v.is_finite() {
            Self::Value(v)
        } else {
            Self::NotApplicable { reason: reason() }
        }
    }

    /// `NotApplicable` with `reason`.
    pub fn not_applicable(reason: impl Into<String>) -> Self {
        Self::NotApplicable {
            reason: reason.into(),
        }
    }

    /// The value, if there is one.
    pub fn value(&self) -> Option<f64> {
        match self {
            Self::Value(v) => Some(*v),
            Self::NotApplicable { .. } => None,
        }
    }

    /// The value formatted with `decimals` decimals, or `n/a`.
    pub fn display(&self, decimals: usize) -> String {
        match self {
            Self::Value(v) => format!("{v:.decimals$}"),
            Self::NotApplicable { .. } => "n/a".to_string(),
        }
    }
}

/// What a metric is: its name, unit and meaning.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MetricInfo {
    /// Unique name, e.g. `yaw_ratio` (lower case, `_` separated).
    pub name: String,
    /// SI unit (`-` for a pure number).
    pub unit: String,
    /// One sentence: what is measured, over which part of the run.
    pub description: String,
}

/// A number computed from a trace.
pub trait Metric: Send + Sync {
    /// Name, unit and description.
    fn info(&self) -> &MetricInfo;
    /// The metric of `trace`; never NaN or infinite.
    fn evaluate(&self, trace: &Trace) -> MetricValue;
}

/// Why a metric set could not be built or queried.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MetricError {
    /// No metric has that name.
    #[error("unknown metric `{name}`; known metrics: {available}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        available: String,
    },
    /// Two metrics of one set share a name.
    #[error("metric `{name}` is defined twice")]
    Duplicate {
        /// The name.
        name: String,
    },
}

/// Metrics under unique names, in insertion order.
#[derive(Default)]
pub struct MetricSet {
    metrics: Vec<Box<dyn Metric>>,
}

impl std::fmt::Debug for MetricSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.metrics.iter().map(|m| &m.info().name))
            .finish()
    }
}

impl MetricSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a metric; its name must be new to the set.
    pub fn insert(&mut self, metric: impl Metric + 'static) -> Result<(), MetricError> {
        let name = &metric.info().name;
        if self.get(name).is_some() {
            return Err(MetricError::Duplicate { name: name.clone() });
        }
        self.metrics.push(Box::new(metric));
        Ok(())
    }

    /// Name, unit and description of every metric, in insertion order.
    pub fn list(&self) -> Vec<&MetricInfo> {
        self.metrics.iter().map(|m| m.info()).collect()
    }

    /// The metric called `name`.
    pub fn get(&self, name: &str) -> Option<&dyn Metric> {
        self.metrics
            .iter()
            .find(|m| m.info().name == name)
            .map(|m| m.as_ref())
    }

    /// Evaluates the metric called `name` on `trace`.
    pub fn evaluate(&self, name: &str, trace: &Trace) -> Result<MetricValue, MetricError> {
        self.get(name)
            .map(|m| m.evaluate(trace))
            .ok_or_else(|| MetricError::Unknown {
                name: name.to_string(),
                available: self
                    .metrics
                    .iter()
                    .map(|m| m.info().name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Every metric of the set on `trace`, in insertion order.
    pub fn evaluate_all(&self, trace: &Trace) -> Vec<(&MetricInfo, MetricValue)> {
        self.metrics
            .iter()
            .map(|m| (m.info(), m.evaluate(trace)))
            .collect()
    }
}

#[cfg(test)]
mod tests;
