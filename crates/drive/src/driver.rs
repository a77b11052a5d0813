//! Driver hand-wheel manoeuvres.
//!
//! The vehicle's driver input is the hand-wheel *angular velocity*
//! `handwheel_rate` \[rad/s, left positive\]; the runner feeds it from
//! [`SteerProfile::rate`], which is the exact derivative of
//! [`SteerProfile::angle`]. Wherever the rate jumps or changes formula the
//! profile lists a breakpoint, and the runner stops integration there, so
//! no integration step straddles a discontinuity.

use bondsim_sim::error::{ParamError, finite, non_negative, positive};

/// A hand-wheel angle profile `theta(t)` \[rad, left positive\].
///
/// ```
/// use bondsim_drive::driver::SteerProfile;
/// // The paper's manoeuvre: 45 deg to the left over 1 s from t = 0.5 s.
/// let p = SteerProfile::ramp(45f64.to_radians(), 0.5, 1.0).unwrap();
/// assert_eq!(p.angle(0.2), 0.0);
/// assert!((p.angle(1.0) - 22.5f64.to_radians()).abs() < 1e-12);
/// assert!((p.rate(1.0) - 45f64.to_radians()).abs() < 1e-12);
/// assert_eq!(p.rate(2.0), 0.0);
/// assert_eq!(p.breakpoints(), &[0.5, 1.5]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SteerProfile {
    kind: Kind,
    breakpoints: [f64; 4],
    n_breakpoints: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    None,
    Ramp {
        amplitude: f64,
        start: f64,
        duration: f64,
    },
    Step {
        amplitude: f64,
        start: f64,
        transition: f64,
    },
    Sine {
        amplitude: f64,
        frequency: f64,
        start: f64,
    },
    SineWithDwell {
        amplitude: f64,
        frequency: f64,
        dwell: f64,
        start: f64,
    },
    Chirp {
        amplitude: f64,
        f0: f64,
        f1: f64,
        duration: f64,
        start: f64,
    },
    /// Piecewise linear through (times, angles); angle 0 before the first
    /// time (which has angle 0), the last angle held after the last time.
    Table {
        times: std::sync::Arc<[f64]>,
        angles: std::sync::Arc<[f64]>,
    },
}

/// Why a steering table could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Fewer than two rows.
    #[error("a steering table needs at least 2 rows (time, angle), found {0}")]
    TooFewRows(usize),
    /// A row is not finite, times do not increase, or the first angle is not 0.
    #[error("steering table row {row}: {message}")]
    Row {
        /// 1-based row.
        row: usize,
        /// What is wrong.
        message: String,
    },
}

/// The rows of a two-column CSV text (a steering table `time_s,angle_deg`,
/// a path `x_m,y_m`): a header line first, then `a,b` rows of numbers;
/// blank lines and `#` comments are skipped. The numbers are as written
/// (not checked for finiteness: the table's own constructor does that).
/// A malformed row is `Err((its 1-based line, the line cut to a readable
/// length))`.
///
/// ```
/// use bondsim_drive::driver::csv_pairs;
/// assert_eq!(csv_pairs("t,a\n0,0\n# c\n1, 30\n").unwrap(), [(0.0, 0.0), (1.0, 30.0)]);
/// assert_eq!(csv_pairs("t,a\n0,0\n1;30\n").unwrap_err(), (3, "1;30".to_string()));
/// // No header: refused, not the first row dropped.
/// assert_eq!(csv_pairs("0,0\n1,30\n").unwrap_err().0, 1);
/// ```
pub fn csv_pairs(text: &str) -> Result<Vec<(f64, f64)>, (usize, String)> {
    let mut rows = Vec::new();
    // A first line of two numbers is data, not the header: before, it was
    // skipped as the header and the table silently lost its first row.
    if let Some(first) = text.lines().next() {
        let f: Vec<&str> = first.split(',').map(str::trim).collect();
        if f.len() == 2 && f.iter().all(|v| v.parse::<f64>().is_ok()) {
            return Err((
                1,
                format!(
                    "{} (two numbers: the first line must be the header, e.g. `time_s,angle_deg` or `x_m,y_m`)",
                    bondsim_engine::source::short(first.trim())
                ),
            ));
        }
    }
    for (k, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |s: &str| s.parse::<f64>().ok();
        match (
            f.len(),
            f.first().and_then(|s| num(s)),
            f.get(1).and_then(|s| num(s)),
        ) {
            (2, Some(a), Some(b)) => rows.push((a, b)),
            _ => {
                return Err((k + 1, bondsim_engine::source::short(line).into_owned()));
            }
        }
    }
    Ok(rows)
}

