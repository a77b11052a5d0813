//! Error types shared by several modules.
//!
//! Every fallible constructor in this crate validates its parameters and
//! returns a [`ParamError`] naming the offending parameter; every name lookup
//! done at set-up returns a [`SetupError`]. Nothing in this crate panics on
//! bad input.

use thiserror::Error;

/// A parameter value outside its valid range.
///
/// `key` is the parameter's name as it appears in a scenario file (for
/// example `damping` or `amplitude_deg`); the scenario layer prefixes it with
/// the table path, so a user sees `control.skyhook.damping`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{key}`: expected {expected}, found {found}")]
pub struct ParamError {
    /// Name of the parameter.
    pub key: String,
    /// What a valid value looks like, in words.
    pub expected: &'static str,
    /// The rejected value, formatted.
    pub found: String,
}

impl ParamError {
    /// Builds an error for parameter `key`.
    pub fn new(key: impl Into<String>, expected: &'static str, found: impl ToString) -> Self {
        Self {
            key: key.into(),
            expected,
            found: short_number(found.to_string()),
        }
    }

    /// Returns the same error with `prefix.` put in front of the key.
    #[must_use]
    pub fn prefixed(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.key = format!("{prefix}.{}", self.key);
        }
        self
    }
}

impl From<bondsim_ode::SettingError> for ParamError {
    fn from(e: bondsim_ode::SettingError) -> Self {
        Self {
            key: e.key.to_string(),
            expected: e.expected,
            found: short_number(e.found),
        }
    }
}

/// A number written out in full (`1e300` is 301 digits, `5e-324` 327
/// characters) in exponent form with 7 significant digits; anything else
/// unchanged.
///
/// ```
/// use bondsim_sim::error::short_number;
/// assert_eq!(short_number(1e300.to_string()), "1e300");
/// assert_eq!(short_number(1e-300.to_string()), "1e-300");
/// assert_eq!(short_number("0.5".into()), "0.5");
/// assert_eq!(short_number("`voltage`".into()), "`voltage`");
/// ```
pub fn short_number(found: String) -> String {
    if found.len() <= 24 {
        return found;
    }
    match found.parse::<f64>() {
        Ok(v) if v.is_finite() => {
            let e = format!("{v:.6e}");
            match e.split_once('e') {
                Some((m, x)) => {
                    let m = m.trim_end_matches('0').trim_end_matches('.');
                    format!("{m}e{x}")
                }
                None => e,
            }
        }
        _ => found,
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(key: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(key, "a finite number > 0", value))
    }
}

/// Checks that `value` is finite and non-negative.
pub fn non_negative(key: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(key, "a finite number >= 0", value))
    }
}

/// Checks that `value` is finite.
pub fn finite(key: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(key, "a finite number", value))
    }
}

/// Checks that `value` is strictly positive; `+inf` is allowed (no limit).
pub fn positive_or_inf(key: &str, value: f64) -> Result<f64, ParamError> {
    if value > 0.0 && !value.is_nan() {
        Ok(value)
    } else {
        Err(ParamError::new(
            key,
            "a number > 0 (inf for no limit)",
            value,
        ))
    }
}

/// Returns `Some(n)` when `value / base` is within `1e-9` relative of the
/// integer `n >= 1`.
pub fn integer_ratio(value: f64, base: f64) -> Option<usize> {
    if !(value.is_finite() && base.is_finite() && value > 0.0 && base > 0.0) {
        return None;
    }
    let r = value / base;
    let n = r.round();
    if n >= 1.0 && (r - n).abs() <= 1e-9 * n.max(1.0) && n < 1e15 {
        Some(n as usize)
    } else {
        None
    }
}

/// A failure while connecting the parts of a simulation by signal name.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SetupError {
    /// A signal that a part needs is not offered by the plant or the runner.
    #[error("{part} needs signal `{name}`, which is not among the {kind} ({available})")]
    MissingSignal {
        /// Who asked for the signal (a controller name, `runner`, `trace`, ...).
        part: String,
        /// The missing signal name.
        name: String,
        /// `measurements`, `commands`, `plant inputs` or `plant outputs`.
        kind: &'static str,
        /// The names that are available, comma separated.
        available: String,
    },
    /// Two feeds drive the same plant input.
    #[error("plant input `{name}` is driven by both `{first}` and `{second}`")]
    InputConflict {
        /// The plant input.
        name: String,
        /// The feed that claimed it first.
        first: String,
        /// The feed that tried to claim it again.
        second: String,
    },
    /// Two parts offer a measurement of the same name.
    #[error("signal `{name}` is offered by both {first} and {second}")]
    DuplicateSignal {
        /// The signal name.
        name: String,
        /// Who offered it first (`the plant outputs`, `feed `driver``, ...).
        first: String,
        /// Who offered it again.
        second: String,
    },
    /// Two controllers write the same command.
    #[error("command `{name}` is written by both `{first}` and `{second}`")]
    CommandConflict {
        /// The command signal.
        name: String,
        /// The controller that claimed it first.
        first: String,
        /// The controller that tried to claim it again.
        second: String,
    },
    /// A sensor was configured for a signal the plant does not output.
    #[error(
        "a sensor is configured for `{name}`, which the plant does not output{suggestion} (outputs: {available})"
    )]
    UnknownSensorSignal {
        /// `; did you mean `x`?`, or empty.
        suggestion: String,
        /// The configured signal name.
        name: String,
        /// The plant's output names, comma separated.
        available: String,
    },
    /// The initial state has the wrong length.
    #[error("initial state has {found} values, the plant has {expected} states")]
    InitialState {
        /// Number of plant states.
        expected: usize,
        /// Length of the given initial state.
        found: usize,
    },
    /// A bad parameter (period not a multiple of the tick, ...).
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// The name among `candidates` closest to a misspelt `name`
/// ([`bondsim_engine::suggest::did_you_mean`], shared by every loader).
pub use bondsim_engine::suggest::did_you_mean;

