//! Axes of a sweep: which scenario key varies, and over what.

use std::fmt;

use crate::distribution::Distribution;

/// One value an axis gives to a run, typed as TOML types it.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValue {
    /// A floating-point number.
    Float(f64),
    /// An integer (seeds, counts).
    Int(i64),
    /// A string (e.g. `control.yaw = "brake"`, `road.iso_class = "D"`).
    Text(String),
    /// A boolean.
    Bool(bool),
}

impl AxisValue {
    /// The value as TOML.
    pub fn to_toml(&self) -> toml::Value {
        match self {
            Self::Float(v) => toml::Value::Float(*v),
            Self::Int(v) => toml::Value::Integer(*v),
            Self::Text(v) => toml::Value::String(v.clone()),
            Self::Bool(v) => toml::Value::Boolean(*v),
        }
    }

    /// A TOML scalar as an axis value; `None` for tables, arrays, dates.
    pub fn from_toml(v: &toml::Value) -> Option<Self> {
        match v {
            toml::Value::Float(f) => Some(Self::Float(*f)),
            toml::Value::Integer(i) => Some(Self::Int(*i)),
            toml::Value::String(s) => Some(Self::Text(s.clone())),
            toml::Value::Boolean(b) => Some(Self::Bool(*b)),
            _ => None,
        }
    }

    /// The value as a number, for statistics and figures (`None` for text;
    /// booleans are 0 and 1).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Float(v) => Some(*v),
            Self::Int(v) => Some(*v as f64),
            Self::Bool(b) => Some(f64::from(u8::from(*b))),
            Self::Text(_) => None,
        }
    }
}

/// As written in `results.csv`: floats in Rust's shortest round-trip form,
/// so reading a cell back gives the same bits.
impl fmt::Display for AxisValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Float(v) => write!(f, "{v:?}"),
            Self::Int(v) => write!(f, "{v}"),
            Self::Text(v) => write!(f, "{v}"),
            Self::Bool(v) => write!(f, "{v}"),
        }
    }
}

/// What an axis ranges over.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisKind {
    /// Discrete levels: a `values` list or a `range`. A full factorial
    /// crosses them; a sampled design picks one level per run.
    Levels(Vec<AxisValue>),
    /// A continuous distribution (sampled designs only).
    Distribution(Distribution),
    /// A fresh integer seed in `0..2^63` for every run.
    Seed,
}

/// One axis of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario key, e.g. `initial.speed` or
    /// `vehicle.tyre.road_friction` (the scenario's `[vehicle]` overrides).
    pub key: String,
    /// Its values.
    pub kind: AxisKind,
    /// 1-based line of `key` in the sweep file, for messages.
    pub line: usize,
}

/// How a `range` spaces its levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Equal differences.
    Linear,
    /// Equal ratios (both ends > 0).
    Log,
}

/// `count` levels from `from` to `to` inclusive; the first level is
/// `from` and the last `to` exactly. `count` >= 1 (1 gives `from`).
///
/// Linear levels are `from + (to - from) i / (count - 1)`, or, where
/// `to - from` overflows (ends near +-1.8e308), the same point as
/// `from (1 - f) + to f`. Log levels are equal ratios computed in
/// logarithms (no overflow of `to / from` for ends of 1e-308 and 1e308)
/// and rounded to 15 significant digits, so that decades and other round
/// ratios give the numbers a user writes (`1, 10, 100, 1000`, not
/// `9.999999999999998`; the rounding is far below any sweep's resolution).
///
/// ```
/// use bondsim_sweep::axis::{Scale, range_levels};
/// assert_eq!(range_levels(10.0, 25.0, 4, Scale::Linear), vec![10.0, 15.0, 20.0, 25.0]);
/// assert_eq!(range_levels(1.0, 1000.0, 4, Scale::Log), vec![1.0, 10.0, 100.0, 1000.0]);
/// assert_eq!(range_levels(2.0, 32.0, 5, Scale::Log), vec![2.0, 4.0, 8.0, 16.0, 32.0]);
/// assert_eq!(range_levels(1e-308, 1e308, 3, Scale::Log)[1], 1.0);
/// assert_eq!(range_levels(-1e308, 1e308, 3, Scale::Linear), vec![-1e308, 0.0, 1e308]);
/// ```
pub fn range_levels(from: f64, to: f64, count: usize, scale: Scale) -> Vec<f64> {
    if count <= 1 {
        return vec![from];
    }
    let last = (count - 1) as f64;
    let (ln_from, ln_to) = (from.ln(), to.ln());
    (0..count)
        .map(|i| {
            if i == 0 {
                from
            } else if i + 1 == count {
                to
            } else {
                let f = i as f64 / last;
                match scale {
                    Scale::Linear if (to - from).is_finite() => from + (to - from) * f,
                    Scale::Linear => from * (1.0 - f) + to * f,
                    Scale::Log => round_15((ln_from + (ln_to - ln_from) * f).exp()),
                }
            }
        })
        .collect()
}

/// `v` rounded to 15 significant digits (the digits an `f64` always
/// holds), through its decimal text: deterministic on every machine.
fn round_15(v: f64) -> f64 {
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.14e}").parse().unwrap_or(v)
}