/// Default transition time of [`SteerProfile::step`] \[s\].
pub const DEFAULT_STEP_TRANSITION: f64 = 0.05;

impl SteerProfile {
    /// No steering: angle and rate zero.
    pub fn none() -> Self {
        Self {
            kind: Kind::None,
            breakpoints: [0.0; 4],
            n_breakpoints: 0,
        }
    }

    /// Ramp and hold: the angle rises linearly from 0 at `start` \[s\] to
    /// `amplitude` \[rad\] at `start + duration` \[s\] and is held. The rate is
    /// `amplitude / duration` during the ramp, zero elsewhere; breakpoints
    /// at both ends. `start >= 0`, `duration > 0`, `amplitude` finite.
    pub fn ramp(amplitude: f64, start: f64, duration: f64) -> Result<Self, ParamError> {
        finite("amplitude", amplitude)?;
        non_negative("start", start)?;
        positive("duration", duration)?;
        Ok(Self {
            kind: Kind::Ramp {
                amplitude,
                start,
                duration,
            },
            breakpoints: [start, start + duration, 0.0, 0.0],
            n_breakpoints: 2,
        })
    }

    /// A step of `amplitude` \[rad\] at `start` \[s\], smoothed over
    /// `transition` \[s\] (> 0, typically [`DEFAULT_STEP_TRANSITION`]) by a
    /// raised cosine: `theta = A (1 - cos(pi tau)) / 2`, `tau = (t - start)
    /// / transition`, so the rate `A pi / (2 T) sin(pi tau)` is continuous,
    /// zero at both ends and peaks at `A pi / (2 T)`. A shorter transition
    /// is closer to an ideal step but needs a finer integration step.
    pub fn step(amplitude: f64, start: f64, transition: f64) -> Result<Self, ParamError> {
        finite("amplitude", amplitude)?;
        non_negative("start", start)?;
        positive("transition", transition)?;
        Ok(Self {
            kind: Kind::Step {
                amplitude,
                start,
                transition,
            },
            breakpoints: [start, start + transition, 0.0, 0.0],
            n_breakpoints: 2,
        })
    }

    /// A sine `A sin(2 pi f (t - start))` from `start` \[s\] on, zero before;
    /// `frequency` \[Hz\] > 0. The rate jumps from 0 to `2 pi f A` at
    /// `start`, the only breakpoint.
    pub fn sine(amplitude: f64, frequency: f64, start: f64) -> Result<Self, ParamError> {
        finite("amplitude", amplitude)?;
        positive("frequency", frequency)?;
        non_negative("start", start)?;
        Ok(Self {
            kind: Kind::Sine {
                amplitude,
                frequency,
                start,
            },
            breakpoints: [start, 0.0, 0.0, 0.0],
            n_breakpoints: 1,
        })
    }

    /// Slowly increasing steer (FMVSS 126 S7.6): the angle grows at the
    /// constant `rate` \[rad/s\] (sign = direction) from `start` \[s\] until
    /// it reaches `max_angle` \[rad\] (> 0, in magnitude), then is held. A
    /// [`SteerProfile::ramp`] of amplitude `max_angle * sign(rate)` over
    /// `max_angle / |rate|` seconds.
    pub fn constant_rate(rate: f64, start: f64, max_angle: f64) -> Result<Self, ParamError> {
        finite("rate", rate)?;
        if rate == 0.0 {
            return Err(ParamError::new("rate", "a non-zero rate, in rad/s", rate));
        }
        positive("max_angle", max_angle)?;
        Self::ramp(max_angle * rate.signum(), start, max_angle / rate.abs())
    }

