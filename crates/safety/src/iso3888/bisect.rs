//! The highest speed that passes: bisection on a pass/fail test.

use serde::Serialize;

/// One evaluation of the test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Probe<T> {
    /// The speed tried \[km/h\].
    pub speed_km_h: f64,
    /// Whether it passed.
    pub pass: bool,
    /// What the run gave.
    pub outcome: T,
}

/// The result of [`highest_passing`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Search<T> {
    /// Every probe, in the order tried.
    pub probes: Vec<Probe<T>>,
    /// The highest speed that passed \[km/h\]; `None` when even the lower
    /// bound failed.
    pub highest_pass_km_h: Option<f64>,
    /// The lowest speed that failed \[km/h\]; `None` when even the upper
    /// bound passed.
    pub lowest_fail_km_h: Option<f64>,
}

/// Bisects `test` on `[lo, hi]` \[km/h\] until the bracket is at most `tol`
/// wide: tries `lo` (if it fails, no speed passes), then `hi` (if it
/// passes, every speed in the range does), then halves the bracket
/// between the highest pass and the lowest fail. Assumes that a pass at
/// some speed means a pass at every lower one (a car that passes faster
/// than it fails is not found out; every probe is kept so the report
/// shows them). `lo < hi`, `tol > 0` (checked by the caller).
///
/// ```
/// use bondsim_safety::iso3888::bisect::highest_passing;
/// let s = highest_passing(30.0, 120.0, 0.5, |v| (v <= 71.3, ()));
/// let h = s.highest_pass_km_h.unwrap();
/// assert!(h <= 71.3 && 71.3 - h <= 0.5);
/// ```
pub fn highest_passing<T>(
    lo: f64,
    hi: f64,
    tol: f64,
    mut test: impl FnMut(f64) -> (bool, T),
) -> Search<T> {
    let mut probes = Vec::new();
    let mut run = |v: f64, probes: &mut Vec<Probe<T>>| {
        let (pass, outcome) = test(v);
        probes.push(Probe {
            speed_km_h: v,
            pass,
            outcome,
        });
        pass
    };
    if !run(lo, &mut probes) {
        return Search {
            probes,
            highest_pass_km_h: None,
            lowest_fail_km_h: Some(lo),
        };
    }
    if run(hi, &mut probes) {
        return Search {
            probes,
            highest_pass_km_h: Some(hi),
            lowest_fail_km_h: None,
        };
    }
    let (mut pass, mut fail) = (lo, hi);
    while fail - pass > tol {
        let mid = 0.5 * (pass + fail);
        if run(mid, &mut probes) {
            pass = mid;
        } else {
            fail = mid;
        }
    }
    Search {
        probes,
        highest_pass_km_h: Some(pass),
        lowest_fail_km_h: Some(fail),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_known_threshold_within_the_tolerance() {
        for threshold in [30.0, 31.7, 55.5, 99.99, 119.9] {
            let s = highest_passing(30.0, 120.0, 0.25, |v| (v <= threshold, v));
            let h = s.highest_pass_km_h.unwrap();
            let f = s.lowest_fail_km_h.unwrap();
            assert!(h <= threshold && f > threshold, "{threshold}: {h} {f}");
            assert!(f - h <= 0.25);
            // Every probe is recorded and agrees with the test.
            assert!(
                s.probes
                    .iter()
                    .all(|p| p.pass == (p.speed_km_h <= threshold))
            );
            // 2 bounds + ceil(log2(90 / 0.25)) = 9 halvings.
            assert_eq!(s.probes.len(), 2 + 9, "{threshold}");
        }
    }

    #[test]
    fn bounds_that_pass_or_fail() {
        let s = highest_passing(30.0, 120.0, 1.0, |_| (false, ()));
        assert_eq!(
            (s.highest_pass_km_h, s.lowest_fail_km_h),
            (None, Some(30.0))
        );
        assert_eq!(s.probes.len(), 1);
        let s = highest_passing(30.0, 120.0, 1.0, |_| (true, ()));
        assert_eq!(
            (s.highest_pass_km_h, s.lowest_fail_km_h),
            (Some(120.0), None)
        );
        assert_eq!(s.probes.len(), 2);
    }
}
