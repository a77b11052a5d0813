//! Validity monitors: checks on a run's plant outputs at every tick that
//! stop a run whose states have left physical bounds, and count events
//! worth a warning.
//!
//! A run that blows up numerically but stays finite (RK4 with too large a
//! step: a forward speed of -4.8e289 m/s) would otherwise end "successfully"
//! with nonsense in the trace. A [`Monitor`] sees the outputs at every tick
//! and may stop the run with a [`Violation`] that names the signal, the
//! time, the bound and the likely cause; the runner returns it as
//! [`crate::runner::SimError::Invalid`]. Events that do not invalidate the
//! run but deserve the user's attention (a wheel off the ground) are
//! counted and reported by [`Monitor::warnings`] after the run.

use crate::error::SetupError;
use crate::feed::PlantSignals;

/// Why a monitor stopped a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The signal (or condition) that left its bounds, e.g. `u`.
    pub signal: String,
    /// Its value when it did.
    pub value: f64,
    /// The bound it broke, in words (`|u| <= 150 m/s`).
    pub bound: String,
    /// The most likely cause and what to try.
    pub cause: String,
}

/// A condition counted over a run, reported after it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunWarning {
    /// What happened, in words.
    pub what: String,
    /// How many separate episodes.
    pub episodes: u64,
    /// Total time spent in the condition \[s\] (ticks times the tick).
    pub duration: f64,
    /// Start of the first episode \[s\].
    pub first: f64,
}

impl std::fmt::Display for RunWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} episode{}, {:.3} s in total, first at t = {} s",
            self.what,
            self.episodes,
            if self.episodes == 1 { "" } else { "s" },
            self.duration,
            self.first
        )
    }
}

/// A check on the plant outputs at every tick.
pub trait Monitor: Send {
    /// Looks up the outputs it reads. Called once, at set-up.
    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<(), SetupError>;
    /// Clears the counters before a run.
    fn reset(&mut self);
    /// Checks the true outputs `y` at the tick `t` \[s\] (`tick` \[s\] long);
    /// `Err` stops the run. Must not allocate unless it fails.
    fn check(&mut self, t: f64, tick: f64, y: &[f64]) -> Result<(), Violation>;
    /// The conditions counted in the last run.
    fn warnings(&self) -> Vec<RunWarning>;
}

/// Counts the episodes and time of one condition, tick by tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EpisodeCounter {
    /// Episodes so far.
    pub episodes: u64,
    /// Time in the condition so far \[s\].
    pub duration: f64,
    /// Start of the first episode \[s\], if any.
    pub first: Option<f64>,
    /// Length of the current episode \[s\] (0 when not in one).
    pub current: f64,
    active: bool,
}

impl EpisodeCounter {
    /// Records whether the condition holds at the tick `t`, `tick` long.
    #[inline]
    pub fn record(&mut self, on: bool, t: f64, tick: f64) {
        if on {
            if !self.active {
                self.episodes += 1;
                self.first.get_or_insert(t);
                self.current = 0.0;
            }
            self.duration += tick;
            self.current += tick;
        } else {
            self.current = 0.0;
        }
        self.active = on;
    }

    /// The warning, if the condition ever held.
    pub fn warning(&self, what: &str) -> Option<RunWarning> {
        self.first.map(|first| RunWarning {
            what: what.to_string(),
            episodes: self.episodes,
            duration: self.duration,
            first,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episodes_are_counted() {
        let mut c = EpisodeCounter::default();
        for (k, on) in [false, true, true, false, true, false].iter().enumerate() {
            c.record(*on, k as f64 * 0.5, 0.5);
        }
        let w = c.warning("x").unwrap();
        assert_eq!((w.episodes, w.duration, w.first), (2, 1.5, 0.5));
        assert!(EpisodeCounter::default().warning("x").is_none());
        assert!(w.to_string().contains("2 episodes, 1.500 s"));
    }
}
