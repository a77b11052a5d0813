//! The metrics a sweep records, by name.
//!
//! This crate computes no metric itself: a [`MetricSet`] hands the runner
//! the metrics library's values. [`DriveMetrics`] is the drive catalogue
//! of `bondsim_drive::metrics`, with the steady-state window that
//! `bondsim run` uses, so a sweep's row and a single run report the same
//! numbers by construction. Other sets (test procedures with pass/fail
//! verdicts) implement the same trait.

use bondsim_drive::metrics::{DEFAULT_STEADY_FROM, catalogue};
use bondsim_drive::scenario::Scenario;
use bondsim_sim::metrics::MetricValue as LibValue;
use bondsim_sim::trace::Trace;

/// One metric of one run.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricValue {
    /// A number, in the metric's unit.
    Value(f64),
    /// The verdict of a pass/fail criterion.
    Pass(bool),
    /// The metric does not apply to this run (the reason is kept for
    /// messages; the results cell is empty).
    NotApplicable(String),
}

impl MetricValue {
    /// The `results.csv` cell: a number in shortest round-trip form,
    /// `pass`/`fail`, or empty.
    pub fn cell(&self) -> String {
        match self {
            Self::Value(v) => format!("{v:?}"),
            Self::Pass(true) => "pass".into(),
            Self::Pass(false) => "fail".into(),
            Self::NotApplicable(_) => String::new(),
        }
    }
}

/// Metrics by name.
pub trait MetricSet: Sync {
    /// `Ok` if `name` is a known metric; else what the known ones are.
    fn check(&self, name: &str) -> Result<(), String>;

    /// Trace columns the metrics need beyond the standard ones.
    fn columns(&self, _name: &str) -> Vec<String> {
        Vec::new()
    }

    /// The values of metrics `names` (all known) for a run of `scenario`
    /// that gave `trace`, in that order.
    fn evaluate(&self, names: &[String], scenario: &Scenario, trace: &Trace) -> Vec<MetricValue>;

    /// Name, unit and meaning of every metric, for listings.
    fn list(&self) -> Vec<(String, String, String)>;
}

/// The steady-state window of a run of `duration` s, as `bondsim run`
/// takes it: from 5 s, or over the second half of a shorter run.
pub fn steady_from(duration: f64) -> f64 {
    if duration > DEFAULT_STEADY_FROM {
        DEFAULT_STEADY_FROM
    } else {
        0.5 * duration
    }
}

/// The drive metrics of `bondsim_drive::metrics` (`yaw_ratio`,
/// `final_speed`, `max_abs_slip_rl`, ...).
///
/// ```
/// use bondsim_sweep::metrics::{DriveMetrics, MetricSet};
/// assert!(DriveMetrics.check("max_abs_slip_rl").is_ok());
/// assert!(DriveMetrics.check("nope").unwrap_err().contains("yaw_ratio"));
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct DriveMetrics;

impl MetricSet for DriveMetrics {
    fn check(&self, name: &str) -> Result<(), String> {
        let set = catalogue(DEFAULT_STEADY_FROM);
        match set.get(name) {
            Some(_) => Ok(()),
            None => Err(set
                .evaluate(name, &Trace::new(Vec::new(), 0))
                .err()
                .map_or_else(|| format!("unknown metric `{name}`"), |e| e.to_string())),
        }
    }

    fn evaluate(&self, names: &[String], scenario: &Scenario, trace: &Trace) -> Vec<MetricValue> {
        let set = catalogue(steady_from(scenario.sim.duration));
        names
            .iter()
            .map(|n| match set.evaluate(n, trace) {
                Ok(LibValue::Value(v)) => MetricValue::Value(v),
                Ok(LibValue::NotApplicable { reason }) => MetricValue::NotApplicable(reason),
                Err(e) => MetricValue::NotApplicable(e.to_string()),
            })
            .collect()
    }

    fn list(&self) -> Vec<(String, String, String)> {
        // The window follows the run's duration ([`steady_from`]).
        let window = format!("over t >= {DEFAULT_STEADY_FROM} s");
        let actual = format!(
            "over t >= {DEFAULT_STEADY_FROM} s (the second half of a run of {} s or less)",
            2.0 * DEFAULT_STEADY_FROM
        );
        catalogue(DEFAULT_STEADY_FROM)
            .list()
            .into_iter()
            .map(|m| {
                let d = m.description.replace(&window, &actual);
                (m.name.clone(), m.unit.clone(), d)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_listed_window_says_it_follows_the_duration() {
        let list = DriveMetrics.list();
        let yaw = list.iter().find(|(n, _, _)| n == "yaw_ratio").unwrap();
        assert!(
            yaw.2
                .ends_with("over t >= 5 s (the second half of a run of 10 s or less)"),
            "{}",
            yaw.2
        );
        assert_eq!(steady_from(2.0), 1.0);
        assert_eq!(steady_from(12.0), DEFAULT_STEADY_FROM);
    }
}
