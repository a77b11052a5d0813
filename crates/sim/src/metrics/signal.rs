//! Functions on sampled signals `y(t)` (time ascending), shared by metrics
//! and test procedures. Each returns `None` when its answer is undefined
//! (empty input, time outside the record, no crossing), never NaN.

/// Linear interpolation of `y` at time `at` \[s\]; `None` outside
/// `[t_first, t_last]` or when the lengths differ or are zero.
///
/// ```
/// use bondsim_sim::metrics::signal::value_at;
/// assert_eq!(value_at(&[0.0, 1.0], &[0.0, 2.0], 0.25), Some(0.5));
/// assert_eq!(value_at(&[0.0, 1.0], &[0.0, 2.0], 1.5), None);
/// ```
pub fn value_at(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if t.len() != y.len() || t.is_empty() || !at.is_finite() {
        return None;
    }
    let n = t.len();
    if at < t[0] || at > t[n - 1] {
        return None;
    }
    let k = t.partition_point(|&ti| ti <= at);
    if k == 0 {
        return Some(y[0]);
    }
    if k >= n {
        return Some(y[n - 1]);
    }
    let (t0, t1) = (t[k - 1], t[k]);
    if t1 <= t0 {
        return Some(y[k - 1]);
    }
    let w = (at - t0) / (t1 - t0);
    Some(y[k - 1] + w * (y[k] - y[k - 1]))
}

/// Index and value of the largest `|y|`; `None` when empty or non-finite.
pub fn peak_abs(y: &[f64]) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &v) in y.iter().enumerate() {
        if !v.is_finite() {
            return None;
        }
        if best.is_none_or(|(_, b)| v.abs() > b.abs()) {
            best = Some((i, v));
        }
    }
    best
}

/// Mean of the samples with `t >= from`; `None` when there are none.
pub fn mean_from(t: &[f64], y: &[f64], from: f64) -> Option<f64> {
    let (sum, n) = t
        .iter()
        .zip(y)
        .filter(|(ti, _)| **ti >= from)
        .fold((0.0, 0usize), |(s, n), (_, v)| (s + v, n + 1));
    (n > 0 && sum.is_finite()).then(|| sum / n as f64)
}

/// The first time at or after `from` at which `y` reaches `level`
/// (crossing from below if `level > y(from)`, from above otherwise),
/// interpolated linearly between samples.
///
/// ```
/// use bondsim_sim::metrics::signal::first_crossing;
/// let t = [0.0, 1.0, 2.0];
/// assert_eq!(first_crossing(&t, &[0.0, 1.0, 2.0], 1.5, 0.0), Some(1.5));
/// assert_eq!(first_crossing(&t, &[0.0, 1.0, 2.0], 3.0, 0.0), None);
/// ```
pub fn first_crossing(t: &[f64], y: &[f64], level: f64, from: f64) -> Option<f64> {
    if t.len() != y.len() || !level.is_finite() {
        return None;
    }
    let start = t.partition_point(|&ti| ti < from);
    let y0 = *y.get(start)?;
    let rising = level >= y0;
    for k in start..y.len() {
        let hit = if rising { y[k] >= level } else { y[k] <= level };
        if hit {
            if k == start {
                return Some(t[k]);
            }
            let (ya, yb) = (y[k - 1], y[k]);
            let w = if yb != ya {
                (level - ya) / (yb - ya)
            } else {
                1.0
            };
            return Some(t[k - 1] + w * (t[k] - t[k - 1]));
        }
    }
    None
}

/// Least-squares straight line `y = a + b x`: `(a, b)`; `None` with fewer
/// than two distinct `x`.
///
/// ```
/// use bondsim_sim::metrics::signal::linear_fit;
/// let (a, b) = linear_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]).unwrap();
/// assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
/// ```
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if sxx <= 0.0 || !sxx.is_finite() || !sxy.is_finite() {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// Step-response characteristics of `y` after a step input at `t_step`,
/// relative to the steady-state value `y_ss` (mean over the last
/// `settle_window` seconds of the record):
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResponse {
    /// Steady-state value, in `y`'s unit.
    pub steady_state: f64,
    /// Time from `t_ref` to the first reach of 90 % of `steady_state` \[s\].
    pub response_time_90: f64,
    /// Time from `t_ref` to the largest excursion \[s\].
    pub peak_time: f64,
    /// Largest excursion, in `y`'s unit.
    pub peak: f64,
    /// `(peak - steady_state) / steady_state` \[-\], >= 0.
    pub overshoot: f64,
}

/// [`StepResponse`] of `y`, times measured from `t_ref` (ISO 7401: the
/// instant the steering input reaches 50 % of its final value). `None`
/// when the steady state is zero or the response never reaches 90 % of it.
pub fn step_response(t: &[f64], y: &[f64], t_ref: f64, settle_window: f64) -> Option<StepResponse> {
    let end = *t.last()?;
    let ss = mean_from(t, y, end - settle_window)?;
    if ss == 0.0 || !ss.is_finite() {
        return None;
    }
    let t90 = first_crossing(t, y, 0.9 * ss, t_ref)?;
    let start = t.partition_point(|&ti| ti < t_ref);
    let (ip, peak) = y[start..]
        .iter()
        .enumerate()
        .map(|(i, v)| (i + start, *v * ss.signum()))
        .fold(
            (start, f64::NEG_INFINITY),
            |b, c| if c.1 > b.1 { c } else { b },
        );
    let peak = peak * ss.signum();
    Some(StepResponse {
        steady_state: ss,
        response_time_90: t90 - t_ref,
        peak_time: t[ip] - t_ref,
        peak,
        overshoot: ((peak - ss) / ss).max(0.0),
    })
}