    /// Sine with dwell (FMVSS 126 S7.9, UN R140): from `start` \[s\],
    /// `A sin(2 pi f tau)` for `tau` in \[0, 3/(4f)\] (to the second peak,
    /// `-A`), held at `-A` for `dwell` \[s\], then `A sin(2 pi f (tau -
    /// dwell))` to `tau = 1/f + dwell` (completion of steer), zero after.
    /// `amplitude` `A` \[rad\]: positive = left first. With f = 0.7 Hz and
    /// a 0.5 s dwell, completion is 1/0.7 + 0.5 = 1.9286 s after `start`.
    /// Breakpoints at the start, both ends of the dwell and completion.
    ///
    /// ```
    /// use bondsim_drive::driver::SteerProfile;
    /// let p = SteerProfile::sine_with_dwell(1.0, 0.7, 0.5, 1.0).unwrap();
    /// assert!((p.completion().unwrap() - (1.0 + 1.0 / 0.7 + 0.5)).abs() < 1e-12);
    /// assert!((p.angle(1.0 + 0.75 / 0.7 + 0.25) + 1.0).abs() < 1e-12); // in the dwell
    /// ```
    pub fn sine_with_dwell(
        amplitude: f64,
        frequency: f64,
        dwell: f64,
        start: f64,
    ) -> Result<Self, ParamError> {
        finite("amplitude", amplitude)?;
        positive("frequency", frequency)?;
        non_negative("dwell", dwell)?;
        non_negative("start", start)?;
        let q3 = 0.75 / frequency;
        Ok(Self {
            kind: Kind::SineWithDwell {
                amplitude,
                frequency,
                dwell,
                start,
            },
            breakpoints: [
                start,
                start + q3,
                start + q3 + dwell,
                start + 1.0 / frequency + dwell,
            ],
            n_breakpoints: 4,
        })
    }

    /// A linear sine sweep (ISO 7401 frequency response): `A sin(2 pi (f0
    /// tau + (f1 - f0) tau^2 / (2 T)))` for `tau = t - start` in \[0, T\],
    /// the instantaneous frequency rising linearly from `f0` to `f1` \[Hz\]
    /// (0 <= f0 < f1); after `T` \[s\] the angle is held at its last value.
    pub fn chirp(
        amplitude: f64,
        f0: f64,
        f1: f64,
        duration: f64,
        start: f64,
    ) -> Result<Self, ParamError> {
        finite("amplitude", amplitude)?;
        non_negative("f0", f0)?;
        positive("f1", f1)?;
        if f1 <= f0 {
            return Err(ParamError::new("f1", "a frequency above f0, in Hz", f1));
        }
        positive("duration", duration)?;
        non_negative("start", start)?;
        Ok(Self {
            kind: Kind::Chirp {
                amplitude,
                f0,
                f1,
                duration,
                start,
            },
            breakpoints: [start, start + duration, 0.0, 0.0],
            n_breakpoints: 2,
        })
    }

    /// A table of (time \[s\], angle \[rad\]) rows, interpolated linearly
    /// (the rate is constant between rows, every row a breakpoint). Times
    /// must increase strictly from >= 0 and the first angle must be 0 (the
    /// car starts with the wheel straight); the last angle is held.
    pub fn table(rows: &[(f64, f64)]) -> Result<Self, TableError> {
        if rows.len() < 2 {
            return Err(TableError::TooFewRows(rows.len()));
        }
        for (k, &(t, a)) in rows.iter().enumerate() {
            let bad = |m: String| TableError::Row {
                row: k + 1,
                message: m,
            };
            if !(t.is_finite() && a.is_finite()) {
                return Err(bad(format!("time {t} s, angle {a} rad: not finite")));
            }
            if k == 0 && (t < 0.0 || a != 0.0) {
                return Err(bad(format!(
                    "the first row must be at t >= 0 with angle 0, found ({t} s, {a} rad = {} deg)",
                    a.to_degrees()
                )));
            }
            if k > 0 && t <= rows[k - 1].0 {
                return Err(bad(format!(
                    "time {t} s does not increase (previous {} s)",
                    rows[k - 1].0
                )));
            }
        }
        let times: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let angles: Vec<f64> = rows.iter().map(|r| r.1).collect();
        Ok(Self {
            kind: Kind::Table {
                times: times.into(),
                angles: angles.into(),
            },
            breakpoints: [0.0; 4],
            n_breakpoints: 0,
        })
    }

