//! Probability distributions of Monte Carlo axes, sampled through their
//! quantile function.
//!
//! Every draw is `quantile(p)` of a probability `p` in (0, 1): a plain
//! uniform draw for random sampling, a stratified one for Latin-hypercube
//! sampling. One code path serves both designs, and a value depends only
//! on `p`, so it is the same on every machine.

use statrs::function::erf::{erfc, erfc_inv};

/// A continuous distribution of an axis value.
///
/// ```
/// use bondsim_sweep::distribution::Distribution;
/// let d = Distribution::Uniform { low: 0.4, high: 1.0 };
/// assert_eq!(d.quantile(0.5), 0.7);
/// let n = Distribution::Normal { mean: 10.0, std: 2.0 };
/// assert!((n.quantile(0.975) - (10.0 + 2.0 * 1.959964)).abs() < 1e-5);
/// let t = Distribution::TruncatedNormal { mean: 0.0, std: 1.0, low: 0.0, high: 1.0 };
/// assert!((0.0..=1.0).contains(&t.quantile(0.999_999)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high]`, `low < high`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal with mean `mean` and standard deviation `std > 0`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, > 0.
        std: f64,
    },
    /// Log-normal: `ln X` is normal with mean `mu` and standard deviation
    /// `sigma > 0`; the median of `X` is `exp(mu)`.
    LogNormal {
        /// Mean of `ln X`.
        mu: f64,
        /// Standard deviation of `ln X`, > 0.
        sigma: f64,
    },
    /// Normal with `mean` and `std`, restricted to `[low, high]` (the
    /// density renormalised, not clipped), `low < high`.
    TruncatedNormal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal, > 0.
        std: f64,
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
}

/// Standard normal CDF (statrs' `erfc` agrees with tables to about
/// 1e-11 relative; the tests check 1e-10).
fn phi(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Standard normal quantile, accurate in both tails.
fn phi_inv(p: f64) -> f64 {
    -std::f64::consts::SQRT_2 * erfc_inv(2.0 * p)
}

impl Distribution {
    /// Checks the parameters; the error names the parameter and what it
    /// must be.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let finite = |name: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err((name, format!("expected a finite number, found {v}")))
            }
        };
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name, format!("expected a finite number > 0, found {v}")))
            }
        };
        let ordered = |low: f64, high: f64| {
            if high > low {
                Ok(())
            } else {
                Err((
                    "high",
                    format!("expected a value above low = {low:?}, found {high:?}"),
                ))
            }
        };
        match *self {
            Self::Uniform { low, high } => {
                finite("low", low)?;
                finite("high", high)?;
                ordered(low, high)
            }
            Self::Normal { mean, std } => {
                finite("mean", mean)?;
                positive("std", std)
            }
            Self::LogNormal { mu, sigma } => {
                finite("mu", mu)?;
                positive("sigma", sigma)
            }
            Self::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                finite("mean", mean)?;
                positive("std", std)?;
                finite("low", low)?;
                finite("high", high)?;
                ordered(low, high)?;
                let (a, b) = ((low - mean) / std, (high - mean) / std);
                // The mass of [low, high], computed on the side where it is
                // not a difference of two numbers close to 1.
                let mass = if a > 0.0 {
                    phi(-a) - phi(-b)
                } else {
                    phi(b) - phi(a)
                };
                if mass > 1e-12 {
                    Ok(())
                } else {
                    Err((
                        "low",
                        format!(
                            "an interval [{low:?}, {high:?}] with some probability under the normal (mean {mean:?}, std {std:?}); it holds {mass:e}"
                        ),
                    ))
                }
            }
        }
    }

    /// The value below which a fraction `p` of the distribution lies;
    /// `p` in (0, 1).
    pub fn quantile(&self, p: f64) -> f64 {
        match *self {
            Self::Uniform { low, high } => low + p * (high - low),
            Self::Normal { mean, std } => mean + std * phi_inv(p),
            Self::LogNormal { mu, sigma } => (mu + sigma * phi_inv(p)).exp(),
            Self::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                let (a, b) = ((low - mean) / std, (high - mean) / std);
                // Work in the lower tail of whichever side holds the interval,
                // where the CDF is small and has full relative precision.
                let z = if a > 0.0 {
                    let (fa, fb) = (phi(-a), phi(-b));
                    -phi_inv(fa - p * (fa - fb))
                } else {
                    let (fa, fb) = (phi(a), phi(b));
                    phi_inv(fa + p * (fb - fa))
                };
                (mean + std * z).clamp(low, high)
            }
        }
    }

    /// The support's bounds, where finite: the values a draw can reach.
    pub fn bounds(&self) -> (Option<f64>, Option<f64>) {
        match *self {
            Self::Uniform { low, high } | Self::TruncatedNormal { low, high, .. } => {
                (Some(low), Some(high))
            }
            Self::Normal { .. } => (None, None),
            Self::LogNormal { .. } => (Some(0.0), None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantiles_match_tables() {
        // Standard normal table values.
        for (p, z) in [
            (0.5, 0.0),
            (0.841_344_746_068_543, 1.0),
            (0.975, 1.959_963_984_540_054),
            (0.001, -3.090_232_306_167_813),
        ] {
            let d = Distribution::Normal {
                mean: 0.0,
                std: 1.0,
            };
            assert!((d.quantile(p) - z).abs() < 1e-9, "p {p}: {}", d.quantile(p));
            assert!((phi(z) - p).abs() < 1e-10, "p {p}: {}", phi(z));
        }
    }

    #[test]
    fn lognormal_median_is_exp_mu() {
        let d = Distribution::LogNormal {
            mu: 1.0,
            sigma: 0.3,
        };
        assert!((d.quantile(0.5) - 1f64.exp()).abs() < 1e-12);
    }

    #[test]
    fn truncated_normal_stays_inside_and_matches_the_conditional_cdf() {
        // Far in the upper tail: [3, 4] of a standard normal.
        let d = Distribution::TruncatedNormal {
            mean: 0.0,
            std: 1.0,
            low: 3.0,
            high: 4.0,
        };
        d.validate().unwrap();
        let mut last = 3.0;
        for i in 1..100 {
            let p = f64::from(i) / 100.0;
            let x = d.quantile(p);
            assert!((3.0..=4.0).contains(&x) && x >= last, "{p} -> {x}");
            last = x;
            // Conditional CDF at x equals p.
            let c = (phi(-3.0) - phi(-x)) / (phi(-3.0) - phi(-4.0));
            assert!((c - p).abs() < 1e-9, "{p}: {c}");
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let bad = [
            (
                Distribution::Uniform {
                    low: 1.0,
                    high: 1.0,
                },
                "high",
            ),
            (
                Distribution::Normal {
                    mean: 0.0,
                    std: 0.0,
                },
                "std",
            ),
            (
                Distribution::Normal {
                    mean: f64::NAN,
                    std: 1.0,
                },
                "mean",
            ),
            (
                Distribution::LogNormal {
                    mu: 0.0,
                    sigma: -1.0,
                },
                "sigma",
            ),
            (
                Distribution::TruncatedNormal {
                    mean: 0.0,
                    std: 1.0,
                    low: 50.0,
                    high: 60.0,
                },
                "low",
            ),
        ];
        for (d, key) in bad {
            assert_eq!(d.validate().unwrap_err().0, key, "{d:?}");
        }
    }
}
