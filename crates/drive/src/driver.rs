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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteerProfile {
    kind: Kind,
    breakpoints: [f64; 2],
    n_breakpoints: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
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
}

/// Default transition time of [`SteerProfile::step`] \[s\].
pub const DEFAULT_STEP_TRANSITION: f64 = 0.05;

impl SteerProfile {
    /// No steering: angle and rate zero.
    pub fn none() -> Self {
        Self {
            kind: Kind::None,
            breakpoints: [0.0; 2],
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
            breakpoints: [start, start + duration],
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
            breakpoints: [start, start + transition],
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
            breakpoints: [start, 0.0],
            n_breakpoints: 1,
        })
    }

    /// Times \[s\], ascending, at which the rate is not smooth.
    pub fn breakpoints(&self) -> &[f64] {
        &self.breakpoints[..self.n_breakpoints]
    }

    /// Hand-wheel angle \[rad\] at `t` \[s\].
    pub fn angle(&self, t: f64) -> f64 {
        self.eval(t, t).0
    }

    /// Hand-wheel rate \[rad/s\] at `t` \[s\] (right-continuous at breakpoints).
    pub fn rate(&self, t: f64) -> f64 {
        self.eval(t, t).1
    }

    /// Angle and rate at `t`, using the formula of the piece that contains
    /// `piece_time`. The runner passes the midpoint of the interval it
    /// integrates, so the end points of an interval that ends on a
    /// breakpoint are evaluated with that interval's formula.
    pub fn eval(&self, t: f64, piece_time: f64) -> (f64, f64) {
        match self.kind {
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
                    let w = std::f64::consts::PI / transition;
                    let a = w * (t - start);
                    (
                        0.5 * amplitude * (1.0 - a.cos()),
                        0.5 * amplitude * w * a.sin(),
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