    /// A table read from CSV text: a header line, then `time_s,angle_deg`
    /// rows (angles in degrees, as a steering robot's file usually has
    /// them). `origin` names the file in errors.
    pub fn table_from_csv(text: &str, origin: &str) -> Result<Self, TableError> {
        let rows = csv_pairs(text).map_err(|(line, found)| TableError::Row {
            row: line,
            message: format!("{origin}: line {line}: expected `time_s,angle_deg`, found `{found}`"),
        })?;
        let rows: Vec<(f64, f64)> = rows.iter().map(|&(t, a)| (t, a.to_radians())).collect();
        Self::table(&rows).map_err(|e| match e {
            TableError::Row { row, message } => TableError::Row {
                row,
                message: format!("{origin}: {message}"),
            },
            other => other,
        })
    }

    /// Completion of steer \[s\] of a sine with dwell; `None` for other kinds.
    pub fn completion(&self) -> Option<f64> {
        matches!(self.kind, Kind::SineWithDwell { .. }).then(|| self.breakpoints[3])
    }

    /// The mean rate over `[ta, tb]` \[rad/s\]: `(angle(tb) - angle(ta)) /
    /// (tb - ta)`, the exact integral of the rate over the interval divided
    /// by its length (0 for an empty interval). Fed as a constant over an
    /// integration step, it makes the integrated hand-wheel angle exact at
    /// the step's end whatever the step, even across a transition shorter
    /// than the step.
    pub fn mean_rate(&self, ta: f64, tb: f64) -> f64 {
        let dt = tb - ta;
        if dt > 0.0 {
            (self.angle(tb) - self.angle(ta)) / dt
        } else {
            0.0
        }
    }

    /// Whether the rate changes anywhere within `(ta, tb)`: the interval
    /// overlaps a step's transition (even one shorter than the resolution
    /// of `t`, where the angle jumps at `start`), a running sine, sine with
    /// dwell or sweep. Ramps, constant rates and tables have a constant
    /// rate between breakpoints.
    pub fn rate_varies_on(&self, ta: f64, tb: f64) -> bool {
        match &self.kind {
            Kind::None | Kind::Ramp { .. } | Kind::Table { .. } => false,
            Kind::Step {
                start, transition, ..
            } => tb > *start && (ta < start + transition || ta == *start),
            Kind::Sine { start, .. } => tb > *start,
            Kind::SineWithDwell {
                start,
                frequency,
                dwell,
                ..
            } => tb > *start && ta < start + 1.0 / frequency + dwell,
            Kind::Chirp {
                start, duration, ..
            } => tb > *start && ta < start + duration,
        }
    }

    /// Whether the rate [`SteerProfile::eval`]`(t, piece_time).1` is the
    /// same, to the bit, for every `t` in `[ta, tb]` (an interval between
    /// breakpoints) with `piece_time` its midpoint: always for none, ramps
    /// and tables (a constant rate between breakpoints); for the others
    /// where the rate does not vary ([`SteerProfile::rate_varies_on`]
    /// false: before the start, after the end, a step outside its
    /// transition), where it is zero.
    pub fn rate_constant_on(&self, ta: f64, tb: f64) -> bool {
        match self.kind {
            Kind::None | Kind::Ramp { .. } | Kind::Table { .. } => true,
            _ => !self.rate_varies_on(ta, tb),
        }
    }