/// Formats a list of names for an error message (`none` when empty).
pub fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// The plant's derivatives are not finite at the initial state: the run
/// cannot take its first step. Found by [`non_finite_start`] when the
/// integrator fails in the first tick.
///
/// Before, this was "state became non-finite at t = 0 s", which named
/// neither the state nor its value: with `L.p = 1e308` in a series RLC, the
/// current `i = L.p / L` (L = 0.5 H) is 2e308, beyond the largest `f64`
/// (1.8e308), so `d(C.q)/dt` is infinite before anything is integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFiniteStart {
    /// The first state whose derivative is not finite.
    pub derivative: String,
    /// That derivative's value (`inf`, `-inf` or NaN), in its unit per s.
    pub derivative_value: f64,
    /// The initial value that causes it: with this state at 0 (the others
    /// as given) every derivative is finite. `None` when no single state
    /// does.
    pub culprit: Option<(String, f64)>,
    /// The unit of the culprit (empty: not known).
    pub unit: String,
    /// The non-zero initial values, `(state, value)`, at most 5, when no
    /// single one is the cause.
    pub nonzero: Vec<(String, f64)>,
}

/// Above this magnitude \[in the state's unit\] an initial value that
/// makes the derivatives overflow is called too large; below it the model
/// is singular there (a division by zero, a law's pole).
const HUGE: f64 = 1e100;

impl std::fmt::Display for NonFiniteStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let num = |v: f64| short_number(v.to_string());
        let d = format!(
            "d({})/dt = {} at t = 0 s",
            self.derivative,
            num(self.derivative_value)
        );
        let unit = if self.unit.is_empty() || self.unit == "1" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        match &self.culprit {
            Some((name, v)) if v.abs() >= HUGE => write!(
                f,
                "the initial state `{name}` = {}{unit} is too large for the model to evaluate: \
                 a quantity computed from it (a flow p / m, an effort q / C or k q, a power) exceeds \
                 the largest floating-point number (1.8e308), so the derivatives are not finite \
                 before the first step ({d}; with `{name}` = 0 they are); start from a smaller \
                 initial value of `{name}`",
                num(*v)
            ),
            Some((name, v)) => write!(
                f,
                "the model cannot be evaluated at the initial state `{name}` = {}{unit}: its \
                 derivatives are not finite there ({d}; with `{name}` = 0 they are), a division \
                 by zero or a pole of one of its laws; start from another initial value of `{name}`",
                num(*v)
            ),
            None if self.nonzero.iter().any(|(_, v)| v.abs() >= HUGE) => write!(
                f,
                "the initial state ({}) is too large for the model to evaluate: its derivatives \
                 are not finite before the first step ({d}; setting any one of these values to 0 \
                 is not enough), a quantity computed from them exceeds the largest floating-point \
                 number (1.8e308); start from smaller initial values",
                self.nonzero
                    .iter()
                    .map(|(n, v)| format!("`{n}` = {}", num(*v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => {
                let given = if self.nonzero.is_empty() {
                    "every state is 0".to_string()
                } else {
                    self.nonzero
                        .iter()
                        .map(|(n, v)| format!("`{n}` = {}", num(*v)))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                write!(
                    f,
                    "the model cannot be evaluated at the initial state ({given}): its derivatives \
                     are not finite before the first step ({d}), and no single initial value is \
                     the cause; check the initial values and the model's parameters"
                )
            }
        }
    }
}

impl std::error::Error for NonFiniteStart {}

/// Why `plant`'s derivatives at `(t, x0, u)` are not finite, or `None` if
/// they are. Evaluates them once, then once more per non-zero state with
/// that state set to 0 (largest magnitude first) to find the initial value
/// that causes it. Allocates: for error paths only.
pub fn non_finite_start<P: crate::plant::Plant + ?Sized>(
    plant: &mut P,
    t: f64,
    x0: &[f64],
    u: &[f64],
) -> Option<NonFiniteStart> {
    let names = plant.state_names().to_vec();
    let mut dx = vec![0.0; x0.len()];
    plant.derivatives(t, x0, u, &mut dx);
    let first = dx.iter().position(|v| !v.is_finite())?;
    let mut order: Vec<usize> = (0..x0.len()).filter(|&j| x0[j] != 0.0).collect();
    order.sort_by(|&a, &b| x0[b].abs().total_cmp(&x0[a].abs()));
    let mut x = x0.to_vec();
    let mut culprit = None;
    for &j in &order {
        x[j] = 0.0;
        plant.derivatives(t, &x, u, &mut dx);
        x[j] = x0[j];
        if dx.iter().all(|v| v.is_finite()) {
            culprit = Some(j);
            break;
        }
    }
    let name = |j: usize| names.get(j).cloned().unwrap_or_else(|| format!("x[{j}]"));
    // The first evaluation's value (dx was overwritten since).
    plant.derivatives(t, x0, u, &mut dx);
    Some(NonFiniteStart {
        derivative: name(first),
        derivative_value: dx[first],
        culprit: culprit.map(|j| (name(j), x0[j])),
        unit: culprit
            .and_then(|j| plant.state_units().get(j).cloned())
            .unwrap_or_default(),
        nonzero: if culprit.is_some() {
            Vec::new()
        } else {
            order.iter().take(5).map(|&j| (name(j), x0[j])).collect()
        },
    })
}
