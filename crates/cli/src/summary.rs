//! Key numbers of a run: how closely the yaw rate follows the neutral-steer
//! reference, the lateral acceleration, the final speed and the peak
//! actuator currents; as a text table, a markdown table and JSON.
//!
//! The numbers are metrics of the simulation library
//! (`bondsim_drive::metrics`); a metric that does not apply to the run
//! (the yaw ratio of a straight run, say) is shown as `n/a` and given as
//! `null` in JSON, with the reason under `not_applicable`.

use std::collections::BTreeMap;

use bondsim_drive::metrics::catalogue;
use bondsim_sim::metrics::MetricValue;
use bondsim_sim::trace::Trace;
use serde::Serialize;
use thiserror::Error;

pub use bondsim_drive::metrics::{DEFAULT_STEADY_FROM as STEADY_FROM, G};

/// Why a trace column could not be used.
#[derive(Debug, Error)]
pub enum SummaryError {
    /// The trace lacks a column a figure or the summary needs.
    #[error("{case}: the trace has no column `{column}`")]
    MissingColumn {
        /// The run.
        case: String,
        /// The column.
        column: String,
    },
}

/// The summary of one run. Means and ranges are over the steady-state
/// window `t >= steady_from`; peaks are of the absolute value over the
/// whole run. `None` = not applicable (the reason is in `not_applicable`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The run's name.
    pub case: String,
    /// Start of the steady-state window \[s\].
    pub steady_from: f64,
    /// Mean yaw rate divided by the mean neutral-steer yaw rate over the
    /// window \[-\] (metric `yaw_ratio`).
    pub yaw_rate_ratio: Option<f64>,
    /// Mean lateral acceleration over the window \[g\].
    pub ay_mean_g: Option<f64>,
    /// Smallest lateral acceleration over the window \[g\].
    pub ay_min_g: Option<f64>,
    /// Largest lateral acceleration over the window \[g\].
    pub ay_max_g: Option<f64>,
    /// Forward speed at the end \[m/s\].
    pub final_speed: Option<f64>,
    /// Peak |steering-motor current| \[A\].
    pub peak_steer_current: Option<f64>,
    /// Peak |left-rear brake-motor current| \[A\].
    pub peak_brake_current_rl: Option<f64>,
    /// Metric name -> why it does not apply, for every `None` above.
    pub not_applicable: BTreeMap<String, String>,
    /// The run's warnings: parameters outside their plausible range and
    /// conditions counted during the run (wheels off the ground, ...).
    pub warnings: Vec<String>,
}

/// The metrics of the table, in column order: (metric name, decimals).
const METRICS: [(&str, usize); 7] = [
    ("yaw_ratio", 3),
    ("ay_mean_g", 3),
    ("ay_min_g", 3),
    ("ay_max_g", 3),
    ("final_speed", 2),
    ("peak_steer_current", 2),
    ("peak_brake_current_rl", 2),
];

impl Summary {
    /// Computes the summary of `trace` for the window `t >= steady_from`.
    pub fn from_trace(case: &str, trace: &Trace, steady_from: f64) -> Self {
        let set = catalogue(steady_from);
        let mut not_applicable = BTreeMap::new();
        let mut v = [None; 7];
        for (slot, (name, _)) in v.iter_mut().zip(METRICS) {
            match set.evaluate(name, trace) {
                Ok(MetricValue::Value(x)) => *slot = Some(x),
                Ok(MetricValue::NotApplicable { reason }) => {
                    not_applicable.insert(name.to_string(), reason);
                }
                Err(e) => {
                    not_applicable.insert(name.to_string(), e.to_string());
                }
            }
        }
        Self {
            case: case.to_string(),
            steady_from,
            yaw_rate_ratio: v[0],
            ay_mean_g: v[1],
            ay_min_g: v[2],
            ay_max_g: v[3],
            final_speed: v[4],
            peak_steer_current: v[5],
            peak_brake_current_rl: v[6],
            not_applicable,
            warnings: Vec::new(),
        }
    }

    fn values(&self) -> [Option<f64>; 7] {
        [
            self.yaw_rate_ratio,
            self.ay_mean_g,
            self.ay_min_g,
            self.ay_max_g,
            self.final_speed,
            self.peak_steer_current,
            self.peak_brake_current_rl,
        ]
    }

    fn cells(&self) -> [String; 8] {
        let mut c: [String; 8] = Default::default();
        c[0] = self.case.clone();
        for (k, (v, (_, d))) in self.values().iter().zip(METRICS).enumerate() {
            c[k + 1] = v.map_or_else(|| "n/a".to_string(), |x| fixed(x, d));
        }
        c
    }
}