    /// Whether a step's whole transition (or a whole ramp) lies within
    /// `[ta, tb]` (`tb > start`): then no pointwise evaluation inside the
    /// interval sees it, and only its mean rate integrates it.
    pub fn transition_within(&self, ta: f64, tb: f64) -> bool {
        match &self.kind {
            Kind::Step {
                start, transition, ..
            } => ta <= *start && tb > *start && start + transition <= tb,
            Kind::Ramp {
                start, duration, ..
            } => ta <= *start && tb > *start && start + duration <= tb,
            _ => false,
        }
    }

    /// Times \[s\], ascending, at which the rate is not smooth.
    pub fn breakpoints(&self) -> &[f64] {
        match &self.kind {
            Kind::Table { times, .. } => times,
            _ => &self.breakpoints[..self.n_breakpoints],
        }
    }

    /// Hand-wheel angle \[rad\] at `t` \[s\]; 0 up to and including
    /// `start`, so a ramp or transition shorter than the resolution of `t`
    /// is a jump just after `start` (and [`SteerProfile::mean_rate`] over
    /// an interval from `start` on integrates it).
    pub fn angle(&self, t: f64) -> f64 {
        match &self.kind {
            Kind::Ramp { start, .. } | Kind::Step { start, .. } | Kind::Sine { start, .. }
                if t <= *start =>
            {
                0.0
            }
            _ => self.eval(t, t).0,
        }
    }

    /// Hand-wheel rate \[rad/s\] at `t` \[s\] (right-continuous at breakpoints).
    pub fn rate(&self, t: f64) -> f64 {
        self.eval(t, t).1
    }

    /// The rate alone, `eval(t, piece_time).1` to the bit: inlined for the
    /// profiles whose rate is constant on each piece (none, ramp), since
    /// the loop asks for it at every stage of the integrator.
    ///
    /// ```
    /// use bondsim_drive::driver::SteerProfile;
    /// let p = SteerProfile::ramp(0.8, 0.5, 1.0).unwrap();
    /// for (t, piece) in [(0.5, 0.5005), (1.5, 1.4995), (1.5, 1.5005), (0.2, 0.2)] {
    ///     assert_eq!(p.rate_in_piece(t, piece), p.eval(t, piece).1);
    /// }
    /// ```
    #[inline]
    pub fn rate_in_piece(&self, t: f64, piece_time: f64) -> f64 {
        match self.kind {
            Kind::None => 0.0,
            Kind::Ramp {
                amplitude,
                start,
                duration,
            } => {
                if piece_time >= start && piece_time < start + duration {
                    amplitude / duration
                } else {
                    0.0
                }
            }
            _ => self.eval(t, piece_time).1,
        }
    }

