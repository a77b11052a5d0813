//! The integrators' error types, with hand-written `Display` (this crate
//! has no dependencies).

use std::fmt;

/// A setting outside its valid range.
///
/// `key` names the setting as in [`crate::IntegratorSettings`] (`step`,
/// `rtol`, `atol`, `max_step`, `max_steps`); callers that read settings from
/// a file prefix it with the table path.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingError {
    /// Name of the setting.
    pub key: &'static str,
    /// What a valid value looks like, in words.
    pub expected: &'static str,
    /// The rejected value, formatted.
    pub found: String,
}

impl SettingError {
    /// Builds an error for setting `key`.
    pub fn new(key: &'static str, expected: &'static str, found: impl ToString) -> Self {
        Self {
            key,
            expected,
            found: found.to_string(),
        }
    }
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}`: expected {}, found {}",
            self.key, self.expected, self.found
        )
    }
}

impl std::error::Error for SettingError {}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(key: &'static str, value: f64) -> Result<f64, SettingError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SettingError::new(key, "a finite number > 0", value))
    }
}

/// Checks that `value` is strictly positive; `+inf` is allowed (no limit).
pub(crate) fn positive_or_inf(key: &'static str, value: f64) -> Result<f64, SettingError> {
    if value > 0.0 && !value.is_nan() {
        Ok(value)
    } else {
        Err(SettingError::new(
            key,
            "a number > 0 (inf for no limit)",
            value,
        ))
    }
}

/// Why an integration failed.
#[derive(Debug, Clone, PartialEq)]
pub enum IntegratorError {
    /// The state slice does not match the integrator's or the system's size.
    DimensionMismatch {
        /// Size the integrator was built for.
        expected: usize,
        /// Size that was passed.
        found: usize,
    },
    /// `t1 < t0` or a bound is not finite.
    InvalidInterval {
        /// Start time \[s\].
        t0: f64,
        /// End time \[s\].
        t1: f64,
    },
    /// More than `max_steps` steps in one call.
    MaxStepsExceeded {
        /// The limit.
        max_steps: usize,
        /// Start of the interval \[s\].
        t0: f64,
        /// End of the interval \[s\].
        t1: f64,
        /// Where integration stopped \[s\].
        t: f64,
    },
    /// The step size fell below the resolution of `t`.
    StepSizeTooSmall {
        /// Where it happened \[s\].
        t: f64,
        /// The step size \[s\].
        h: f64,
    },
    /// The state became NaN or infinite.
    NonFinite {
        /// Time of the step that produced it \[s\].
        t: f64,
    },
    /// The implicit method's iteration matrix could not be factorised.
    Singular {
        /// Where it happened \[s\].
        t: f64,
    },
    /// Dense output asked for outside the last step.
    OutsideStep {
        /// The time asked for \[s\].
        t: f64,
        /// Start of the last step \[s\].
        start: f64,
        /// End of the last step \[s\].
        end: f64,
    },
    /// A bad setting.
    Setting(SettingError),
}

impl fmt::Display for IntegratorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::DimensionMismatch { expected, found } => write!(
                f,
                "state has {found} values, the integrator was built for {expected}"
            ),
            Self::InvalidInterval { t0, t1 } => write!(f, "invalid interval [{t0}, {t1}]"),
            Self::MaxStepsExceeded {
                max_steps,
                t0,
                t1,
                t,
            } => write!(
                f,
                "more than {max_steps} steps needed between t = {t0} s and t = {t1} s (stopped at t = {t} s)"
            ),
            Self::StepSizeTooSmall { t, h } => write!(
                f,
                "step size {h} s too small at t = {t} s: the error tolerances (rtol, atol) cannot be met at this precision, or the problem is stiff or singular"
            ),
            Self::NonFinite { t } => write!(f, "state became non-finite at t = {t} s"),
            Self::Singular { t } => write!(f, "singular iteration matrix at t = {t} s"),
            Self::OutsideStep { t, start, end } => write!(
                f,
                "t = {t} s is outside the last step [{start}, {end}] s (dense output interpolates within it only)"
            ),
            Self::Setting(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for IntegratorError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            // Transparent: the message is the setting error's own.
            Self::Setting(e) => e.source(),
            _ => None,
        }
    }
}

impl From<SettingError> for IntegratorError {
    fn from(e: SettingError) -> Self {
        Self::Setting(e)
    }
}