/// `x` with `d` decimals, without the minus sign of a value that rounds
/// to zero (a car at rest rocking at -0.3 mm/s shows "0.00", not "-0.00").
fn fixed(x: f64, d: usize) -> String {
    let s = format!("{x:.d$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

const HEADERS: [&str; 8] = [
    "case",
    "yaw rate / neutral",
    "ay mean [g]",
    "ay min [g]",
    "ay max [g]",
    "final u [m/s]",
    "peak steer I [A]",
    "peak RL brake I [A]",
];

/// What the columns mean, for the text and markdown tables.
fn legend(rows: &[Summary]) -> String {
    let from = rows.first().map_or(STEADY_FROM, |s| s.steady_from);
    let mut s = format!(
        "Steady state: t >= {from} s. yaw rate / neutral = mean yaw rate / mean neutral-steer yaw rate; \
         ay in g (g = {G} m/s^2); peaks are of |current| over the whole run."
    );
    for r in rows {
        for (name, why) in &r.not_applicable {
            s.push_str(&format!("\n{}: {name} n/a: {why}", r.case));
        }
    }
    for r in rows {
        let n = r.warnings.len();
        s.push_str(&format!(
            "\n{}: {n} warning{}",
            r.case,
            if n == 1 { "" } else { "s" }
        ));
        for w in &r.warnings {
            s.push_str(&format!("\n{}: warning: {w}", r.case));
        }
    }
    s
}

/// A plain-text table with aligned columns, one row per run.
pub fn text_table(rows: &[Summary]) -> String {
    let cells: Vec<[String; 8]> = rows.iter().map(Summary::cells).collect();
    let width: Vec<usize> = (0..HEADERS.len())
        .map(|j| {
            cells
                .iter()
                .map(|c| c[j].len())
                .chain([HEADERS[j].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |c: &[&str]| {
        let mut s = String::new();
        for (j, cell) in c.iter().enumerate() {
            if j == 0 {
                s.push_str(&format!("{cell:<w$}", w = width[j]));
            } else {
                s.push_str(&format!("  {cell:>w$}", w = width[j]));
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(&HEADERS);
    for c in &cells {
        out.push_str(&line(&c.iter().map(String::as_str).collect::<Vec<_>>()));
    }
    out.push_str(&legend(rows));
    out.push('\n');
    out
}

/// A markdown document with the table.
pub fn markdown(title: &str, rows: &[Summary]) -> String {
    let mut out = format!("# {title}\n\n| {} |\n|", HEADERS.join(" | "));
    for j in 0..HEADERS.len() {
        out.push_str(if j == 0 { "---|" } else { "---:|" });
    }
    out.push('\n');
    for s in rows {
        out.push_str(&format!("| {} |\n", s.cells().join(" | ")));
    }
    out.push('\n');
    out.push_str(&legend(rows));
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(yaw_ref: f64) -> Trace {
        let names = [
            "t",
            "u",
            "yaw_rate",
            "yaw_rate_ref",
            "ay",
            "steer_motor_current",
            "brake_current_rl",
        ];
        let mut tr = Trace::new(names.iter().map(|s| s.to_string()).collect(), 11);
        for k in 0..=10 {
            let t = f64::from(k);
            let ay = if k % 2 == 0 { 1.0 } else { 3.0 };
            tr.push_row(&[t, 12.0 - 0.1 * t, 0.4, yaw_ref, ay * G, -2.0 * t, 0.5]);
        }
        tr
    }

    fn close(a: Option<f64>, b: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() < 1e-12)
    }

    #[test]
    fn values_that_round_to_zero_have_no_minus_sign() {
        assert_eq!(fixed(-0.0003, 2), "0.00");
        assert_eq!(fixed(-0.0, 3), "0.000");
        assert_eq!(fixed(-0.004, 2), "0.00");
        assert_eq!(fixed(-0.005_1, 2), "-0.01");
        assert_eq!(fixed(-12.5, 1), "-12.5");
        assert_eq!(fixed(0.25, 2), "0.25");
    }

    #[test]
    fn numbers_over_the_window() {
        let s = Summary::from_trace("x", &trace(0.5), 5.0);
        assert!(close(s.yaw_rate_ratio, 0.8));
        // Rows t = 5..10: ay 3,1,3,1,3,1 g.
        assert!(close(s.ay_mean_g, 2.0));
        assert!(close(s.ay_min_g, 1.0) && close(s.ay_max_g, 3.0));
        assert!(close(s.final_speed, 11.0));
        assert!(close(s.peak_steer_current, 20.0));
        assert!(close(s.peak_brake_current_rl, 0.5));
        assert!(s.not_applicable.is_empty());
        let text = text_table(std::slice::from_ref(&s));
        assert!(text.contains("0.800") && text.contains("20.00"), "{text}");
        let md = markdown("Demo", &[s]);
        assert!(md.starts_with("# Demo\n\n| case |"), "{md}");
        assert_eq!(md.lines().filter(|l| l.starts_with('|')).count(), 3, "{md}");
    }

    #[test]
    fn what_does_not_apply_is_na_with_a_reason() {
        // Straight run: no reference yaw rate.
        let s = Summary::from_trace("x", &trace(0.0), 5.0);
        assert_eq!(s.yaw_rate_ratio, None);
        assert!(s.not_applicable["yaw_ratio"].contains("straight"), "{s:?}");
        let text = text_table(std::slice::from_ref(&s));
        assert!(
            text.contains("n/a") && text.contains("yaw_ratio n/a"),
            "{text}"
        );
        let json = serde_json::to_value(&s).unwrap();
        assert!(json["yaw_rate_ratio"].is_null());
        // Window past the end, and a trace without the columns.
        let s = Summary::from_trace("x", &trace(0.5), 11.0);
        assert!(s.not_applicable["ay_mean_g"].contains("t >= 11"), "{s:?}");
        let s = Summary::from_trace("x", &Trace::new(vec!["t".into()], 0), 0.0);
        assert!(s.not_applicable["final_speed"].contains("`u`"), "{s:?}");
        assert_eq!(s.not_applicable.len(), 7);
    }
}