    /// Angle and rate at `t`, using the formula of the piece that contains
    /// `piece_time`. The runner passes the midpoint of the interval it
    /// integrates, so the end points of an interval that ends on a
    /// breakpoint are evaluated with that interval's formula.
    pub fn eval(&self, t: f64, piece_time: f64) -> (f64, f64) {
        match self.kind {
            Kind::SineWithDwell {
                amplitude,
                frequency,
                dwell,
                start,
            } => {
                let w = std::f64::consts::TAU * frequency;
                let tau = t - start;
                let piece = piece_time - start;
                let q3 = 0.75 / frequency;
                if piece < 0.0 || piece >= 1.0 / frequency + dwell {
                    (0.0, 0.0)
                } else if piece < q3 {
                    (amplitude * (w * tau).sin(), amplitude * w * (w * tau).cos())
                } else if piece < q3 + dwell {
                    (-amplitude, 0.0)
                } else {
                    let a = w * (tau - dwell);
                    (amplitude * a.sin(), amplitude * w * a.cos())
                }
            }
            Kind::Chirp {
                amplitude,
                f0,
                f1,
                duration,
                start,
            } => {
                let phase = |tau: f64| {
                    std::f64::consts::TAU * (f0 * tau + 0.5 * (f1 - f0) * tau * tau / duration)
                };
                let piece = piece_time - start;
                if piece < 0.0 {
                    (0.0, 0.0)
                } else if piece < duration {
                    let tau = t - start;
                    let f = f0 + (f1 - f0) * tau / duration;
                    (
                        amplitude * phase(tau).sin(),
                        amplitude * std::f64::consts::TAU * f * phase(tau).cos(),
                    )
                } else {
                    (amplitude * phase(duration).sin(), 0.0)
                }
            }
            Kind::Table {
                ref times,
                ref angles,
            } => {
                let n = times.len();
                if piece_time < times[0] {
                    (0.0, 0.0)
                } else if piece_time >= times[n - 1] {
                    (angles[n - 1], 0.0)
                } else {
                    let k = times.partition_point(|&v| v <= piece_time).clamp(1, n - 1);
                    let r = (angles[k] - angles[k - 1]) / (times[k] - times[k - 1]);
                    (angles[k - 1] + r * (t - times[k - 1]), r)
                }
            }
            Kind::None => (0.0, 0.0),
            Kind::Ramp {
                amplitude,
                start,
                duration,
            } => {
                if piece_time < start {
                    (0.0, 0.0)
                } else if piece_time < start + duration {
                    let r = amplitude / duration;
                    (r * (t - start), r)
                } else {
                    (amplitude, 0.0)
                }
            }
            Kind::Step {
                amplitude,
                start,
                transition,
            } => {
                if piece_time < start {
                    (0.0, 0.0)
                } else if piece_time < start + transition {
                    // In terms of tau = (t - start) / T in [0, 1], so a
                    // transition as short as 5e-324 s gives no 0 * inf.
                    let tau = ((t - start) / transition).clamp(0.0, 1.0);
                    let a = std::f64::consts::PI * tau;
                    (
                        0.5 * amplitude * (1.0 - a.cos()),
                        0.5 * amplitude * std::f64::consts::PI * a.sin() / transition,
                    )
                } else {
                    (amplitude, 0.0)
                }
            }
            Kind::Sine {
                amplitude,
                frequency,
                start,
            } => {
                if piece_time < start {
                    (0.0, 0.0)
                } else {
                    let w = 2.0 * std::f64::consts::PI * frequency;
                    let a = w * (t - start);
                    (amplitude * a.sin(), amplitude * w * a.cos())
                }
            }
        }
    }
}

