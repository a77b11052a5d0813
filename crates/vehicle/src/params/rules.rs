//! Validation rules: which values each key accepts, and how to say so.

use super::error::{ParamsError, ParamsErrorKind};

/// The admissible range of one numeric key. Every rule also requires the
/// value to be finite (TOML allows `nan` and `inf`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rule {
    /// Strictly positive: masses, inertias, stiffnesses, lengths, ratios.
    Positive,
    /// Zero or positive: dampings, trails, friction, where zero means "none".
    NonNegative,
    /// At most the bound (inclusive), any sign below it.
    AtMost(f64),
    /// Within `[lo, hi]`, with either end open when the flag says so.
    Interval {
        lo: f64,
        lo_open: bool,
        hi: f64,
        hi_open: bool,
    },
}

impl Rule {
    /// Whether `value` satisfies the rule.
    pub(crate) fn accepts(self, value: f64) -> bool {
        if !value.is_finite() {
            return false;
        }
        match self {
            Rule::Positive => value > 0.0,
            Rule::NonNegative => value >= 0.0,
            Rule::AtMost(hi) => value <= hi,
            Rule::Interval {
                lo,
                lo_open,
                hi,
                hi_open,
            } => {
                let above = if lo_open { value > lo } else { value >= lo };
                let below = if hi_open { value < hi } else { value <= hi };
                above && below
            }
        }
    }

    /// The sentence that tells the user what the key accepts.
    pub(crate) fn describe(self, unit: &str) -> String {
        let range = match self {
            Rule::Positive => "> 0".to_string(),
            Rule::NonNegative => ">= 0".to_string(),
            Rule::AtMost(hi) => format!("<= {hi}"),
            Rule::Interval {
                lo,
                lo_open,
                hi,
                hi_open,
            } => format!(
                "in {}{lo}, {hi}{}",
                if lo_open { '(' } else { '[' },
                if hi_open { ')' } else { ']' }
            ),
        };
        if unit == "1" {
            format!("must be a finite number {range} (dimensionless)")
        } else {
            format!("must be a finite number {range}, in {unit}")
        }
    }
}

/// One numeric key of the parameter set with its current value and rule.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Field {
    /// Dotted key path, e.g. `brake.pad_radius`.
    pub(crate) key: &'static str,
    /// Current value.
    pub(crate) value: f64,
    /// Admissible range.
    pub(crate) rule: Rule,
    /// SI unit, as written in the error message.
    pub(crate) unit: &'static str,
}

impl Field {
    /// Shorthand constructor.
    pub(crate) const fn new(key: &'static str, value: f64, rule: Rule, unit: &'static str) -> Self {
        Field {
            key,
            value,
            rule,
            unit,
        }
    }

    /// The sentence that tells the user what this key accepts.
    pub(crate) fn expected(&self) -> String {
        self.rule.describe(self.unit)
    }

    /// `Ok` if the value satisfies the rule, otherwise an in-memory error
    /// naming the key (the loader adds file name and line).
    pub(crate) fn check(&self) -> Result<(), ParamsError> {
        if !self.rule.accepts(self.value) {
            return Err(out_of_range(self.key, self.value, self.expected()));
        }
        if let (Some((lo, hi)), Some((plo, phi))) = (
            super::ranges::possible(self.key),
            super::ranges::plausible(self.key),
        ) && !(lo..=hi).contains(&self.value)
            // Where zero means "none" (no damping, no trail) it stays
            // possible.
            && !(self.rule == Rule::NonNegative && self.value == 0.0)
        {
            let unit = super::ranges::unit_suffix(self.unit);
            return Err(out_of_range(
                self.key,
                self.value,
                format!(
                    "cannot be a road vehicle's: must lie within [{lo}, {hi}]{unit} (plausible range [{plo}, {phi}]{unit})"
                ),
            ));
        }
        Ok(())
    }

    /// The warning for a value outside the plausible range, if it is.
    pub(crate) fn warning(&self) -> Option<super::ranges::RangeWarning> {
        let (lo, hi) = super::ranges::plausible(self.key)?;
        (!(lo..=hi).contains(&self.value)).then(|| super::ranges::RangeWarning {
            key: self.key.to_string(),
            value: self.value,
            lo,
            hi,
            unit: self.unit,
        })
    }
}

/// An in-memory out-of-range error for `key`.
pub(crate) fn out_of_range(key: &str, value: f64, expected: String) -> ParamsError {
    ParamsError {
        origin: ParamsError::IN_MEMORY.to_string(),
        key: Some(key.to_string()),
        line: None,
        kind: ParamsErrorKind::OutOfRange { value, expected },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_reject_non_finite_values() {
        for rule in [
            Rule::Positive,
            Rule::NonNegative,
            Rule::AtMost(1.0),
            Rule::Interval {
                lo: 0.0,
                lo_open: true,
                hi: 2.0,
                hi_open: false,
            },
        ] {
            assert!(!rule.accepts(f64::NAN));
            assert!(!rule.accepts(f64::INFINITY));
            assert!(!rule.accepts(f64::NEG_INFINITY));
        }
    }

    #[test]
    fn interval_ends_are_respected() {
        let rule = Rule::Interval {
            lo: 0.0,
            lo_open: true,
            hi: 2.0,
            hi_open: false,
        };
        assert!(!rule.accepts(0.0));
        assert!(rule.accepts(1e-9));
        assert!(rule.accepts(2.0));
        assert!(!rule.accepts(2.0 + 1e-9));
        assert_eq!(
            rule.describe("1"),
            "must be a finite number in (0, 2] (dimensionless)"
        );
        assert_eq!(
            Rule::Positive.describe("m"),
            "must be a finite number > 0, in m"
        );
        assert!(Rule::NonNegative.accepts(0.0));
        assert!(!Rule::Positive.accepts(0.0));
        assert!(Rule::AtMost(1.0).accepts(-5.0));
        assert!(!Rule::AtMost(1.0).accepts(1.5));
    }
}