impl Default for SteerProfile {
    fn default() -> Self {
        Self::none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks that `rate` is the derivative of `angle` away from breakpoints.
    fn check_derivative(p: &SteerProfile) {
        let h = 1e-6;
        for k in 0..3000 {
            let t = k as f64 * 0.001 + 0.000_37;
            if p.breakpoints().iter().any(|b| (t - b).abs() < 2.0 * h) {
                continue;
            }
            let fd = (p.angle(t + h) - p.angle(t - h)) / (2.0 * h);
            assert!(
                (fd - p.rate(t)).abs() < 1e-5,
                "t {t}: {fd} vs {}",
                p.rate(t)
            );
        }
    }

    #[test]
    fn ramp_and_hold() {
        let a = 45f64.to_radians();
        let p = SteerProfile::ramp(a, 0.5, 1.0).unwrap();
        assert_eq!(p.angle(0.5), 0.0);
        assert_eq!(p.angle(3.0), a);
        assert_eq!(p.rate(0.5), a);
        assert_eq!(p.rate(1.5), 0.0);
        // Interval ending on the breakpoint uses the ramp's formula there.
        assert_eq!(p.eval(1.5, 1.4995).1, a);
        assert!((p.eval(1.5, 1.4995).0 - a).abs() < 1e-15);
        assert_eq!(p.eval(0.5, 0.4995), (0.0, 0.0));
        check_derivative(&p);
    }

    #[test]
    fn smooth_step() {
        let p = SteerProfile::step(0.5, 1.0, 0.05).unwrap();
        assert_eq!(p.angle(0.99), 0.0);
        assert!((p.angle(1.025) - 0.25).abs() < 1e-12);
        assert_eq!(p.angle(1.2), 0.5);
        let peak = 0.5 * std::f64::consts::PI / (2.0 * 0.05);
        assert!((p.rate(1.025) - peak).abs() < 1e-9);
        assert!(p.rate(1.0).abs() < 1e-12);
        assert_eq!(p.breakpoints(), &[1.0, 1.05]);
        check_derivative(&p);
    }

    #[test]
    fn sine() {
        let p = SteerProfile::sine(0.1, 0.5, 1.0).unwrap();
        assert_eq!(p.angle(0.5), 0.0);
        assert!((p.angle(1.5) - 0.1).abs() < 1e-12);
        assert!((p.rate(1.0) - 0.1 * std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(p.breakpoints(), &[1.0]);
        check_derivative(&p);
    }

    #[test]
    fn sine_with_dwell_instants_by_hand() {
        // FMVSS 126 S7.9: 0.7 Hz, 500 ms dwell. Period 1/0.7 = 1.428571 s;
        // first peak at 1/4 period = 0.357143 s, second (the dwell's
        // start) at 3/4 period = 1.071429 s, dwell to 1.571429 s,
        // completion 1.928571 s after the start.
        let a = 1.5;
        let p = SteerProfile::sine_with_dwell(a, 0.7, 0.5, 2.0).unwrap();
        let bp = p.breakpoints();
        let close = |x: f64, y: f64| (x - y).abs() < 1e-6;
        assert!(close(bp[0], 2.0) && close(bp[1], 3.071429) && close(bp[2], 3.571429));
        assert!(close(bp[3], 3.928571), "{bp:?}");
        assert!(close(p.completion().unwrap() - 2.0, 1.928571));
        assert!((1.93 - (p.completion().unwrap() - 2.0)).abs() < 0.002);
        assert!(close(p.angle(2.0 + 0.357143), a));
        assert!(close(p.angle(2.0 + 1.3), -a));
        assert_eq!(p.rate(2.0 + 1.3), 0.0);
        assert!(p.angle(2.0 + 1.928571 + 0.1) == 0.0);
        // The last quarter period climbs back from -A to 0.
        assert!(close(
            p.angle(2.0 + 1.571429 + 0.178571),
            -a * (0.5f64).sqrt()
        ));
        check_derivative(&p);
        // Right first.
        let q = SteerProfile::sine_with_dwell(-a, 0.7, 0.5, 2.0).unwrap();
        assert!(close(q.angle(2.5), -p.angle(2.5)));
        assert!(SteerProfile::sine_with_dwell(1.0, 0.0, 0.5, 0.0).is_err());
        assert!(SteerProfile::sine_with_dwell(1.0, 0.7, -0.5, 0.0).is_err());
        assert_eq!(
            SteerProfile::ramp(1.0, 0.0, 1.0).unwrap().completion(),
            None
        );
    }

    #[test]
    fn constant_rate_chirp_and_table() {
        let r = 13.5f64.to_radians();
        let p = SteerProfile::constant_rate(-r, 1.0, 4.0).unwrap();
        assert!((p.angle(3.0) + 2.0 * r).abs() < 1e-12);
        assert_eq!(p.angle(100.0), -4.0);
        assert!(SteerProfile::constant_rate(0.0, 0.0, 1.0).is_err());
        let c = SteerProfile::chirp(0.1, 0.1, 3.0, 10.0, 0.5).unwrap();
        check_derivative(&c);
        assert_eq!(c.rate(11.0), 0.0);
        assert!(SteerProfile::chirp(0.1, 2.0, 1.0, 10.0, 0.0).is_err());
        let t = SteerProfile::table(&[(0.5, 0.0), (1.0, 0.2), (2.0, -0.2)]).unwrap();
        assert_eq!(t.breakpoints(), &[0.5, 1.0, 2.0]);
        assert!((t.angle(1.5) - 0.0).abs() < 1e-12);
        assert!((t.rate(1.5) + 0.4).abs() < 1e-12);
        assert_eq!(t.angle(5.0), -0.2);
        check_derivative(&t);
        assert_eq!(
            SteerProfile::table(&[(0.0, 0.0)]),
            Err(TableError::TooFewRows(1))
        );
        assert!(SteerProfile::table(&[(0.0, 0.1), (1.0, 0.0)]).is_err());
        assert!(SteerProfile::table(&[(0.0, 0.0), (0.0, 1.0)]).is_err());
        assert!(SteerProfile::table(&[(0.0, 0.0), (1.0, f64::NAN)]).is_err());
        let csv = "time_s,angle_deg\n0,0\n1,90\n";
        let c = SteerProfile::table_from_csv(csv, "steer.csv").unwrap();
        assert!((c.angle(0.5) - 45f64.to_radians()).abs() < 1e-12);
        let e = SteerProfile::table_from_csv("t,a\n0,0\n1;2\n", "steer.csv").unwrap_err();
        assert!(e.to_string().contains("steer.csv: line 3"), "{e}");
        let e = SteerProfile::table_from_csv("t,a\n0,0\n", "steer.csv").unwrap_err();
        assert_eq!(e, TableError::TooFewRows(1));
    }

    #[test]
    fn a_rate_constant_on_a_piece_is_the_same_at_every_time_in_it() {
        let profiles = [
            SteerProfile::none(),
            SteerProfile::ramp(0.7, 0.5, 1.0).unwrap(),
            SteerProfile::step(0.5, 1.0, 0.05).unwrap(),
            SteerProfile::sine(0.1, 0.5, 1.0).unwrap(),
            SteerProfile::sine_with_dwell(1.0, 0.7, 0.5, 0.3).unwrap(),
            SteerProfile::chirp(0.1, 0.1, 3.0, 1.0, 0.5).unwrap(),
            SteerProfile::table(&[(0.5, 0.0), (1.0, 0.2), (2.0, -0.2)]).unwrap(),
        ];
        let mut constant = 0;
        for p in &profiles {
            // Pieces of 1 ms between the ticks, and the ones cut at the
            // breakpoints.
            let mut cuts: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
            cuts.extend(p.breakpoints());
            cuts.sort_by(f64::total_cmp);
            cuts.dedup();
            for w in cuts.windows(2) {
                let (ta, tb) = (w[0], w[1]);
                if !p.rate_constant_on(ta, tb) {
                    continue;
                }
                constant += 1;
                let mid = 0.5 * (ta + tb);
                let r = p.eval(mid, mid).1;
                for f in [0.0, 0.25, 0.5, 0.75, 1.0] {
                    let t = ta + f * (tb - ta);
                    assert_eq!(p.eval(t, mid).1.to_bits(), r.to_bits(), "{p:?} at {t}");
                }
            }
        }
        // Most pieces qualify (all of none, ramp, table; the others away
        // from their motion).
        assert!(constant > 15_000, "{constant}");
        // While a sine runs, its rate does vary.
        let s = &profiles[3];
        assert!(!s.rate_constant_on(1.2, 1.201));
    }

    #[test]
    fn none_is_zero() {
        let p = SteerProfile::none();
        assert_eq!((p.angle(3.0), p.rate(3.0)), (0.0, 0.0));
        assert!(p.breakpoints().is_empty());
    }

    #[test]
    fn bad_values_are_rejected() {
        assert!(SteerProfile::ramp(1.0, 0.0, 0.0).is_err());
        assert!(SteerProfile::ramp(f64::NAN, 0.0, 1.0).is_err());
        assert!(SteerProfile::ramp(1.0, -1.0, 1.0).is_err());
        assert!(SteerProfile::step(1.0, 0.0, -0.1).is_err());
        assert!(SteerProfile::sine(1.0, 0.0, 0.0).is_err());
    }
}
